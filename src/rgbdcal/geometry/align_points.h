// Least-squares alignment of two corresponding point sets: Kabsch (rigid) and Umeyama (similarity).
//
// Finds s, R, t minimising sum_i w_i * || x_in_target_i - (s * R * x_in_source_i + t) ||^2
// (Umeyama, "Least-squares estimation of transformation parameters between two point patterns",
// IEEE PAMI 13(4), 1991; with weights as in the weighted Procrustes problem). With
// `estimate_scale = false`, s = 1 and this is the Kabsch solution. A reflection is never returned.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

struct AlignPointsOptions {
  // Estimate a scale too (Umeyama's similarity). Otherwise the transform is rigid (Kabsch).
  bool estimate_scale = false;
  // Configurations whose cross-covariance has sigma_2 / sigma_1 below this ratio (collinear or
  // coincident points) do not determine a rotation and are reported as failures.
  double min_singular_value_ratio = 1e-9;

  bool Check() const { return min_singular_value_ratio >= 0; }
};

struct AlignPointsSummary {
  bool success = false;
  std::string message;
  size_t num_points = 0;
  // Weighted RMS of || x_in_target - (s R x_in_source + t) || after alignment, metres.
  double rms_residual_m = 0;
};

struct AlignPointsResult {
  Rigid3d target_from_source;
  double scale = 1.0;
  AlignPointsSummary summary;
};

// `weights` is empty (all ones) or holds one non-negative finite weight per point. Throws
// std::invalid_argument for mismatched sizes, negative or non-finite weights or non-finite points;
// returns success=false for fewer than three points with positive weight, or a degenerate layout.
AlignPointsResult AlignPoints(const std::vector<Eigen::Vector3d>& points_in_source,
                              const std::vector<Eigen::Vector3d>& points_in_target,
                              const std::vector<double>& weights = {},
                              const AlignPointsOptions& options = {});

}  // namespace rgbdcal
