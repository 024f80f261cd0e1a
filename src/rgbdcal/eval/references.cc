#include "rgbdcal/eval/references.h"

#include <cmath>

namespace rgbdcal {

ReferencePoints PaperReference(const RigSpec& rig, int anchor_board,
                               const std::map<int, Eigen::Vector3d>& anchor_points_in_cam,
                               const Rigid3d& base_from_anchor_cam,
                               const Rigid3d& anchor_cam_from_board) {
  ReferencePoints reference;
  for (int face = 0; face < static_cast<int>(rig.boards.size()); ++face) {
    // Eq. 13: the anchor's points moved from its board to face `face`, in the base frame.
    const Rigid3d base_from_points = base_from_anchor_cam * anchor_cam_from_board *
                                     rig.BoardFromBoard(anchor_board, face) *
                                     anchor_cam_from_board.Inverse();
    for (const auto& [label, point_in_cam] : anchor_points_in_cam) {
      if (!rig.boards[static_cast<size_t>(face)].HasLabel(label)) continue;
      reference[{face, label}] = base_from_points * point_in_cam;
    }
  }
  return reference;
}

ReferencePoints ModelReference(const RigSpec& rig, const Rigid3d& base_from_rig) {
  ReferencePoints reference;
  for (int face = 0; face < static_cast<int>(rig.boards.size()); ++face) {
    const BoardSpec& board = rig.boards[static_cast<size_t>(face)];
    for (int label = board.first_marker_id * 4; label < board.EndMarkerId() * 4; ++label) {
      reference[{face, label}] = base_from_rig * rig.MarkerCornerInRig(face, label);
    }
  }
  return reference;
}

double PoseErrorAtPointsMm(const Rigid3d& base_from_cam_estimate,
                           const Rigid3d& base_from_cam_exact,
                           const std::map<int, Eigen::Vector3d>& points_in_base) {
  if (points_in_base.empty()) return 0;
  const Rigid3d moved = base_from_cam_estimate * base_from_cam_exact.Inverse();
  double sum_sq = 0;
  for (const auto& [label, x] : points_in_base) sum_sq += (moved * x - x).squaredNorm();
  return 1e3 * std::sqrt(sum_sq / static_cast<double>(points_in_base.size()));
}

}  // namespace rgbdcal
