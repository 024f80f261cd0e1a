// Nonlinear refinement of a hand-eye solution (hand_eye.h), with Ceres.
//
// Unknowns: X (tcp_from_cam eye-in-hand, base_from_cam eye-to-hand) and Y, the constant pose of
// the target (base_from_target eye-in-hand, tcp_from_target eye-to-hand), so that for every pose
//   cam_from_target_i = X^-1 * A_i^-1 * Y,   A_i = base_from_tcp_i (or its inverse eye-to-hand).
// Optionally (reprojection) also the colour camera's pinhole part, fx, fy, cx, cy, and its lens
// distortion: a hand-eye sequence views one board from many directions, as a camera calibration
// does.
// Two objectives:
//  - RefineHandEyeReprojection: the reprojection error of every observed target corner in every
//    pose (pixels; a robust loss damps bad corners). The robot poses A_i are taken as exact. The
//    pixels are undistorted once with each pose's intrinsics and compared in normalised image
//    coordinates scaled by (fx, fy), so any lens model of sensor/intrinsics.h works.
//  - RefineHandEyePoses: for pose pairs without images, the discrepancy of cam_from_target_i from
//    the model, as a rotation vector (rad) and a translation (m) in the target frame, each divided
//    by its standard deviation.
// Both start from a closed form (normally the one with the smallest AX = XB residuals). The
// covariance of X (ceres::Covariance, in the tangent space: a rotation vector left-multiplied,
// and the translation) is reported as standard deviations. Its scale: with one noise level (the
// pose objective, or pixels alone) the a-posteriori residual variance, cost / (residuals -
// parameters). With pixels and robot priors, two levels: the robot's sigmas are taken as stated,
// the corner noise is estimated from the pixel residuals (variance component estimation), and the
// covariance is the one of the problem weighted with that estimate. One overall factor would
// scale the robot's share with the pixels': on the simulated hand-eye scenario (corners at
// ~0.03 px against the assumed 0.1 px) that made the sigmas ~2x too small.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/calib/hand_eye.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

// The target corners one pose sees.
struct HandEyeCorners {
  std::vector<Eigen::Vector2d> pixels;            // observed, pixel-centre convention
  std::vector<Eigen::Vector3d> points_in_target;  // the corners' positions on the target, m
  Intrinsics intrinsics;                          // of the camera that took the image
  // Optional (HandEyeRefineOptions::use_depth): each corner's measured depth, the z of its point
  // in the colour camera from the depth image aligned to colour, m; NaN where it has none.
  std::vector<double> depth_m;
};

enum class RobustLoss { kNone, kHuber, kCauchy };

struct HandEyeRefineOptions {
  HandEyeConfiguration configuration = HandEyeConfiguration::kEyeInHand;
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_px = 1.0;   // reprojection: where the robust loss starts to bend
  double pixel_sigma_px = 0.1;  // reprojection: corner noise (weighs pixels against robot priors)
  // Reprojection with robot errors: estimate the corner noise from the residuals for the
  // covariance (see above). Off: one overall a-posteriori factor.
  bool estimate_pixel_sigma = true;
  // ... and also solve again with the estimate as the pixels' weight until it settles (the
  // estimator that fits the noise; on the simulated scenario better on average over seeds, ~0.17
  // against ~0.20 mm at 12 poses and rotation about halved, but not in every one).
  bool reweight_pixels = false;
  // Reprojection: estimate a correction of every robot pose (rotation vector and translation
  // applied to A_i^-1) with a zero-mean Gaussian prior of these per-axis sigmas (an ABB-class
  // arm's pose accuracy). Without it the robot poses are exact, and their errors bias X.
  bool estimate_robot_errors = true;
  double robot_rotation_sigma_deg = 0.015;
  double robot_translation_sigma_m = 0.00015;
  // Pose objective: standard deviations of a measured cam_from_target.
  double rotation_sigma_rad = 0.002;
  double translation_sigma_m = 0.005;
  // Reprojection: also a depth residual per corner with a measured depth (HandEyeCorners::depth_m):
  // (scale * z_model - z_measured) / sigma_z, sigma_z = depth_sigma_at_1m_m * z^2 (stereo depth
  // noise grows with the square of the distance), robust (Huber at 3 sigma). The depth scale is
  // estimated too unless fixed at 1: a D415's depth can be up to 2 % off, and a biased depth
  // would otherwise pull X along the viewing direction.
  bool use_depth = false;
  double depth_sigma_at_1m_m = 0.002;
  bool estimate_depth_scale = true;
  // Reprojection: also estimate the colour camera's pinhole part (fx, fy, cx, cy), one for all
  // poses, from the recorded values (the factory calibration can be off: a 2 px principal point
  // error moves every lifted corner ~2 mm at 1 m). The lens model is held as recorded. Needs every
  // pose's corners seen with the same intrinsics; throws otherwise.
  bool estimate_intrinsics = false;
  // With estimate_intrinsics: also the lens coefficients k1, k2, p1, p2 (k3 held as recorded),
  // in the recorded model, or Brown-Conrady's when the recording has none. The D415's colour
  // stream states zero coefficients, though its lens has some (about 1 px at the image's
  // extremes, by the SDK's maintainers).
  bool estimate_distortion = false;
  int max_iterations = 100;
  bool compute_covariance = true;
  bool Check() const;
};

struct HandEyeRefineSummary {
  bool success = false;
  std::string message;
  int poses = 0;
  int residuals = 0;  // scalar residuals
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
  // RMS of all residuals in sigma units (reprojection: pixels / pixel_sigma_px, and the priors;
  // poses: the pose discrepancies), before and after.
  double initial_rms = 0;
  double final_rms = 0;
  double reprojection_rms_px = 0;  // reprojection only: per-corner 2-D RMS of the refined model, px
  // Reprojection only, for its model fit (calib/model_fit.h): the corners and their squared
  // residuals (px^2) at the solution; the robot corrections' squared residuals in their sigmas
  // and their components; the free parameters but the depth scale.
  int corners = 0;
  double reprojection_ss_px2 = 0;
  double robot_prior_chi2 = 0;
  int robot_prior_components = 0;
  int free_parameters = 0;
  double pixel_sigma_px = 0;   // reprojection only: the corner noise estimated (else given)
  double variance_factor = 0;  // the covariance's scale (1: the noise levels are as used)
  int depth_residuals = 0;     // use_depth: corners with a measured depth
  double depth_scale = 1;      // use_depth: measured depth = scale * true depth (estimated)
  double depth_rms_mm = 0;     // use_depth: RMS of scale * z_model - z_measured
  bool covariance_ok = false;
  double time_ms = 0;
};

struct HandEyeRefineResult {
  Rigid3d x;
  Rigid3d fixed_from_target;
  // Standard deviations of X: rotation about the axes of X's target frame (base or tcp), deg;
  // translation, mm. Zero when the covariance was not computed.
  Eigen::Vector3d rotation_std_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_std_mm = Eigen::Vector3d::Zero();
  // With HandEyeRefineOptions::estimate_intrinsics: the colour intrinsics as estimated (the
  // recorded ones with fx, fy, cx, cy refined, and the lens with estimate_distortion), and the
  // standard deviations of fx, fy, cx, cy, px, and of k1, k2, p1, p2, k3 (zero when held).
  std::optional<Intrinsics> color_intrinsics;
  Eigen::Vector4d color_intrinsics_std = Eigen::Vector4d::Zero();
  std::array<double, 5> color_distortion_std{};
  HandEyeResiduals residuals;  // AX = XB residuals of the refined X on the poses
  HandEyeRefineSummary summary;
};

// Why HandEyeRefineOptions::estimate_intrinsics cannot be used on `corners` (views with different
// intrinsics); "" when it can.
std::string WhyIntrinsicsCannotBeEstimated(const std::vector<HandEyeCorners>& corners);

// `corners[i]` belongs to `poses[i]` (poses without corners are skipped; at least 3 poses must
// have >= 4 corners). `initial` is a closed-form solution (X and Y). Throws std::invalid_argument
// for bad options or mismatched sizes.
HandEyeRefineResult RefineHandEyeReprojection(const std::vector<HandEyePose>& poses,
                                              const std::vector<HandEyeCorners>& corners,
                                              const HandEyeResult& initial,
                                              const HandEyeRefineOptions& options = {});

HandEyeRefineResult RefineHandEyePoses(const std::vector<HandEyePose>& poses,
                                       const HandEyeResult& initial,
                                       const HandEyeRefineOptions& options = {});

}  // namespace rgbdcal
