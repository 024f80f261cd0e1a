// The paper's pose methods (Esper et al. 2022): where each camera of a set is in the robot base
// frame, from the robot and hand-eye (§2.7) or through a rig's known geometry (§2.5, §2.6).
//
// Frames: base (robot base), tcp (tool flange), cam (colour camera), board (ChArUco board frame of
// target/board.h), rig (the rig file's frame).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/calib/icp.h"
#include "rgbdcal/calib/model_fit.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {

// What one view of a set contributes.
struct PoseObservation {
  int camera = 0;                         // camera position
  int board = -1;                         // the rig board it sees (index), -1: none found
  std::optional<Rigid3d> base_from_tcp;   // the robtarget (robot's reported pose)
  std::optional<Rigid3d> cam_from_board;  // the board's pose in the camera (PnP)
};

// A correction of measured depth: z_true = scale * z_measured + offset_m, along each pixel's ray
// (a point p in the camera frame becomes p * (scale + offset_m / p.z)).
struct DepthCorrection {
  double scale = 1;
  double offset_m = 0;
  double scale_std = 0;  // standard deviations, when estimated
  double offset_std_m = 0;
  Eigen::Vector3d Apply(const Eigen::Vector3d& point) const {
    return point.z() > 0 ? Eigen::Vector3d(point * (scale + offset_m / point.z())) : point;
  }
};

// Standard deviations of an estimated pose: rotation about the base axes (deg), camera centre
// along them (mm).
struct PoseStd {
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
};

// A camera's colour intrinsics as a method estimated them (the lens held as recorded), beside the
// ones it started from (the recording's, or rgbdcal.yaml's).
struct EstimatedColorIntrinsics {
  Intrinsics estimated;
  Intrinsics recorded;
  Eigen::Vector4d std_px = Eigen::Vector4d::Zero();  // fx, fy, cx, cy
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
};

struct PoseMethodResult {
  std::map<int, Rigid3d> base_from_cam;  // camera -> pose
  std::map<int, std::string> failures;   // camera -> why it has no pose
  // Methods that estimate them (bundle): camera -> pose std, camera -> depth correction (applied
  // to its lifted corners and clouds before they are placed).
  std::map<int, PoseStd> pose_std;
  std::map<int, DepthCorrection> depth_correction;
  // The pose error expected at the corners of the view's board, RMS m, predicted from the error
  // budget without the truth (calib/pose_uncertainty.h): camera -> value, for the methods that
  // can say (tcp, the rig chain, bundle).
  std::map<int, double> predicted_board_rms_m;
  std::vector<IcpPair> icp_pairs;  // icp-multiway: its pairwise registrations
  // Methods that refine the rig (bundle): rig_from_board of every rig board as estimated.
  std::vector<Rigid3d> rig_from_board;
  // Methods that estimate them (bundle-sets-intrinsics): camera -> its colour intrinsics. The
  // corners of its views are still lifted with the recorded ones.
  std::map<int, EstimatedColorIntrinsics> color_intrinsics;
  // Methods that fit a model to every view (bundle): whether it fits them and its stated errors.
  std::optional<ModelFit> model_fit;
  double time_ms = 0;   // the method's run time for the set
  std::string message;  // the method's own summary (e.g. the solver's report), if any
};

// Method 3, robot TCP + hand-eye: base_from_cam_i = base_from_tcp_i * tcp_from_cam.
PoseMethodResult EstimateTcpPoses(const std::vector<PoseObservation>& views,
                                  const Rigid3d& tcp_from_cam);

// Methods 1 and 2, the rig chain, anchored at camera `anchor` by the robot:
//   base_from_cam_i = base_from_cam_anchor * anchor_from_board_a * board_a_from_board_i
//                     * (cam_i_from_board_i)^-1
// with base_from_cam_anchor from the TCP method, board_a_from_board_i from the rig geometry.
// The anchor itself gets its TCP pose.
PoseMethodResult EstimateRigChainPoses(const std::vector<PoseObservation>& views,
                                       const RigSpec& rig, const Rigid3d& tcp_from_cam,
                                       int anchor = 0);

}  // namespace rgbdcal
