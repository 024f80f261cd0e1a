// Image value types shared by readers, filters, detectors and the simulator.
//
// Pixel storage is cv::Mat (the one OpenCV type allowed below target/); the wrappers add the units
// and stamps that a bare Mat loses. Copies of the wrappers share pixels as cv::Mat does: Clone() to
// own.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

// When and which frame an image is (RealSense header.seq and header.stamp; realsense.md A.10).
struct FrameStamp {
  uint64_t frame_number = 0;
  double timestamp_ms = 0;
};

// A Z16 depth image: value * depth_units_m = metres along the optical axis (Z, not range);
// 0 means no data.
struct DepthImage {
  cv::Mat data;  // CV_16UC1
  double depth_units_m = 0.001;
  FrameStamp stamp;

  DepthImage() = default;
  DepthImage(int width, int height, double depth_units_m);

  int width() const { return data.cols; }
  int height() const { return data.rows; }
  bool empty() const { return data.empty(); }
  uint16_t at(int u, int v) const { return data.at<uint16_t>(v, u); }
  // Depth of pixel (u, v) in metres; 0 where there is no data.
  double DepthMetersAt(int u, int v) const { return at(u, v) * depth_units_m; }
  DepthImage Clone() const;
};

// An 8-bit, 3-channel colour image in RGB channel order (RealSense rgb8; OpenCV's own functions
// expect BGR, so convert at the OpenCV boundary).
struct ColorImage {
  cv::Mat data;  // CV_8UC3, RGB
  FrameStamp stamp;

  ColorImage() = default;
  ColorImage(int width, int height);

  int width() const { return data.cols; }
  int height() const { return data.rows; }
  bool empty() const { return data.empty(); }
  ColorImage Clone() const;
};

// One depth frame and the colour frame paired with it.
struct RgbdFrame {
  DepthImage depth;
  ColorImage color;
};

// The geometry of a depth + colour stream pair: what is needed to deproject depth and colour it.
struct RgbdGeometry {
  Intrinsics depth_intrinsics;
  Intrinsics color_intrinsics;
  // Maps points from the depth camera's frame to the colour camera's (RealSense Color_0/tf/0).
  Rigid3d color_from_depth;
  // True once depth has been re-projected into the colour camera: depth then has the colour
  // intrinsics and color_from_depth is the identity.
  bool depth_aligned_to_color = false;
  // Distance between the stereo imagers (RealSense Stereo_Baseline / 1000); 0 when unknown (then
  // disparity-domain filtering is impossible).
  double stereo_baseline_m = 0;
};

}  // namespace rgbdcal
