// Deprojection of depth images into (coloured) point clouds: the paper's eq. 5-7,
//   z = Z16 * depth_units,  x = (u - cx) / fx * z,  y = (v - cy) / fy * z,
// generalised to the lens models of Intrinsics (RealSense depth has none; eq. 7 of the paper has a
// typo, y uses the row index v), plus the paper's pass-through on z (its program keeps
// 0.4 m < z < 1.5 m).
//
// Clouds are plain arrays; the Open3D adapter converts them. Frames: points are in the camera
// frame of the intrinsics used to deproject — the depth camera for raw depth, the colour camera
// for depth aligned to colour (RgbdGeometry::depth_aligned_to_color).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

// A point cloud as parallel arrays: points_m[i] has colour colors_rgb[i] (if any) and came from
// pixel pixels[i] = (u, v) (if requested). Points are in raster order of their pixels.
struct PointCloud {
  std::vector<Eigen::Vector3f> points_m;           // metres, in the deprojecting camera's frame
  std::vector<std::array<uint8_t, 3>> colors_rgb;  // empty, or one per point (R, G, B)
  std::vector<Eigen::Vector2i> pixels;             // empty, or one per point: (u = column, v = row)

  size_t size() const { return points_m.size(); }
  bool empty() const { return points_m.empty(); }
  bool has_colors() const { return !colors_rgb.empty(); }
  bool has_pixels() const { return !pixels.empty(); }
  // Empties the arrays, keeping their capacity.
  void clear();
};

struct DeprojectOptions {
  // Keep points with min_z_m < z < max_z_m (strict, as the paper's program); z along the optical
  // axis. The defaults keep every pixel with data; Paper() gives the paper's 0.4 .. 1.5 m.
  double min_z_m = 0.0;
  double max_z_m = std::numeric_limits<double>::infinity();
  // Fill PointCloud::pixels.
  bool keep_pixels = false;
  // For unaligned depth: drop points whose colour pixel lies outside the colour image (otherwise
  // they are kept, black).
  bool drop_uncolored = true;

  static DeprojectOptions Paper();
  // 0 <= min_z_m < max_z_m (max may be infinite); neither NaN.
  bool Check(std::string* why = nullptr) const;
};

// Depth only: every pixel with data in the z range, deprojected with `intrinsics` (the depth
// image's own; for aligned depth, the colour intrinsics). `cloud` is overwritten; its capacity is
// reused. Throws std::logic_error on invalid options or intrinsics, or a depth image that is not
// CV_16UC1 of the intrinsics' size.
void DeprojectDepth(const DepthImage& depth, const Intrinsics& intrinsics,
                    const DeprojectOptions& options, PointCloud* cloud);
PointCloud DeprojectDepth(const DepthImage& depth, const Intrinsics& intrinsics,
                          const DeprojectOptions& options = {});

// Coloured cloud. If geometry.depth_aligned_to_color, depth has the colour size and pixel (u, v)
// takes colour (u, v); points are in the colour camera frame, deprojected with
// geometry.depth_intrinsics (== the colour intrinsics). Otherwise points are in the depth camera
// frame and take the colour of the pixel nearest to their projection into the colour camera
// (through color_from_depth; no occlusion test). Preconditions as DeprojectDepth, plus colour
// CV_8UC3 of the colour intrinsics' size.
void DeprojectRgbd(const DepthImage& depth, const ColorImage& color, const RgbdGeometry& geometry,
                   const DeprojectOptions& options, PointCloud* cloud);
PointCloud DeprojectRgbd(const DepthImage& depth, const ColorImage& color,
                         const RgbdGeometry& geometry, const DeprojectOptions& options = {});

// The point seen at depth pixel (u, v), as the paper's labelled points: nullopt if the pixel is
// outside the image or has no data.
std::optional<Eigen::Vector3d> DeprojectPixel(const DepthImage& depth, const Intrinsics& intrinsics,
                                              int u, int v);

}  // namespace rgbdcal
