// Edge-preserving spatial filter with the semantics of the RealSense SDK's spatial_filter
// (realsense.md C): a recursive exponential moving average along rows and columns that restarts at
// edges, plus optional horizontal hole filling.
//
// One iteration ("magnitude") is a full horizontal pass (each row left->right, then right->left)
// followed by a full vertical pass (each column top->bottom, then bottom->top); every scan works in
// place on the previous scan's output. `delta` is in the units of the data: 1/32 px when the image
// is disparity (the recommended chain), depth units when it is Z16. It is not converted: delta 20
// in disparity is ~3 mm at 0.5 m and ~48 mm at 2 m on a D415 at 1280x720.
//
// Disparity (float) path, realsense.md C "Float (disparity) path" — the one the SDK's chain uses:
//  - a value is valid if > 0; the first element of a scan is never modified;
//  - an element is blended, out = alpha * v + (1 - alpha) * state, only if it and its predecessor
//    in the scan are both valid and their *raw* values differ by less than delta; otherwise it is
//    left as is and the scan restarts from it; holes stay holes;
//  - after all iterations, if holes_fill != 0, a row-only hole pass with radius R: left->right,
//    each zero copies its left neighbour for at most R-1 consecutive zeros, then right->left the
//    same from the right. A gap of g zeros is filled completely if g <= 2(R-1): from both sides.
//    (The SDK reads past the row end for the right neighbour of the last pixel; we treat it as
//    no data.) NaN counts as no data (the SDK's sign-bit test would call +NaN valid).
//
// Z16 path (realsense.md C "Integer (Z16) path"; the SDK does not recommend filtering depth):
// results are rounded (+0.5, truncated); "valid" is >= 1. Per row, left->right over x = 1..W-2
// against the *filtered* left neighbour, blending when 1 <= |diff| <= delta; right->left over
// x = W-2..0, blending when |diff| <= delta, where the current pixel must be > 1 to count as valid.
// If holes_fill != 0, the hole filling happens inside these horizontal scans of every iteration: a
// hole next to a valid (filtered) neighbour copies it, at most R-1 times in a row; the counter is
// reset only by a pair of valid neighbours. Top->bottom blends whenever |upper - lower| < delta,
// without a validity test (so values below delta smear into holes), bottom->top needs both valid.
#pragma once

#include <string>

#include "rgbdcal/depth/disparity.h"
#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// Option names, ranges and defaults as the SDK's (RS2_OPTION_FILTER_SMOOTH_ALPHA, _SMOOTH_DELTA,
// _FILTER_MAGNITUDE, _HOLES_FILL). The defaults are the SDK's and realsense-viewer's.
struct SpatialFilterOptions {
  float alpha = 0.5f;  // weight of the current pixel, [0.25, 1]; 1 = no smoothing
  int delta = 20;      // edge threshold in data units, [1, 50]
  int magnitude = 2;   // iterations, [1, 5]
  int holes_fill = 0;  // 0 off; 1, 2, 3, 4 -> radius 2, 4, 8, 16; 5 -> "unlimited" (255)

  static constexpr float kMinAlpha = 0.25f, kMaxAlpha = 1.0f;
  static constexpr int kMinDelta = 1, kMaxDelta = 50;
  static constexpr int kMinMagnitude = 1, kMaxMagnitude = 5;
  static constexpr int kMaxHolesFill = 5;

  // True if every option is within its range; otherwise false and the reason in `why`.
  bool Check(std::string* why = nullptr) const;
  // The hole-filling radius R of `holes_fill` (0 when off).
  int HoleFillRadius() const;
  // "alpha=0.5 delta=20 magnitude=2 holes_fill=0".
  std::string ToString() const;
};

// Filters a disparity image in place (the float path). Throws std::logic_error if the options fail
// Check() or the image is not CV_32FC1.
void SpatialFilter(const SpatialFilterOptions& options, DisparityImage* disparity);

// Filters a Z16 depth image in place (the integer path). Throws std::logic_error if the options
// fail Check() or the image is not CV_16UC1.
void SpatialFilter(const SpatialFilterOptions& options, DepthImage* depth);

}  // namespace rgbdcal
