// Decimation filter with the semantics of the RealSense SDK's decimation_filter for Z16 depth
// (realsense.md G): each factor x factor block becomes one pixel, computed over its non-zero
// pixels only — the median for factors 2 and 3 (for an even count, the one below the middle), the
// integer mean (truncated) for 4..8 and factor 1; 0 if the block has no data.
//
// The output has floor(W / factor) x floor(H / factor) data pixels, padded with zero columns and
// rows up to the next multiple of 4. The intrinsics are those of the SDK: width/height the padded
// size, fx, fy, cx, cy divided by the factor (the SDK does not shift the principal point by the
// half-pixel that exact block averaging would need; we keep its numbers so downstream matches).
#pragma once

#include <string>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

// RS2_OPTION_FILTER_MAGNITUDE of the decimation block: [1, 8], default 2.
struct DecimationOptions {
  int factor = 2;

  static constexpr int kMaxFactor = 8;

  bool Check(std::string* why = nullptr) const;
  std::string ToString() const;
};

// The intrinsics of a decimated image (see above).
Intrinsics DecimatedIntrinsics(const Intrinsics& intrinsics, int factor);

// Decimates `depth` into `decimated` (which must not be `depth`; resized as needed). Throws
// std::logic_error if the options fail Check() or depth is not CV_16UC1.
void DecimationFilter(const DecimationOptions& options, const DepthImage& depth,
                      DepthImage* decimated);

}  // namespace rgbdcal
