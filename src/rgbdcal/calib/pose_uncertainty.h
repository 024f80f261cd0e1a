// How accurate each pose method's cameras are, predicted without the truth (beyond the paper: on a
// real cell there is no truth, and the paper's reference, camera 0's points replicated through the
// rig, favours the rig chain by construction; see the README's evaluation section).
//
// A pose error is (d_rotation, d_centre): estimate = exp(d_rotation) * R, centre + d_centre, the
// rotation vector about the base axes (rad) and the camera centre in the base frame (m). Its
// covariance comes from the error budget the priors state (the arm's accuracy, the hand-eye's, the
// rig's build tolerance) and from each board pose's own uncertainty (its corners' noise, estimated
// from their residuals), propagated through the method itself by Monte Carlo: each sample perturbs
// the method's inputs and runs it again. The bundle method's comes from its own covariance
// (calib/bundle.h). What matters for the fused cloud is how far that error moves the view's
// points: PredictedRmsDisplacement, at the corners of the board the view sees.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <vector>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/calib/pose_methods.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Per-axis 1-sigma errors of a set's inputs.
struct PoseErrorBudget {
  double robot_translation_m = 0;  // the arm's absolute accuracy, per pose
  double robot_rotation_deg = 0;
  double handeye_translation_m = 0;  // tcp_from_cam, one error for every view
  double handeye_rotation_deg = 0;
  double rig_translation_m = 0;  // every rig board but the first, one error each
  double rig_rotation_deg = 0;
};
// The budget the bundle's priors state (BundleOptions holds the defaults).
PoseErrorBudget BudgetOf(const BundleOptions& options);

// The covariance of a PnP board pose (cam_from_board) from its corners, in the convention above
// applied to cam_from_board (its rotation vector in the camera frame, its translation): sigma^2
// (J^T J)^-1 with J the pinhole projection's Jacobian at the pose and sigma the corners' noise per
// coordinate, estimated from the residuals (sum of squares over 2N - 6). nullopt with fewer than
// 4 corners or a degenerate layout. `pixel_sigma_px`, if given, receives sigma.
std::optional<Matrix6d> PnpPoseCovariance(const std::vector<Eigen::Vector2d>& pixels,
                                          const std::vector<Eigen::Vector3d>& points_in_board,
                                          const Intrinsics& intrinsics,
                                          const Rigid3d& cam_from_board,
                                          double* pixel_sigma_px = nullptr);

// One view as the methods see it, with its board pose's covariance (PnpPoseCovariance); a view
// without one keeps its board pose exact.
struct UncertainView {
  PoseObservation observation;
  std::optional<Matrix6d> cam_from_board_covariance;
};

enum class ChainMethod { kTcp, kRigChain };

// Monte Carlo: `samples` runs of the method (EstimateTcpPoses or EstimateRigChainPoses anchored at
// `anchor`) on inputs perturbed by the budget and the board poses' covariances, seeded by `seed`.
// Returns per camera the method placed the covariance of its pose error about the unperturbed
// estimate.
std::map<int, Matrix6d> PredictPoseCovariance(ChainMethod method,
                                              const std::vector<UncertainView>& views,
                                              const RigSpec& rig, const Rigid3d& tcp_from_cam,
                                              const PoseErrorBudget& budget, int anchor = 0,
                                              int samples = 256, uint64_t seed = 1);

// RMS over `points_in_base` of the displacement a pose error of covariance `covariance` gives a
// point (to first order: d_rotation x (x - centre) + d_centre), m.
double PredictedRmsDisplacement(const Matrix6d& covariance, const Eigen::Vector3d& camera_centre,
                                const std::vector<Eigen::Vector3d>& points_in_base);

}  // namespace rgbdcal
