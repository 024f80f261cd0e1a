// Depth <-> disparity conversion with the semantics of the RealSense SDK's disparity_transform
// (realsense.md E). The SDK's recommended chain runs the spatial and temporal filters on disparity
// (realsense.md G), where stereo noise is uniform, rather than on depth.
//
// Units: a disparity value is 32 x the stereo disparity in pixels (the D4's 5 fractional bits), so
//   disparity = d2d / Z16  and  Z16 = d2d / disparity,  with  d2d = baseline_m * fx_px * 32 /
//   depth_units_m,
// fx being the focal length of the frame being converted (after decimation, the smaller one).
// D415 at 1280x720 (fx 942.8, baseline 55 mm, 1 mm units): d2d ~ 1.659e6, Z = 1 m -> 1659.3.
#pragma once

#include <opencv2/core/mat.hpp>

#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// A disparity image (the SDK's DISPARITY32 frame): CV_32FC1, 0 = no data.
struct DisparityImage {
  cv::Mat data;  // CV_32FC1, disparity in 1/32 pixel
  // The d2d factor this image was made with; DisparityToDepth needs it to go back.
  float depth_to_disparity = 0;
  // Metres per Z16 unit of the depth image it came from (and goes back to).
  double depth_units_m = 0.001;
  FrameStamp stamp;

  int width() const { return data.cols; }
  int height() const { return data.rows; }
  bool empty() const { return data.empty(); }
  float at(int u, int v) const { return data.at<float>(v, u); }
  DisparityImage Clone() const;
};

// d2d = baseline_m * fx_px * 32 / depth_units_m, evaluated in single precision as the SDK does.
// Preconditions (std::logic_error otherwise): all three positive and finite.
float DisparityFactor(double baseline_m, double fx_px, double depth_units_m);

// disparity = d2d / Z16 for Z16 != 0, else 0; no rounding (the SDK's depth-to-disparity).
// `disparity` is resized as needed and may be reused between calls to avoid allocation.
void DepthToDisparity(const DepthImage& depth, float depth_to_disparity, DisparityImage* disparity);
DisparityImage DepthToDisparity(const DepthImage& depth, double baseline_m, double fx_px);

// Z16 = uint16(d2d / disparity + 0.5) for a normal, positive disparity, else 0 (the SDK's
// disparity-to-depth). Where the SDK's cast would be undefined we write 0 (no data): for negative
// disparities and for depths that do not fit in 16 bits (d2d / disparity + 0.5 >= 65536).
// Precondition: disparity.depth_to_disparity > 0.
void DisparityToDepth(const DisparityImage& disparity, DepthImage* depth);
DepthImage DisparityToDepth(const DisparityImage& disparity);

}  // namespace rgbdcal
