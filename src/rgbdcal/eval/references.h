// Reference positions of the rig's labelled marker corners in the robot base frame, against which
// every method's fused points are measured (paper §2.4.4).
//
//  - paper (eq. 12-13): camera 0's own labelled points, placed in the base frame by the TCP method
//    and replicated onto the other faces through the rig geometry:
//      p_ref(face f) = base_from_cam0 * cam0_from_board_a * board_a_from_board_f
//                      * (cam0_from_board_a)^-1 * p_in_cam0
//    so the reference carries camera 0's depth noise (and is what the paper's tables used);
//  - model: the rig file's CAD corner positions placed by the best available rig pose
//    (base_from_rig = base_from_cam0 * cam0_from_board_a * rig_from_board_a^-1);
//  - truth: the simulator's exact corners (truth.json).
// Keys are (board index, label).
#pragma once

#include <map>
#include <utility>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {

using ReferencePoints = std::map<std::pair<int, int>, Eigen::Vector3d>;

// `anchor_points_in_cam` are camera 0's labelled points (label -> point in its camera frame) on
// board `anchor_board`, whose pose in camera 0 is `anchor_cam_from_board`.
ReferencePoints PaperReference(const RigSpec& rig, int anchor_board,
                               const std::map<int, Eigen::Vector3d>& anchor_points_in_cam,
                               const Rigid3d& base_from_anchor_cam,
                               const Rigid3d& anchor_cam_from_board);

ReferencePoints ModelReference(const RigSpec& rig, const Rigid3d& base_from_rig);

// How far a pose error moves the points a camera measures, RMS in mm: a point x_in_base the camera
// sees exactly lands at base_from_cam_estimate * base_from_cam_exact^-1 * x_in_base. 0 for no
// points.
double PoseErrorAtPointsMm(const Rigid3d& base_from_cam_estimate,
                           const Rigid3d& base_from_cam_exact,
                           const std::map<int, Eigen::Vector3d>& points_in_base);

}  // namespace rgbdcal
