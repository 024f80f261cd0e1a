// The paper's colour sharpening (§2.4, step 2), applied before marker detection: the 3x3 kernel
//   [-1 -1 -1; -1 9 -1; -1 -1 -1]
// per channel, i.e. out = 10 * c - (sum of the 3x3 block), saturated to [0, 255]. Borders use
// reflect-101 (..., 2, 1 | 0, 1, 2, ...), OpenCV's default, which cv::filter2D in the paper's
// program applied. The kernel sums to 1: flat regions are unchanged.
#pragma once

#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// `sharpened` is resized as needed and must not share pixels with `color`. Throws
// std::logic_error unless colour is CV_8UC3.
void SharpenColor(const ColorImage& color, ColorImage* sharpened);
ColorImage SharpenColor(const ColorImage& color);

}  // namespace rgbdcal
