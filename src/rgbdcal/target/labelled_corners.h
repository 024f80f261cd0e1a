// Labelled marker corners and their 3-D points from depth (paper §2.4.3-2.4.4, eq. 5-7 and 10).
//
// Every detected corner j of marker `id` on board `b` gets label = id * 4 + j (eq. 10); pairs of
// views are matched by (board, label). Its 3-D point comes from a depth image aligned to the
// colour camera (depth pixel (u, v) is colour pixel (u, v); deprojected with the colour
// intrinsics), in the colour camera frame (x right, y down, z forward; metres), two ways:
//  - kPaper: as the authors' program does: the depth value at the corner's pixel rounded to the
//    nearest integer position, deprojected at that integer pixel (eq. 5-7:
//    z = depth * depth_units, x = (u - cx) / fx * z, y = (v - cy) / fy * z; Intrinsics::Deproject,
//    which equals eq. 5-7 for RealSense's distortion-free aligned depth). Up to 0.5 px of
//    position error from the rounding, and one pixel's depth noise.
//  - kRobust: a plane fitted to the valid depth in a window around the corner, evaluated at the
//    sub-pixel corner. A plane's inverse depth is linear in the normalised image coordinates
//    (1/z = a x + b y + c for x = X/Z, y = Y/Z), so the fit is linear and exact for a flat board at
//    any tilt. Flying pixels and other outliers are rejected first against the window's median
//    depth, then iteratively against the plane (residual above `outlier_sigma` robust standard
//    deviations, floored at `min_outlier_threshold_m`).
// A corner has no point when its depth is missing (0), outside [min_depth_m, max_depth_m], off the
// image, or (robust) when too few valid pixels remain for a well-conditioned plane.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/detect.h"

namespace rgbdcal {

enum class CornerDepthMode { kPaper, kRobust };
// "paper" / "robust".
const char* CornerDepthModeName(CornerDepthMode mode);
std::optional<CornerDepthMode> ParseCornerDepthMode(const std::string& name);

struct LabelledCorner {
  int board = 0;                                    // index into RigSpec::boards
  int marker_id = 0;                                // dictionary id
  int corner = 0;                                   // j = 0..3, OpenCV's order (board.h)
  int label = 0;                                    // marker_id * 4 + corner
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // sub-pixel colour pixel
  bool has_point = false;
  Eigen::Vector3d point_in_cam = Eigen::Vector3d::Zero();  // colour camera frame, metres
  int depth_samples = 0;  // depth pixels the point rests on (1 in paper mode)
};

// The labelled corners of every marker assigned to a board, in detection order.
std::vector<LabelledCorner> LabelCorners(const Detection& detection);

struct CornerDepthOptions {
  CornerDepthMode mode = CornerDepthMode::kRobust;
  double min_depth_m = 0.1;  // valid depth range
  double max_depth_m = 10.0;
  // Robust mode only.
  int window_radius_px = 4;  // square window of (2r + 1)^2 depth pixels around the corner
  int min_samples = 12;      // inliers needed for the plane
  double outlier_sigma = 3.0;
  double min_outlier_threshold_m = 0.0015;  // at 1 m; scales with z^2 (RealSense depth noise)
  int max_iterations = 5;

  bool Check() const;
};

struct CornerDepthSummary {
  bool success = false;  // at least one corner has a point
  std::string message;
  CornerDepthMode mode = CornerDepthMode::kRobust;
  int num_corners = 0;
  int num_with_point = 0;
  int num_no_depth = 0;  // corners without a valid point
};

struct CornerPoints {
  std::vector<LabelledCorner> corners;
  CornerDepthSummary summary;
};

// Adds 3-D points to `corners` from `depth_in_color` (aligned to the colour camera). Throws
// InputError if the depth image's size differs from `color_intrinsics`' (depth not aligned).
CornerPoints LiftCorners(std::vector<LabelledCorner> corners, const DepthImage& depth_in_color,
                         const Intrinsics& color_intrinsics,
                         const CornerDepthOptions& options = {});

// One corner's point (the work of LiftCorners); nullopt when it has none. `samples` receives the
// number of depth pixels used.
std::optional<Eigen::Vector3d> CornerPoint(const Eigen::Vector2d& pixel,
                                           const DepthImage& depth_in_color,
                                           const Intrinsics& color_intrinsics,
                                           const CornerDepthOptions& options,
                                           int* samples = nullptr);

}  // namespace rgbdcal
