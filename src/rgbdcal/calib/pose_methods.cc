#include "rgbdcal/calib/pose_methods.h"

namespace rgbdcal {

PoseMethodResult EstimateTcpPoses(const std::vector<PoseObservation>& views,
                                  const Rigid3d& tcp_from_cam) {
  PoseMethodResult result;
  for (const PoseObservation& view : views) {
    if (view.base_from_tcp) {
      result.base_from_cam[view.camera] = *view.base_from_tcp * tcp_from_cam;
    } else {
      result.failures[view.camera] = "no robot pose";
    }
  }
  return result;
}

PoseMethodResult EstimateRigChainPoses(const std::vector<PoseObservation>& views,
                                       const RigSpec& rig, const Rigid3d& tcp_from_cam,
                                       int anchor) {
  PoseMethodResult result;
  const PoseObservation* anchor_view = nullptr;
  for (const PoseObservation& view : views) {
    if (view.camera == anchor) anchor_view = &view;
  }
  auto fail_all = [&](const std::string& reason) {
    for (const PoseObservation& view : views) result.failures[view.camera] = reason;
    return result;
  };
  if (!anchor_view) return fail_all("anchor camera " + std::to_string(anchor) + " missing");
  if (!anchor_view->base_from_tcp) return fail_all("anchor camera has no robot pose");
  if (anchor_view->board < 0 || !anchor_view->cam_from_board) {
    return fail_all("anchor camera has no board pose");
  }
  const Rigid3d base_from_anchor = *anchor_view->base_from_tcp * tcp_from_cam;
  // base_from_board_a: the anchor's board placed by the robot.
  const Rigid3d base_from_anchor_board = base_from_anchor * *anchor_view->cam_from_board;
  for (const PoseObservation& view : views) {
    if (view.camera == anchor) {
      result.base_from_cam[view.camera] = base_from_anchor;
      continue;
    }
    if (view.board < 0 || !view.cam_from_board) {
      result.failures[view.camera] = "no board pose";
      continue;
    }
    result.base_from_cam[view.camera] = base_from_anchor_board *
                                        rig.BoardFromBoard(anchor_view->board, view.board) *
                                        view.cam_from_board->Inverse();
  }
  return result;
}

}  // namespace rgbdcal
