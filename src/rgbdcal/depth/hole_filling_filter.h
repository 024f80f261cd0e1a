// Hole-filling filter with the semantics of the RealSense SDK's hole_filling_filter
// (realsense.md G): every pixel without data takes a value from neighbours already visited.
//
// Modes (RS2_OPTION_HOLES_FILL of this block, default kFarthestFromAround):
//  - kFillFromLeft: each row left->right from x = 1, a hole copies its left neighbour (in place,
//    so a gap fills completely from its left end; a gap at the row start stays).
//  - kFarthestFromAround and kNearestFromAround: an in-place left->right raster over rows
//    1..H-2 and columns 1..W-1 (the first and last rows and the first column stay as they are).
//    A hole looks at up, up-left, left, down-left and down, where up, up-left and left are
//    already filled values:
//      farthest: the numerically largest of the five (in depth the farthest surface; in
//                disparity, where the SDK's chain runs it, the *nearest*);
//      nearest:  starts from "up" and takes any smaller non-zero neighbour. Note: when "up" is
//                itself a hole the result stays 0 — the SDK's code behaves so, although its
//                description ("smallest non-zero neighbour") suggests otherwise.
// "No data" is 0 for Z16 and exactly +0.0 for disparity.
#pragma once

#include <string>
#include <string_view>

#include "rgbdcal/depth/disparity.h"
#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

enum class HoleFillingMode : int {
  kFillFromLeft = 0,
  kFarthestFromAround = 1,
  kNearestFromAround = 2,
};

// "fill_from_left", "farthest", "nearest".
std::string_view HoleFillingModeName(HoleFillingMode mode);

struct HoleFillingOptions {
  int mode = 1;  // HoleFillingMode value, [0, 2]; the SDK's default is farthest-from-around

  bool Check(std::string* why = nullptr) const;
  HoleFillingMode hole_filling_mode() const { return static_cast<HoleFillingMode>(mode); }
  std::string ToString() const;
};

// In place. Throw std::logic_error if the options fail Check() or the type is wrong.
void HoleFillingFilter(const HoleFillingOptions& options, DepthImage* depth);
void HoleFillingFilter(const HoleFillingOptions& options, DisparityImage* disparity);

}  // namespace rgbdcal
