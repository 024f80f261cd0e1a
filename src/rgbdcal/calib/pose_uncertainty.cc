#include "rgbdcal/calib/pose_uncertainty.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {
namespace {

// exp(d_rotation) * pose, translated by d_translation: the error convention of the header.
Rigid3d LeftPerturbed(const Rigid3d& pose, const Eigen::Matrix<double, 6, 1>& d) {
  return Rigid3d(QuaternionFromRotationVector(d.head<3>()) * pose.rotation,
                 pose.translation + d.tail<3>());
}

// The error of `estimate` about `reference` in that convention.
Eigen::Matrix<double, 6, 1> LeftError(const Rigid3d& estimate, const Rigid3d& reference) {
  const Eigen::AngleAxisd turn(estimate.rotation * reference.rotation.conjugate());
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = turn.angle() * turn.axis();
  d.tail<3>() = estimate.translation - reference.translation;
  return d;
}

// A robot pose's, the hand-eye's or a rig board's error: right-multiplied, as the bundle's priors
// apply them (base_from_tcp * E, tcp_from_cam * F, rig_from_board * G).
Rigid3d RandomError(double sigma_m, double sigma_deg, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  Eigen::Vector3d r, t;
  for (int k = 0; k < 3; ++k) r(k) = normal(rng);
  for (int k = 0; k < 3; ++k) t(k) = normal(rng);
  return Rigid3d(QuaternionFromRotationVector(DegToRad(sigma_deg) * r), sigma_m * t);
}

}  // namespace

PoseErrorBudget BudgetOf(const BundleOptions& options) {
  PoseErrorBudget budget;
  budget.robot_translation_m = options.robot_translation_sigma_m;
  budget.robot_rotation_deg = options.robot_rotation_sigma_deg;
  budget.handeye_translation_m = options.handeye_translation_sigma_m;
  budget.handeye_rotation_deg = options.handeye_rotation_sigma_deg;
  budget.rig_translation_m = options.rig_translation_sigma_m;
  budget.rig_rotation_deg = options.rig_rotation_sigma_deg;
  return budget;
}

std::optional<Matrix6d> PnpPoseCovariance(const std::vector<Eigen::Vector2d>& pixels,
                                          const std::vector<Eigen::Vector3d>& points_in_board,
                                          const Intrinsics& intrinsics,
                                          const Rigid3d& cam_from_board, double* pixel_sigma_px) {
  const size_t n = std::min(pixels.size(), points_in_board.size());
  if (n < 4) return std::nullopt;
  Matrix6d normal = Matrix6d::Zero();
  double sum_sq = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = cam_from_board * points_in_board[i];
    if (!(x.z() > 0)) return std::nullopt;
    sum_sq += (intrinsics.Project(x) - pixels[i]).squaredNorm();
    // The pinhole's Jacobian (the lens model's is second order at these residuals); the point
    // moves by d_rotation x (R X) + d_translation = -[R X]x d_rotation + d_translation.
    const Eigen::Vector3d rotated = x - cam_from_board.translation;
    Eigen::Matrix<double, 2, 3> projection;
    projection << intrinsics.fx / x.z(), 0, -intrinsics.fx * x.x() / (x.z() * x.z()), 0,
        intrinsics.fy / x.z(), -intrinsics.fy * x.y() / (x.z() * x.z());
    Eigen::Matrix<double, 3, 6> motion;
    motion << -Skew(rotated), Eigen::Matrix3d::Identity();
    const Eigen::Matrix<double, 2, 6> jacobian = projection * motion;
    normal += jacobian.transpose() * jacobian;
  }
  const double sigma_px = std::sqrt(sum_sq / static_cast<double>(2 * n - 6));
  if (pixel_sigma_px) *pixel_sigma_px = sigma_px;
  const Eigen::LDLT<Matrix6d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return std::nullopt;
  return Matrix6d(sigma_px * sigma_px * ldlt.solve(Matrix6d::Identity()));
}

std::map<int, Matrix6d> PredictPoseCovariance(ChainMethod method,
                                              const std::vector<UncertainView>& views,
                                              const RigSpec& rig, const Rigid3d& tcp_from_cam,
                                              const PoseErrorBudget& budget, int anchor,
                                              int samples, uint64_t seed) {
  std::vector<PoseObservation> observations;
  for (const UncertainView& view : views) observations.push_back(view.observation);
  const auto run = [&](const std::vector<PoseObservation>& inputs, const RigSpec& spec,
                       const Rigid3d& hand_eye) {
    return method == ChainMethod::kTcp ? EstimateTcpPoses(inputs, hand_eye)
                                       : EstimateRigChainPoses(inputs, spec, hand_eye, anchor);
  };
  const PoseMethodResult nominal = run(observations, rig, tcp_from_cam);
  // Square roots of the board poses' covariances, to draw from them.
  std::vector<std::optional<Eigen::Matrix<double, 6, 6>>> roots(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    if (!views[i].cam_from_board_covariance) continue;
    const Eigen::LLT<Matrix6d> llt(*views[i].cam_from_board_covariance);
    if (llt.info() == Eigen::Success) roots[i] = llt.matrixL();
  }
  std::map<int, Matrix6d> covariance;
  for (const auto& [camera, pose] : nominal.base_from_cam) covariance[camera].setZero();
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 3);
  std::normal_distribution<double> normal(0, 1);
  int used = 0;
  for (int s = 0; s < samples; ++s) {
    std::vector<PoseObservation> perturbed = observations;
    for (size_t i = 0; i < perturbed.size(); ++i) {
      if (perturbed[i].base_from_tcp) {
        perturbed[i].base_from_tcp =
            *perturbed[i].base_from_tcp *
            RandomError(budget.robot_translation_m, budget.robot_rotation_deg, rng);
      }
      if (perturbed[i].cam_from_board && roots[i]) {
        Eigen::Matrix<double, 6, 1> z;
        for (int k = 0; k < 6; ++k) z(k) = normal(rng);
        perturbed[i].cam_from_board = LeftPerturbed(*perturbed[i].cam_from_board, *roots[i] * z);
      }
    }
    RigSpec built = rig;
    for (size_t b = 1; b < built.boards.size(); ++b) {
      built.boards[b].rig_from_board =
          built.boards[b].rig_from_board *
          RandomError(budget.rig_translation_m, budget.rig_rotation_deg, rng);
    }
    const Rigid3d hand_eye =
        tcp_from_cam * RandomError(budget.handeye_translation_m, budget.handeye_rotation_deg, rng);
    const PoseMethodResult sample = run(perturbed, built, hand_eye);
    bool complete = true;
    for (const auto& [camera, pose] : nominal.base_from_cam) {
      complete = complete && sample.base_from_cam.count(camera);
    }
    if (!complete) continue;
    for (const auto& [camera, pose] : nominal.base_from_cam) {
      const Eigen::Matrix<double, 6, 1> d = LeftError(sample.base_from_cam.at(camera), pose);
      covariance[camera] += d * d.transpose();
    }
    ++used;
  }
  if (used == 0) return {};
  for (auto& [camera, c] : covariance) c /= used;
  return covariance;
}

double PredictedRmsDisplacement(const Matrix6d& covariance, const Eigen::Vector3d& camera_centre,
                                const std::vector<Eigen::Vector3d>& points_in_base) {
  if (points_in_base.empty()) return 0;
  double sum = 0;
  for (const Eigen::Vector3d& x : points_in_base) {
    // The point moves by d_rotation x (x - centre) + d_centre.
    Eigen::Matrix<double, 3, 6> jacobian;
    jacobian << -Skew(x - camera_centre), Eigen::Matrix3d::Identity();
    sum += (jacobian * covariance * jacobian.transpose()).trace();
  }
  return std::sqrt(std::max(0.0, sum / static_cast<double>(points_in_base.size())));
}

}  // namespace rgbdcal
