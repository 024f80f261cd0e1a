#include "rgbdcal/calib/hand_eye_refine.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace rgbdcal {
namespace {

// A parameter block pair for one rigid transform: quaternion (Eigen's x, y, z, w) and translation.
struct RigidBlock {
  explicit RigidBlock(const Rigid3d& t) {
    Eigen::Map<Eigen::Vector4d>{q} = t.rotation.coeffs();
    Eigen::Map<Eigen::Vector3d>{p} = t.translation;
  }
  Rigid3d Get() const {
    return Rigid3d(Eigen::Quaterniond(q[3], q[0], q[1], q[2]), Eigen::Vector3d(p[0], p[1], p[2]));
  }
  double q[4];
  double p[3];
};

// cam_from_target = X^-1 * a_inverse * Y applied to a target point.
template <typename T>
Eigen::Matrix<T, 3, 1> PointInCam(const T* qx, const T* tx, const T* qy, const T* ty,
                                  const Rigid3d& a_inverse, const Eigen::Vector3d& point) {
  const Eigen::Map<const Eigen::Quaternion<T>> rx(qx), ry(qy);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> px(tx), py(ty);
  const Eigen::Matrix<T, 3, 1> in_fixed = ry * point.cast<T>() + py;
  const Eigen::Matrix<T, 3, 1> in_a =
      a_inverse.rotation.cast<T>() * in_fixed + a_inverse.translation.cast<T>();
  return rx.conjugate() * (in_a - px);
}

// The same with a correction D of the robot pose: A_i^-1 becomes D * A_i^-1, D = (rotation
// vector r, translation d).
template <typename T>
Eigen::Matrix<T, 3, 1> CorrectedPointInCam(const T* qx, const T* tx, const T* qy, const T* ty,
                                           const T* correction, const Rigid3d& a_inverse,
                                           const Eigen::Vector3d& point) {
  const Eigen::Map<const Eigen::Quaternion<T>> rx(qx), ry(qy);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> px(tx), py(ty);
  const Eigen::Matrix<T, 3, 1> in_fixed = ry * point.cast<T>() + py;
  const Eigen::Matrix<T, 3, 1> in_a =
      a_inverse.rotation.cast<T>() * in_fixed + a_inverse.translation.cast<T>();
  Eigen::Matrix<T, 3, 1> corrected;
  ceres::AngleAxisRotatePoint(correction, in_a.data(), corrected.data());
  corrected += Eigen::Matrix<T, 3, 1>(correction[3], correction[4], correction[5]);
  return rx.conjugate() * (corrected - px);
}

struct ReprojectionCost {
  template <typename T>
  bool operator()(const T* qx, const T* tx, const T* qy, const T* ty, T* residual) const {
    return Residual(PointInCam(qx, tx, qy, ty, a_inverse, point), residual);
  }
  template <typename T>
  bool Residual(const Eigen::Matrix<T, 3, 1>& p, T* residual) const {
    if (p.z() <= T(1e-6)) return false;
    residual[0] = T(fx / sigma_px) * (p.x() / p.z() - T(normalized.x()));
    residual[1] = T(fy / sigma_px) * (p.y() / p.z() - T(normalized.y()));
    return true;
  }
  // With the camera estimated, k = (fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6): the observed
  // pixel against the model's projection through k and the lens model `model`.
  template <typename T>
  bool Residual(const Eigen::Matrix<T, 3, 1>& p, const T* k, T* residual) const {
    if (p.z() <= T(1e-6)) return false;
    const Eigen::Matrix<T, 2, 1> distorted =
        DistortNormalized(model, k + 4, T(p.x() / p.z()), T(p.y() / p.z()));
    residual[0] = (k[0] * distorted.x() + k[2] - T(pixel.x())) / T(sigma_px);
    residual[1] = (k[1] * distorted.y() + k[3] - T(pixel.y())) / T(sigma_px);
    return true;
  }
  Rigid3d a_inverse;
  Eigen::Vector3d point;
  Eigen::Vector2d normalized;  // undistorted x/z, y/z of the observed pixel
  Eigen::Vector2d pixel;       // the observed pixel
  double fx, fy;               // the recorded focal lengths
  DistortionModel model;       // the lens model the estimated camera uses
  double sigma_px;
};

// The estimated camera's parameter block: fx, fy, cx, cy, then the lens coefficients k1, k2, p1,
// p2, k3, k4, k5, k6 (sensor/intrinsics.h).
constexpr int kCameraParameters = 4 + kLensCoefficients;
static_assert(kCameraParameters == 12, "the held coefficients below count on k1..k6");

struct ReprojectionWithRobotCost {
  template <typename T>
  bool operator()(const T* qx, const T* tx, const T* qy, const T* ty, const T* correction,
                  T* residual) const {
    return base.Residual(
        CorrectedPointInCam(qx, tx, qy, ty, correction, base.a_inverse, base.point), residual);
  }
  ReprojectionCost base;
};

// The two with the colour intrinsics' pinhole part k as an unknown.
struct ReprojectionIntrinsicsCost {
  template <typename T>
  bool operator()(const T* qx, const T* tx, const T* qy, const T* ty, const T* k,
                  T* residual) const {
    return base.Residual(PointInCam(qx, tx, qy, ty, base.a_inverse, base.point), k, residual);
  }
  ReprojectionCost base;
};

struct ReprojectionWithRobotIntrinsicsCost {
  template <typename T>
  bool operator()(const T* qx, const T* tx, const T* qy, const T* ty, const T* correction,
                  const T* k, T* residual) const {
    return base.Residual(
        CorrectedPointInCam(qx, tx, qy, ty, correction, base.a_inverse, base.point), k, residual);
  }
  ReprojectionCost base;
};

// Depth of a corner: (scale * z_model - z_measured) / sigma, z_model from the model with the robot
// correction D (held at zero when robot errors are not estimated).
struct DepthCost {
  template <typename T>
  bool operator()(const T* qx, const T* tx, const T* qy, const T* ty, const T* correction,
                  const T* scale, T* residual) const {
    const Eigen::Matrix<T, 3, 1> in_cam =
        CorrectedPointInCam(qx, tx, qy, ty, correction, a_inverse, point);
    residual[0] = (scale[0] * in_cam.z() - T(depth_m)) / T(sigma_m);
    return true;
  }
  Rigid3d a_inverse;
  Eigen::Vector3d point;
  double depth_m, sigma_m;
};

// Prior of a robot pose correction: N(0, sigma) per axis.
struct RobotPriorCost {
  template <typename T>
  bool operator()(const T* correction, T* residual) const {
    for (int k = 0; k < 3; ++k) {
      residual[k] = correction[k] / T(rotation_sigma_rad);
      residual[3 + k] = correction[3 + k] / T(translation_sigma_m);
    }
    return true;
  }
  double rotation_sigma_rad, translation_sigma_m;
};

struct PoseCost {
  template <typename T>
  bool operator()(const T* qx, const T* tx, const T* qy, const T* ty, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rx(qx), ry(qy);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> px(tx), py(ty);
    // Model cam_from_target = X^-1 A^-1 Y; error = measured^-1 * model (in the target frame).
    const Eigen::Quaternion<T> r_model = rx.conjugate() * a_inverse.rotation.cast<T>() * ry;
    const Eigen::Matrix<T, 3, 1> t_model =
        rx.conjugate() * (a_inverse.rotation.cast<T>() * py + a_inverse.translation.cast<T>() - px);
    const Eigen::Quaternion<T> measured_inv = measured.rotation.conjugate().cast<T>();
    const Eigen::Quaternion<T> r_error = measured_inv * r_model;
    const Eigen::Matrix<T, 3, 1> t_error =
        measured_inv * (t_model - measured.translation.cast<T>());
    const T wxyz[4] = {r_error.w(), r_error.x(), r_error.y(), r_error.z()};
    T rvec[3];
    ceres::QuaternionToAngleAxis(wxyz, rvec);
    for (int k = 0; k < 3; ++k) {
      residual[k] = rvec[k] / T(rotation_sigma);
      residual[3 + k] = t_error[k] / T(translation_sigma);
    }
    return true;
  }
  Rigid3d a_inverse;
  Rigid3d measured;
  double rotation_sigma, translation_sigma;
};

ceres::LossFunction* MakeLoss(const HandEyeRefineOptions& options) {
  switch (options.loss) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(options.loss_scale_px / options.pixel_sigma_px);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(options.loss_scale_px / options.pixel_sigma_px);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

// Solves the problem built by the callers, then fills the result.
void SetManifolds(ceres::Problem& problem, RigidBlock& x, RigidBlock& y) {
  for (RigidBlock* block : {&x, &y}) {
    problem.SetManifold(block->q, new ceres::EigenQuaternionManifold);
  }
}

// The parameters `problem` estimates: the tangent dimensions of its blocks not held constant.
int FreeParameters(const ceres::Problem& problem) {
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  int free = 0;
  for (double* block : blocks) {
    if (!problem.IsParameterBlockConstant(block)) free += problem.ParameterBlockTangentSize(block);
  }
  return free;
}

// The standard deviations of X (and of the camera `k`, when estimated) from the covariance of
// `problem` at its current values, times `variance`.
void AddCovariance(ceres::Problem& problem, RigidBlock& x, const double* k, double variance,
                   HandEyeRefineResult* result) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.q, x.q}, {x.p, x.p}};
  if (k != nullptr) blocks.push_back({k, k});
  if (!covariance.Compute(blocks, &problem)) return;
  if (k != nullptr) {
    // In the block's own coordinates: the coefficients held (by its manifold) get zero.
    Eigen::Matrix<double, kCameraParameters, kCameraParameters, Eigen::RowMajor> camera;
    covariance.GetCovarianceBlock(k, k, camera.data());
    const Eigen::Matrix<double, kCameraParameters, 1> sigma =
        (camera.diagonal() * variance).cwiseMax(0).cwiseSqrt();
    result->color_intrinsics_std = sigma.head<4>();
    for (int i = 0; i < 5; ++i) result->color_distortion_std[i] = sigma[4 + i];
  }
  Eigen::Matrix3d rotation, translation;
  covariance.GetCovarianceBlockInTangentSpace(x.q, x.q, rotation.data());
  covariance.GetCovarianceBlockInTangentSpace(x.p, x.p, translation.data());
  // EigenQuaternionManifold's Plus(q, d) = [cos|d|, sin|d| d/|d|] * q rotates by 2|d| about d
  // (left-multiplied, so about the axes of X's target frame): the angle's std is 2 std(d).
  result->rotation_std_deg =
      2 * (rotation.diagonal() * variance).cwiseMax(0).cwiseSqrt() * (180.0 / kPi);
  result->translation_std_mm = (translation.diagonal() * variance).cwiseMax(0).cwiseSqrt() * 1e3;
  result->summary.covariance_ok = true;
}

// `variance_factor` scales the covariance; <= 0: the a-posteriori one, cost / (residuals -
// parameters), for problems whose one noise level was only assumed.
HandEyeRefineResult Solve(ceres::Problem& problem, RigidBlock& x, RigidBlock& y, const double* k,
                          const std::vector<HandEyePose>& poses,
                          const HandEyeRefineOptions& options,
                          std::chrono::steady_clock::time_point start, bool compute_covariance,
                          double variance_factor) {
  HandEyeRefineResult result;
  SetManifolds(problem, x, y);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);

  HandEyeRefineSummary& out = result.summary;
  out.poses = static_cast<int>(poses.size());
  out.residuals = problem.NumResiduals();
  out.iterations = static_cast<int>(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.initial_rms = std::sqrt(2 * summary.initial_cost / std::max(1, out.residuals));
  out.final_rms = std::sqrt(2 * summary.final_cost / std::max(1, out.residuals));
  if (!summary.IsSolutionUsable()) {
    out.message = "Ceres: " + summary.message;
    return result;
  }
  result.x = x.Get();
  result.fixed_from_target = y.Get();
  result.residuals = ComputeHandEyeResiduals(poses, result.x, options.configuration);
  out.success = true;
  out.message = summary.BriefReport();

  const int dof = out.residuals - FreeParameters(problem);
  out.variance_factor = variance_factor > 0 ? variance_factor : 2 * summary.final_cost / dof;
  if (compute_covariance && dof > 0) {
    AddCovariance(problem, x, k, out.variance_factor, &result);
  }
  out.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

std::string WhyIntrinsicsCannotBeEstimated(const std::vector<HandEyeCorners>& corners) {
  const Intrinsics* first = nullptr;
  for (const HandEyeCorners& c : corners) {
    if (c.pixels.empty()) continue;
    if (first == nullptr) first = &c.intrinsics;
    if (c.intrinsics != *first) {
      return "the views state different colour intrinsics: estimating them needs one camera at "
             "one size";
    }
  }
  return "";
}

bool HandEyeRefineOptions::Check() const {
  return loss_scale_px > 0 && pixel_sigma_px > 0 && rotation_sigma_rad > 0 &&
         depth_sigma_at_1m_m > 0 && translation_sigma_m > 0 && robot_rotation_sigma_deg > 0 &&
         robot_translation_sigma_m > 0 && max_iterations > 0;
}

HandEyeRefineResult RefineHandEyeReprojection(const std::vector<HandEyePose>& poses,
                                              const std::vector<HandEyeCorners>& corners,
                                              const HandEyeResult& initial,
                                              const HandEyeRefineOptions& options) {
  if (!options.Check()) throw std::invalid_argument("HandEyeRefineOptions: invalid values");
  if (corners.size() != poses.size()) {
    throw std::invalid_argument("RefineHandEyeReprojection: one corner set per pose");
  }
  const auto start = std::chrono::steady_clock::now();
  for (const HandEyeCorners& c : corners) {
    if (c.pixels.size() != c.points_in_target.size()) {
      throw std::invalid_argument("RefineHandEyeReprojection: pixels and points differ in number");
    }
    if (options.use_depth && c.depth_m.size() != c.pixels.size()) {
      throw std::invalid_argument("RefineHandEyeReprojection: use_depth needs a depth per corner");
    }
  }
  if (options.estimate_distortion && !options.estimate_intrinsics) {
    throw std::invalid_argument(
        "RefineHandEyeReprojection: estimate_distortion needs "
        "estimate_intrinsics");
  }
  // The colour camera (fx, fy, cx, cy, then the lens coefficients), when estimated: one camera
  // for all poses, starting from the recorded one. A recorded camera without a lens model gets
  // Brown-Conrady's (OpenCV's) when its distortion is estimated.
  std::array<double, kCameraParameters> intrinsics{};
  const Intrinsics* recorded = nullptr;
  DistortionModel estimated_model = DistortionModel::kNone;
  if (options.estimate_intrinsics) {
    const std::string why = WhyIntrinsicsCannotBeEstimated(corners);
    if (!why.empty()) throw std::invalid_argument("RefineHandEyeReprojection: " + why);
    for (const HandEyeCorners& c : corners) {
      if (!c.pixels.empty() && recorded == nullptr) recorded = &c.intrinsics;
    }
    if (recorded != nullptr) {
      intrinsics = {recorded->fx, recorded->fy, recorded->cx, recorded->cy};
      std::copy(recorded->coeffs.begin(), recorded->coeffs.end(), intrinsics.begin() + 4);
      estimated_model = recorded->model;
      if (options.estimate_distortion && estimated_model == DistortionModel::kNone) {
        estimated_model = DistortionModel::kBrownConrady;
      }
    }
  }
  double* intrinsics_block = recorded != nullptr ? intrinsics.data() : nullptr;
  RigidBlock x(initial.x), y(initial.fixed_from_target);
  std::vector<std::array<double, 6>> corrections(poses.size(), std::array<double, 6>{});
  double depth_scale = 1;
  int depth_residuals = 0;
  // One problem per corner noise level (the weights live in the cost functions).
  const auto build = [&](double sigma_px, ceres::Problem& problem,
                         std::vector<ceres::ResidualBlockId>* pixel_blocks) {
    int poses_used = 0;
    HandEyeRefineOptions weighted = options;
    weighted.pixel_sigma_px = sigma_px;
    for (size_t i = 0; i < poses.size(); ++i) {
      const HandEyeCorners& c = corners[i];
      if (c.pixels.size() < 4) continue;
      ++poses_used;
      const Rigid3d a_inverse = HandEyeA(poses[i], options.configuration).Inverse();
      double* correction = corrections[i].data();
      for (size_t k = 0; k < c.pixels.size(); ++k) {
        const Eigen::Vector3d ray = c.intrinsics.Deproject(c.pixels[k], 1.0);
        const ReprojectionCost base{
            a_inverse,       c.points_in_target[k], ray.head<2>(),   c.pixels[k],
            c.intrinsics.fx, c.intrinsics.fy,       estimated_model, sigma_px};
        if (intrinsics_block != nullptr && options.estimate_robot_errors) {
          pixel_blocks->push_back(problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<ReprojectionWithRobotIntrinsicsCost, 2, 4, 3, 4, 3, 6,
                                              kCameraParameters>(
                  new ReprojectionWithRobotIntrinsicsCost{base}),
              MakeLoss(weighted), x.q, x.p, y.q, y.p, correction, intrinsics_block));
        } else if (intrinsics_block != nullptr) {
          pixel_blocks->push_back(problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<ReprojectionIntrinsicsCost, 2, 4, 3, 4, 3,
                                              kCameraParameters>(
                  new ReprojectionIntrinsicsCost{base}),
              MakeLoss(weighted), x.q, x.p, y.q, y.p, intrinsics_block));
        } else if (options.estimate_robot_errors) {
          pixel_blocks->push_back(problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<ReprojectionWithRobotCost, 2, 4, 3, 4, 3, 6>(
                  new ReprojectionWithRobotCost{base}),
              MakeLoss(weighted), x.q, x.p, y.q, y.p, correction));
        } else {
          pixel_blocks->push_back(problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 4, 3, 4, 3>(
                  new ReprojectionCost(base)),
              MakeLoss(weighted), x.q, x.p, y.q, y.p));
        }
      }
      if (options.use_depth) {
        for (size_t k = 0; k < c.pixels.size(); ++k) {
          const double z = c.depth_m[k];
          if (!(z > 0) || !std::isfinite(z)) continue;
          problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<DepthCost, 1, 4, 3, 4, 3, 6, 1>(new DepthCost{
                  a_inverse, c.points_in_target[k], z, options.depth_sigma_at_1m_m * z * z}),
              new ceres::HuberLoss(3.0), x.q, x.p, y.q, y.p, correction, &depth_scale);
          ++depth_residuals;
        }
        // (Only if a depth residual uses it: a pose whose corners all lack depth adds none.)
        if (!options.estimate_robot_errors && problem.HasParameterBlock(correction)) {
          problem.SetParameterBlockConstant(correction);
        }
      }
      if (options.estimate_robot_errors) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<RobotPriorCost, 6, 6>(new RobotPriorCost{
                DegToRad(options.robot_rotation_sigma_deg), options.robot_translation_sigma_m}),
            nullptr, correction);
      }
    }
    if (depth_residuals > 0 && !options.estimate_depth_scale) {
      problem.SetParameterBlockConstant(&depth_scale);
    }
    if (intrinsics_block != nullptr && problem.HasParameterBlock(intrinsics_block)) {
      // The lens coefficients are held as recorded unless estimated; k3 always is (a hand-eye
      // sequence of one board rarely reaches the image corners where it would show), and so are
      // a rational lens's k4..k6 (they trade off against k1..k3 in the numerator).
      std::vector<int> held = {8, 9, 10, 11};
      if (!options.estimate_distortion) held = {4, 5, 6, 7, 8, 9, 10, 11};
      problem.SetManifold(intrinsics_block, new ceres::SubsetManifold(kCameraParameters, held));
    }
    return poses_used;
  };
  // With robot priors there are two noise levels, the pixels' and the robot's. The robot's is a
  // stated accuracy; the pixels' is estimated from their own residuals (variance component
  // estimation: sigma^2 <- sigma^2 * sum r^2 / redundancy, the redundancy taken as the pixel
  // residuals less all parameters, slightly conservative), and the covariance is that of the
  // problem weighted with it (factor 1). Scaling the whole covariance by the overall
  // a-posteriori factor instead would shrink the robot's share with the pixels' (over-confident
  // when the corners are better than assumed and the robot dominates). With
  // `reweight_pixels` the problem is also solved again with the estimate until it settles. Alone,
  // the pixels take the a-posteriori factor.
  const bool two_levels = options.estimate_robot_errors && options.estimate_pixel_sigma;
  double sigma_px = options.pixel_sigma_px;
  HandEyeRefineResult result;
  double first_initial_cost = 0, first_initial_rms = 0;
  for (int pass = 0;; ++pass) {
    ceres::Problem problem;
    std::vector<ceres::ResidualBlockId> pixel_blocks;
    depth_residuals = 0;
    const int poses_used = build(sigma_px, problem, &pixel_blocks);
    if (poses_used < 3) {
      result.summary.message =
          "need at least 3 poses with corners, got " + std::to_string(poses_used);
      return result;
    }
    result = Solve(problem, x, y, intrinsics_block, poses, options, start,
                   /*compute_covariance=*/options.compute_covariance && !two_levels, 0);
    result.summary.poses = poses_used;
    result.summary.pixel_sigma_px = sigma_px;
    if (!result.summary.success) return result;
    double estimate = sigma_px;
    if (two_levels) {
      ceres::Problem::EvaluateOptions evaluate;
      evaluate.residual_blocks = pixel_blocks;
      evaluate.apply_loss_function = false;
      double cost = 0;
      problem.Evaluate(evaluate, &cost, nullptr, nullptr, nullptr);
      const double redundancy =
          2.0 * static_cast<double>(pixel_blocks.size()) - FreeParameters(problem);
      if (redundancy > 0) estimate = std::max(sigma_px * std::sqrt(2 * cost / redundancy), 1e-4);
      result.summary.pixel_sigma_px = estimate;
    }
    const bool settled = !two_levels || !options.reweight_pixels ||
                         std::abs(estimate / sigma_px - 1) < 0.01 || pass >= 5;
    if (settled && two_levels && options.compute_covariance) {
      ceres::Problem weighted;
      std::vector<ceres::ResidualBlockId> unused;
      depth_residuals = 0;
      build(estimate, weighted, &unused);
      SetManifolds(weighted, x, y);
      result.summary.variance_factor = 1;
      AddCovariance(weighted, x, intrinsics_block, 1.0, &result);
    }
    if (pass == 0) {
      first_initial_cost = result.summary.initial_cost;
      first_initial_rms = result.summary.initial_rms;
    }
    if (settled) break;
    sigma_px = estimate;
  }
  // "Before" is the closed form's start (in the first pass's weights).
  result.summary.initial_cost = first_initial_cost;
  result.summary.initial_rms = first_initial_rms;
  if (intrinsics_block != nullptr && result.summary.success) {
    Intrinsics refined = *recorded;
    refined.fx = intrinsics[0];
    refined.fy = intrinsics[1];
    refined.cx = intrinsics[2];
    refined.cy = intrinsics[3];
    refined.model = estimated_model;
    std::copy(intrinsics.begin() + 4, intrinsics.end(), refined.coeffs.begin());
    result.color_intrinsics = refined;
  }
  // Pixel RMS of the refined model (with the robot corrections and intrinsics when estimated).
  double sum = 0, depth_sum = 0;
  int n = 0, depth_n = 0;
  for (size_t i = 0; i < poses.size() && result.summary.success; ++i) {
    const HandEyeCorners& c = corners[i];
    if (c.pixels.size() < 4) continue;
    Rigid3d correction;
    if (options.estimate_robot_errors) {
      const Eigen::Vector3d r(corrections[i][0], corrections[i][1], corrections[i][2]);
      correction.rotation = r.norm() > 0
                                ? Eigen::Quaterniond(Eigen::AngleAxisd(r.norm(), r.normalized()))
                                : Eigen::Quaterniond::Identity();
      correction.translation =
          Eigen::Vector3d(corrections[i][3], corrections[i][4], corrections[i][5]);
    }
    const Rigid3d cam_from_target = result.x.Inverse() * correction *
                                    HandEyeA(poses[i], options.configuration).Inverse() *
                                    result.fixed_from_target;
    const Intrinsics& camera = result.color_intrinsics ? *result.color_intrinsics : c.intrinsics;
    for (size_t k = 0; k < c.pixels.size(); ++k) {
      const Eigen::Vector3d in_cam = cam_from_target * c.points_in_target[k];
      sum += (camera.Project(in_cam) - c.pixels[k]).squaredNorm();
      ++n;
      if (options.use_depth && c.depth_m[k] > 0 && std::isfinite(c.depth_m[k])) {
        depth_sum += std::pow(depth_scale * in_cam.z() - c.depth_m[k], 2);
        ++depth_n;
      }
    }
  }
  result.summary.reprojection_rms_px = n > 0 ? std::sqrt(sum / n) : 0;
  result.summary.corners = n;
  result.summary.reprojection_ss_px2 = sum;
  {
    int poses_used = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
      if (corners[i].pixels.size() < 4) continue;
      ++poses_used;
      if (!options.estimate_robot_errors) continue;
      const double rotation_sigma_rad = DegToRad(options.robot_rotation_sigma_deg);
      for (int k = 0; k < 3; ++k) {
        result.summary.robot_prior_chi2 +=
            std::pow(corrections[i][static_cast<size_t>(k)] / rotation_sigma_rad, 2) +
            std::pow(corrections[i][static_cast<size_t>(3 + k)] / options.robot_translation_sigma_m,
                     2);
      }
      result.summary.robot_prior_components += 6;
    }
    // X and Y, each pose's robot correction, the pinhole part and the lens's k1, k2, p1, p2.
    result.summary.free_parameters =
        12 + (options.estimate_robot_errors ? 6 * poses_used : 0) +
        (intrinsics_block != nullptr ? (options.estimate_distortion ? 8 : 4) : 0);
  }
  result.summary.depth_residuals = depth_residuals;
  result.summary.depth_scale = depth_scale;
  result.summary.depth_rms_mm = depth_n > 0 ? std::sqrt(depth_sum / depth_n) * 1e3 : 0;
  result.summary.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

HandEyeRefineResult RefineHandEyePoses(const std::vector<HandEyePose>& poses,
                                       const HandEyeResult& initial,
                                       const HandEyeRefineOptions& options) {
  if (!options.Check()) throw std::invalid_argument("HandEyeRefineOptions: invalid values");
  const auto start = std::chrono::steady_clock::now();
  if (poses.size() < 3) {
    HandEyeRefineResult result;
    result.summary.message = "need at least 3 poses, got " + std::to_string(poses.size());
    return result;
  }
  RigidBlock x(initial.x), y(initial.fixed_from_target);
  ceres::Problem problem;
  for (const HandEyePose& pose : poses) {
    auto* cost = new ceres::AutoDiffCostFunction<PoseCost, 6, 4, 3, 4, 3>(
        new PoseCost{HandEyeA(pose, options.configuration).Inverse(), pose.cam_from_target,
                     options.rotation_sigma_rad, options.translation_sigma_m});
    problem.AddResidualBlock(cost, nullptr, x.q, x.p, y.q, y.p);
  }
  return Solve(problem, x, y, nullptr, poses, options, start, options.compute_covariance,
               /*variance_factor=*/0);
}

}  // namespace rgbdcal
