// Threshold filter with the semantics of the RealSense SDK's threshold block (realsense.md G):
// depth outside [min_m, max_m] (inclusive bounds, compared in single precision as
// depth_units * Z16 like the SDK) becomes 0.
#pragma once

#include <string>

#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// Ranges and defaults as the SDK's (RS2_OPTION_MIN_DISTANCE / MAX_DISTANCE): 0..16 m, 0.1 and 4 m.
struct ThresholdOptions {
  double min_m = 0.1;
  double max_m = 4.0;

  static constexpr double kMaxDistanceM = 16.0;

  // 0 <= min_m <= max_m <= 16.
  bool Check(std::string* why = nullptr) const;
  std::string ToString() const;
};

// In place. Throws std::logic_error if the options fail Check() or depth is not CV_16UC1.
void ThresholdFilter(const ThresholdOptions& options, DepthImage* depth);

}  // namespace rgbdcal
