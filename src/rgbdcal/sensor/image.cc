#include "rgbdcal/sensor/image.h"

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// Checked before cv::Mat sees the size: OpenCV would throw its own exception type.
int CheckedRows(int width, int height) {
  THROW_CHECK(width > 0 && height > 0) << "image size " << width << "x" << height;
  return height;
}

}  // namespace

DepthImage::DepthImage(int width, int height, double depth_units_m)
    : data(CheckedRows(width, height), width, CV_16UC1, cv::Scalar(0)),
      depth_units_m(depth_units_m) {
  THROW_CHECK(depth_units_m > 0) << depth_units_m;
}

DepthImage DepthImage::Clone() const {
  DepthImage copy = *this;
  copy.data = data.clone();
  return copy;
}

ColorImage::ColorImage(int width, int height)
    : data(CheckedRows(width, height), width, CV_8UC3, cv::Scalar(0, 0, 0)) {}

ColorImage ColorImage::Clone() const {
  ColorImage copy = *this;
  copy.data = data.clone();
  return copy;
}

}  // namespace rgbdcal
