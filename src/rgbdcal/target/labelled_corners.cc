#include "rgbdcal/target/labelled_corners.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "rgbdcal/geometry/symmetric_eigen.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/statistics.h"

namespace rgbdcal {
namespace {

struct DepthSample {
  Eigen::Vector2d normalized;  // X/Z, Y/Z of the pixel's ray
  double z = 0;
};

std::optional<Eigen::Vector3d> PaperPoint(const Eigen::Vector2d& pixel, const DepthImage& depth,
                                          const Intrinsics& intrinsics,
                                          const CornerDepthOptions& options) {
  const long u = std::lround(pixel.x());
  const long v = std::lround(pixel.y());
  if (u < 0 || v < 0 || u >= depth.width() || v >= depth.height()) return std::nullopt;
  const double z = depth.DepthMetersAt(static_cast<int>(u), static_cast<int>(v));
  if (z <= 0 || z < options.min_depth_m || z > options.max_depth_m) return std::nullopt;
  return intrinsics.Deproject(Eigen::Vector2d(static_cast<double>(u), static_cast<double>(v)), z);
}

// Least-squares 1/z = a x + b y + c over `inliers`; nullopt if ill-conditioned.
std::optional<Eigen::Vector3d> FitInverseDepthPlane(const std::vector<DepthSample>& samples,
                                                    const std::vector<bool>& inlier) {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  int count = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (inlier[i]) {
      mean += samples[i].normalized;
      ++count;
    }
  }
  if (count < 3) return std::nullopt;
  mean /= count;
  // Centred coordinates keep the system well scaled (x, y span ~1e-2 in a window).
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!inlier[i]) continue;
    const Eigen::Vector3d row(samples[i].normalized.x() - mean.x(),
                              samples[i].normalized.y() - mean.y(), 1.0);
    normal += row * row.transpose();
    rhs += row / samples[i].z;
  }
  // The spread of the samples in both image directions must support a tilt estimate.
  const Eigen::Vector2d spread =
      DecomposeSymmetric(Eigen::Matrix2d(normal.topLeftCorner<2, 2>() / count)).values;
  if (spread(0) <= 1e-3 * spread(1) || spread(0) <= 0) {
    return std::nullopt;
  }
  const Eigen::Vector3d centred = normal.ldlt().solve(rhs);
  // Back to uncentred: 1/z = a (x - mx) + b (y - my) + c'.
  return Eigen::Vector3d(centred(0), centred(1),
                         centred(2) - centred(0) * mean.x() - centred(1) * mean.y());
}

std::optional<Eigen::Vector3d> RobustPoint(const Eigen::Vector2d& pixel, const DepthImage& depth,
                                           const Intrinsics& intrinsics,
                                           const CornerDepthOptions& options, int* used) {
  const long cu = std::lround(pixel.x());
  const long cv = std::lround(pixel.y());
  const int r = options.window_radius_px;
  std::vector<DepthSample> samples;
  samples.reserve((2 * r + 1) * (2 * r + 1));
  for (long v = cv - r; v <= cv + r; ++v) {
    if (v < 0 || v >= depth.height()) continue;
    for (long u = cu - r; u <= cu + r; ++u) {
      if (u < 0 || u >= depth.width()) continue;
      const double z = depth.DepthMetersAt(static_cast<int>(u), static_cast<int>(v));
      if (z <= 0 || z < options.min_depth_m || z > options.max_depth_m) continue;
      DepthSample sample;
      sample.normalized =
          intrinsics.Deproject(Eigen::Vector2d(static_cast<double>(u), static_cast<double>(v)), 1.0)
              .head<2>();
      sample.z = z;
      samples.push_back(sample);
    }
  }
  if (static_cast<int>(samples.size()) < options.min_samples) return std::nullopt;

  // Flying pixels first: far from the window's median depth (beyond what the tilt explains).
  std::vector<double> zs;
  for (const DepthSample& s : samples) zs.push_back(s.z);
  const double median_z = Median(zs);
  std::vector<double> deviations;
  for (const double z : zs) deviations.push_back(std::abs(z - median_z));
  const double floor_m = options.min_outlier_threshold_m * median_z * median_z;
  const double gate = std::max(options.outlier_sigma * 1.4826 * Median(deviations), 3 * floor_m);
  std::vector<bool> inlier(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) inlier[i] = std::abs(zs[i] - median_z) <= gate;

  std::optional<Eigen::Vector3d> plane;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    if (std::count(inlier.begin(), inlier.end(), true) < options.min_samples) return std::nullopt;
    plane = FitInverseDepthPlane(samples, inlier);
    if (!plane) return std::nullopt;
    std::vector<double> residuals(samples.size());
    std::vector<double> inlier_residuals;
    for (size_t i = 0; i < samples.size(); ++i) {
      const double inverse = plane->x() * samples[i].normalized.x() +
                             plane->y() * samples[i].normalized.y() + plane->z();
      residuals[i] = inverse > 0 ? std::abs(samples[i].z - 1.0 / inverse) : 1e9;
      if (inlier[i]) inlier_residuals.push_back(residuals[i]);
    }
    const double threshold =
        std::max(options.outlier_sigma * 1.4826 * Median(inlier_residuals), floor_m);
    bool changed = false;
    for (size_t i = 0; i < samples.size(); ++i) {
      const bool keep = residuals[i] <= threshold;
      changed |= keep != inlier[i];
      inlier[i] = keep;
    }
    if (!changed) break;
  }
  const int count = static_cast<int>(std::count(inlier.begin(), inlier.end(), true));
  if (count < options.min_samples) return std::nullopt;
  plane = FitInverseDepthPlane(samples, inlier);
  if (!plane) return std::nullopt;
  const Eigen::Vector2d at = intrinsics.Deproject(pixel, 1.0).head<2>();
  const double inverse = plane->x() * at.x() + plane->y() * at.y() + plane->z();
  if (!(inverse > 0)) return std::nullopt;
  const double z = 1.0 / inverse;
  if (z < options.min_depth_m || z > options.max_depth_m) return std::nullopt;
  if (used) *used = count;
  return Eigen::Vector3d(at.x() * z, at.y() * z, z);
}

}  // namespace

const char* CornerDepthModeName(CornerDepthMode mode) {
  return mode == CornerDepthMode::kPaper ? "paper" : "robust";
}

std::optional<CornerDepthMode> ParseCornerDepthMode(const std::string& name) {
  if (name == "paper") return CornerDepthMode::kPaper;
  if (name == "robust") return CornerDepthMode::kRobust;
  return std::nullopt;
}

bool CornerDepthOptions::Check() const {
  return min_depth_m >= 0 && max_depth_m > min_depth_m && window_radius_px >= 1 &&
         window_radius_px <= 50 && min_samples >= 3 && outlier_sigma > 0 &&
         min_outlier_threshold_m >= 0 && max_iterations >= 1;
}

std::vector<LabelledCorner> LabelCorners(const Detection& detection) {
  std::vector<LabelledCorner> corners;
  for (const MarkerDetection& marker : detection.markers) {
    if (marker.board < 0) continue;
    for (int j = 0; j < 4; ++j) {
      LabelledCorner corner;
      corner.board = marker.board;
      corner.marker_id = marker.id;
      corner.corner = j;
      corner.label = MakeLabel(marker.id, j);
      corner.pixel = marker.corners[j];
      corners.push_back(corner);
    }
  }
  return corners;
}

std::optional<Eigen::Vector3d> CornerPoint(const Eigen::Vector2d& pixel,
                                           const DepthImage& depth_in_color,
                                           const Intrinsics& color_intrinsics,
                                           const CornerDepthOptions& options, int* samples) {
  if (!pixel.allFinite()) return std::nullopt;
  if (options.mode == CornerDepthMode::kPaper) {
    std::optional<Eigen::Vector3d> point =
        PaperPoint(pixel, depth_in_color, color_intrinsics, options);
    if (point && samples) *samples = 1;
    return point;
  }
  return RobustPoint(pixel, depth_in_color, color_intrinsics, options, samples);
}

CornerPoints LiftCorners(std::vector<LabelledCorner> corners, const DepthImage& depth_in_color,
                         const Intrinsics& color_intrinsics, const CornerDepthOptions& options) {
  THROW_CHECK(options.Check()) << "invalid CornerDepthOptions";
  if (depth_in_color.width() != color_intrinsics.width ||
      depth_in_color.height() != color_intrinsics.height) {
    throw InputError("depth image is " + std::to_string(depth_in_color.width()) + "x" +
                     std::to_string(depth_in_color.height()) + " but the colour camera is " +
                     std::to_string(color_intrinsics.width) + "x" +
                     std::to_string(color_intrinsics.height) +
                     ": 3-D corners need depth aligned to colour");
  }
  CornerPoints result;
  result.summary.mode = options.mode;
  for (LabelledCorner& corner : corners) {
    int samples = 0;
    const std::optional<Eigen::Vector3d> point =
        CornerPoint(corner.pixel, depth_in_color, color_intrinsics, options, &samples);
    corner.has_point = point.has_value();
    corner.point_in_cam = point.value_or(Eigen::Vector3d::Zero());
    corner.depth_samples = point ? samples : 0;
    ++result.summary.num_corners;
    if (point) {
      ++result.summary.num_with_point;
    } else {
      ++result.summary.num_no_depth;
    }
  }
  result.summary.success = result.summary.num_with_point > 0;
  result.summary.message = std::to_string(result.summary.num_with_point) + " of " +
                           std::to_string(result.summary.num_corners) + " corners have a " +
                           CornerDepthModeName(options.mode) + " 3-D point";
  if (result.summary.num_no_depth > 0) {
    result.summary.message +=
        "; " + std::to_string(result.summary.num_no_depth) + " without valid depth";
  }
  result.corners = std::move(corners);
  return result;
}

}  // namespace rgbdcal
