// Drawing what was found in a view, for `rgbdcal detect --annotate` and reports.
#pragma once

#include <opencv2/core/mat.hpp>

#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/view.h"

namespace rgbdcal {

// Draws on `rgb` (CV_8UC3, RGB; a grey CV_8UC1 image is converted first): each marker's outline
// (green, corner 0 marked), its id, each ChArUco corner (red), and, for boards with a PnP pose
// and given intrinsics, the board axes at its origin (x red, y green, z blue, two squares long)
// and its name. Unassigned markers are outlined in grey; markers dropped because their board's
// layout puts them elsewhere are outlined and crossed out in magenta, their id followed by "?".
void DrawView(const ViewResult& view, const RigSpec& rig, const Intrinsics* intrinsics,
              cv::Mat* rgb);

}  // namespace rgbdcal
