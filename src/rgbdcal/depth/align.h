// Re-projection of a depth image into another camera, with the semantics of the RealSense SDK's
// rs2::align scalar reference algorithm (realsense.md B), and the reverse (colour into depth).
//
// Depth to colour, for each depth pixel (x, y) with Z16 value D != 0 (z = D * depth_units m):
//  1. its footprint corners (x - 0.5, y - 0.5) and (x + 0.5, y + 0.5) are both deprojected at the
//     same depth z (the pixel is taken as a fronto-parallel square), moved into the colour camera
//     with color_from_depth and projected with the colour intrinsics (lens model included);
//  2. each corner is rounded as int(p + 0.5) (truncation toward zero), giving the inclusive target
//     rectangle [x0..x1] x [y0..y1] (empty if x1 < x0 or y1 < y0);
//  3. if x0 < 0, y0 < 0, x1 >= Wc or y1 >= Hc the whole depth pixel is skipped (no partial splat);
//  4. D is written into every target pixel of the rectangle; a pixel already holding a value keeps
//     min(old, new) of the raw Z16, so the nearest surface wins. Zeros are never written; pixels
//     never reached stay 0 (occlusions, the region outside the depth field of view).
// The output has the colour intrinsics (size), the same depth units and stamp, and, by default,
// the SDK's values: the raw Z16 of the depth camera (kSourceZ). Because the colour camera is
// rotated and shifted, that Z is the depth *camera's* Z, not the colour camera's: deprojecting it
// with the colour intrinsics is off by (R p + t).z - p.z, up to several mm at the image edges for
// a 0.5 deg rotation. kTargetZ writes the colour camera's Z of the depth pixel's centre instead
// (rounded to depth units, z-buffered by that value), so aligned depth deprojects exactly.
// Beyond the SDK, corners that land behind the colour camera (z <= 0) skip the pixel.
//
// Colour to depth: for each depth pixel with D != 0 whose rectangle (as above) is inside the
// colour image and non-empty, the output pixel takes the colour of the rectangle's last pixel
// (x1, y1), the one the SDK visits last; no z-test; pixels with D == 0 stay black.
//
// Precision: single precision like the SDK; corner rays of the source intrinsics (rotated by
// color_from_depth) are computed once and cached per (intrinsics, rotation), so a sequence of
// frames costs one projection per corner. Distorted source intrinsics are undistorted with
// Intrinsics::Deproject (Newton, converged) where the SDK iterates 10 times.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

enum class AlignedDepthValue {
  kSourceZ,  // the SDK: the depth camera's raw Z16, z-buffered on it
  kTargetZ,  // the target camera's Z of each depth pixel's centre, z-buffered on it
};

struct AlignOptions {
  AlignedDepthValue value = AlignedDepthValue::kSourceZ;

  bool Check(std::string* why = nullptr) const;
};

struct AlignSummary {
  int64_t source_valid_pixels = 0;     // depth pixels with data
  int64_t source_splatted_pixels = 0;  // of those, written into the target
  int64_t target_valid_pixels = 0;     // target pixels with data afterwards
  // "splatted 812345/900000 depth pixels, 901234 colour pixels with depth".
  std::string ToString() const;
};

// The geometry of depth once aligned to colour: depth intrinsics := colour intrinsics,
// color_from_depth := identity, depth_aligned_to_color := true.
RgbdGeometry AlignedToColorGeometry(const RgbdGeometry& geometry);

// Keeps the corner-ray cache between frames; use one per stream (not thread-safe).
class DepthAligner {
 public:
  explicit DepthAligner(const AlignOptions& options = {});
  ~DepthAligner();
  DepthAligner(DepthAligner&&) noexcept;
  DepthAligner& operator=(DepthAligner&&) noexcept;

  const AlignOptions& options() const { return options_; }
  void set_options(const AlignOptions& options);

  // Depth (geometry.depth_intrinsics) into the colour camera (geometry.color_intrinsics) through
  // geometry.color_from_depth. `aligned` is resized to the colour size (its buffer is reused) and
  // must not be `depth`. Preconditions (std::logic_error): geometry not already aligned, valid
  // intrinsics, depth CV_16UC1 of the depth intrinsics' size.
  void AlignDepthToColor(const DepthImage& depth, const RgbdGeometry& geometry, DepthImage* aligned,
                         AlignSummary* summary = nullptr);

  // Colour into the depth camera (output of the depth size, black where there is no depth).
  // Preconditions as above, plus colour CV_8UC3 of the colour intrinsics' size.
  void AlignColorToDepth(const ColorImage& color, const DepthImage& depth,
                         const RgbdGeometry& geometry, ColorImage* aligned,
                         AlignSummary* summary = nullptr);

 private:
  struct Cache;
  AlignOptions options_;
  std::unique_ptr<Cache> cache_;
};

// Convenience forms; they keep a per-thread DepthAligner, so the ray cache survives across calls.
DepthImage AlignDepthToColor(const DepthImage& depth, const RgbdGeometry& geometry,
                             const AlignOptions& options = {}, AlignSummary* summary = nullptr);
ColorImage AlignColorToDepth(const ColorImage& color, const DepthImage& depth,
                             const RgbdGeometry& geometry, AlignSummary* summary = nullptr);

}  // namespace rgbdcal
