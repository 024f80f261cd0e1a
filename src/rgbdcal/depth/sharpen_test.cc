#include "rgbdcal/depth/sharpen.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace rgbdcal {
namespace {

ColorImage Gray(int width, int height, const std::vector<int>& values) {
  ColorImage image(width, height);
  for (int i = 0; i < width * height; ++i) {
    const uint8_t v = static_cast<uint8_t>(values[i]);
    image.data.at<cv::Vec3b>(i / width, i % width) = cv::Vec3b(v, v, v);
  }
  return image;
}

int At(const ColorImage& image, int u, int v, int c = 0) {
  return image.data.at<cv::Vec3b>(v, u)[c];
}

TEST(SharpenColor, FlatRegionsAreUnchanged) {
  ColorImage image(16, 9);
  image.data.setTo(cv::Scalar(12, 130, 250));
  const ColorImage out = SharpenColor(image);
  EXPECT_EQ(cv::norm(out.data, image.data, cv::NORM_INF), 0);
}

TEST(SharpenColor, HandComputedPeakAndBorders) {
  // 3x3 with a 30 in the top-left corner and 10 elsewhere.
  //  (0,0): reflect-101 puts row/column 1 outside, so the block is 30 plus eight 10s:
  //         9 * 30 - 80 = 190.
  //  (1,0): block rows {1, 0, 1}, columns {0, 1, 2}: one 30, eight 10s -> 90 - 110 -> 0
  //  (saturated). (1,1): the whole image: 90 - (30 + 70) = -10 -> 0. (2,2): far corner, no 30 in
  //  its reflected block: 90 - 80 = 10.
  const ColorImage image = Gray(3, 3, {30, 10, 10, 10, 10, 10, 10, 10, 10});
  const ColorImage out = SharpenColor(image);
  EXPECT_EQ(At(out, 0, 0), 190);
  EXPECT_EQ(At(out, 1, 0), 0);
  EXPECT_EQ(At(out, 1, 1), 0);
  EXPECT_EQ(At(out, 2, 2), 10);
  // Saturation at the top: a 200 on 10s -> 9 * 200 - 80 = 1720 -> 255.
  const ColorImage peak = SharpenColor(Gray(3, 3, {10, 10, 10, 10, 200, 10, 10, 10, 10}));
  EXPECT_EQ(At(peak, 1, 1), 255);
}

// OpenCV's filter2D with the same kernel (what the paper's program ran) as an independent
// reference on random colour images of several sizes, borders included.
TEST(SharpenColor, MatchesOpenCvFilter2D) {
  std::mt19937 rng(3);
  for (const auto& [width, height] :
       {std::pair{1, 1}, std::pair{2, 5}, std::pair{37, 23}, std::pair{640, 480}}) {
    ColorImage image(width, height);
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < 3 * width; ++u) image.data.ptr<uint8_t>(v)[u] = rng() % 256;
    }
    const cv::Mat kernel = (cv::Mat_<float>(3, 3) << -1, -1, -1, -1, 9, -1, -1, -1, -1);
    cv::Mat reference;
    cv::filter2D(image.data, reference, -1, kernel);
    const ColorImage out = SharpenColor(image);
    EXPECT_EQ(cv::norm(out.data, reference, cv::NORM_INF), 0) << width << "x" << height;
  }
}

TEST(SharpenColor, RejectsInPlaceAndWrongTypes) {
  ColorImage image(4, 4);
  EXPECT_THROW(SharpenColor(image, &image), std::logic_error);
  ColorImage shared;
  shared.data = image.data;
  EXPECT_THROW(SharpenColor(image, &shared), std::logic_error);
  ColorImage gray;
  gray.data = cv::Mat(4, 4, CV_8UC1);
  EXPECT_THROW(SharpenColor(gray), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
