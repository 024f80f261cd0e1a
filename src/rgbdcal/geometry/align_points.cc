#include "rgbdcal/geometry/align_points.h"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

#include "rgbdcal/util/error.h"

namespace rgbdcal {

AlignPointsResult AlignPoints(const std::vector<Eigen::Vector3d>& points_in_source,
                              const std::vector<Eigen::Vector3d>& points_in_target,
                              const std::vector<double>& weights,
                              const AlignPointsOptions& options) {
  THROW_CHECK(options.Check());
  const size_t n = points_in_source.size();
  if (points_in_target.size() != n) {
    throw std::invalid_argument("AlignPoints: source and target point counts differ");
  }
  if (!weights.empty() && weights.size() != n) {
    throw std::invalid_argument("AlignPoints: weight count differs from point count");
  }
  AlignPointsResult result;
  result.summary.num_points = n;

  double total_weight = 0;
  size_t num_weighted = 0;
  Eigen::Vector3d source_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!std::isfinite(w) || w < 0) {
      throw std::invalid_argument("AlignPoints: weights must be finite and >= 0");
    }
    if (!points_in_source[i].allFinite() || !points_in_target[i].allFinite()) {
      throw std::invalid_argument("AlignPoints: non-finite point");
    }
    if (w > 0) ++num_weighted;
    total_weight += w;
    source_mean += w * points_in_source[i];
    target_mean += w * points_in_target[i];
  }
  if (num_weighted < 3 || total_weight <= 0) {
    result.summary.message =
        "need at least 3 points with positive weight, got " + std::to_string(num_weighted);
    return result;
  }
  source_mean /= total_weight;
  target_mean /= total_weight;

  // Cross-covariance (Umeyama eq. 38) and source variance (eq. 36), weighted.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double source_variance = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const Eigen::Vector3d source = points_in_source[i] - source_mean;
    covariance += w * (points_in_target[i] - target_mean) * source.transpose();
    source_variance += w * source.squaredNorm();
  }
  covariance /= total_weight;
  source_variance /= total_weight;

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular = svd.singularValues();
  if (!(singular(0) > 0) || singular(1) < options.min_singular_value_ratio * singular(0)) {
    result.summary.message = "points are collinear or coincident: rotation is not determined";
    return result;
  }
  // Eq. 43: flip the smallest axis when U V^T would be a reflection.
  Eigen::Vector3d s = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) s(2) = -1;
  const Eigen::Matrix3d rotation = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  const double scale = options.estimate_scale ? singular.dot(s) / source_variance : 1.0;  // eq. 42
  result.scale = scale;
  result.target_from_source =
      Rigid3d(rotation, target_mean - scale * rotation * source_mean);  // eq. 41

  double squared_residual = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const Eigen::Vector3d predicted =
        scale * (rotation * points_in_source[i]) + result.target_from_source.translation;
    squared_residual += w * (points_in_target[i] - predicted).squaredNorm();
  }
  result.summary.rms_residual_m = std::sqrt(squared_residual / total_weight);
  result.summary.success = true;
  result.summary.message = "ok";
  return result;
}

}  // namespace rgbdcal
