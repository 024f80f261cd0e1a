#include "rgbdcal/depth/hole_filling_filter.h"

#include <gtest/gtest.h>

#include <vector>

namespace rgbdcal {
namespace {

DepthImage Z16Image(int width, int height, const std::vector<uint16_t>& values) {
  DepthImage image(width, height, 0.001);
  for (int i = 0; i < width * height; ++i) {
    image.data.at<uint16_t>(i / width, i % width) = values[i];
  }
  return image;
}

std::vector<uint16_t> Values(const DepthImage& image) {
  std::vector<uint16_t> values;
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) values.push_back(image.at(u, v));
  }
  return values;
}

HoleFillingOptions Mode(HoleFillingMode mode) {
  HoleFillingOptions options;
  options.mode = static_cast<int>(mode);
  return options;
}

TEST(HoleFillingFilter, FillFromLeftCopiesTheLeftNeighbourAcrossWholeGaps) {
  DepthImage image = Z16Image(7, 2,
                              {0, 5, 0, 0, 7, 0, 0,  //
                               3, 0, 0, 0, 0, 0, 9});
  HoleFillingFilter(Mode(HoleFillingMode::kFillFromLeft), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{0, 5, 5, 5, 7, 7, 7,  //
                                                  3, 3, 3, 3, 3, 3, 9}));
}

// A hole at (1, 1) with up 10, up-left 20, left 30, down-left 40, down 50; the right column
// (up-right, right, down-right = 99) is not a candidate.
DepthImage Neighbourhood(uint16_t up) {
  return Z16Image(3, 3,
                  {20, up, 99,  //
                   30, 0, 99,   //
                   40, 50, 99});
}

TEST(HoleFillingFilter, FarthestTakesTheLargestOfTheFiveVisitedNeighbours) {
  DepthImage image = Neighbourhood(10);
  HoleFillingFilter(Mode(HoleFillingMode::kFarthestFromAround), &image);
  EXPECT_EQ(image.at(1, 1), 50);
  // First and last rows and the first column are never changed.
  DepthImage border = Z16Image(3, 3, {0, 0, 0, 0, 5, 0, 0, 0, 0});
  HoleFillingFilter(Mode(HoleFillingMode::kFarthestFromAround), &border);
  EXPECT_EQ(Values(border), (std::vector<uint16_t>{0, 0, 0, 0, 5, 5, 0, 0, 0}));
}

TEST(HoleFillingFilter, NearestTakesTheSmallestNonZeroStartingFromUp) {
  DepthImage image = Neighbourhood(10);
  HoleFillingFilter(Mode(HoleFillingMode::kNearestFromAround), &image);
  EXPECT_EQ(image.at(1, 1), 10);
  DepthImage larger_up = Neighbourhood(45);
  HoleFillingFilter(Mode(HoleFillingMode::kNearestFromAround), &larger_up);
  EXPECT_EQ(larger_up.at(1, 1), 20);
  // Zero neighbours other than "up" are skipped ...
  DepthImage zeros = Z16Image(3, 3, {0, 60, 0, 0, 0, 0, 0, 70, 0});
  HoleFillingFilter(Mode(HoleFillingMode::kNearestFromAround), &zeros);
  EXPECT_EQ(zeros.at(1, 1), 60);
  // ... but an empty "up" seeds the search with 0, and nothing is below 0 (the SDK's code).
  DepthImage empty_up = Neighbourhood(0);
  HoleFillingFilter(Mode(HoleFillingMode::kNearestFromAround), &empty_up);
  EXPECT_EQ(empty_up.at(1, 1), 0);
}

TEST(HoleFillingFilter, RasterPropagatesAlreadyFilledValues) {
  // Row 1 is a gap; left is visited first, so the fill runs along the row from column 0.
  DepthImage image = Z16Image(5, 3,
                              {1, 1, 1, 1, 1,  //
                               8, 0, 0, 0, 0,  //
                               1, 1, 1, 1, 1});
  HoleFillingFilter(Mode(HoleFillingMode::kFarthestFromAround), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{1, 1, 1, 1, 1, 8, 8, 8, 8, 8, 1, 1, 1, 1, 1}));
}

TEST(HoleFillingFilter, DisparityFarthestPicksTheLargestDisparity) {
  DisparityImage image;
  image.depth_to_disparity = 1;
  image.data = cv::Mat(3, 3, CV_32FC1, cv::Scalar(0));
  image.data.at<float>(0, 1) = 1659.3f;  // 1 m
  image.data.at<float>(1, 0) = 3318.7f;  // 0.5 m: the nearest surface
  HoleFillingFilter(Mode(HoleFillingMode::kFarthestFromAround), &image);
  EXPECT_EQ(image.at(1, 1), 3318.7f);
  DisparityImage nearest = image.Clone();
  nearest.data.at<float>(1, 1) = 0.0f;
  HoleFillingFilter(Mode(HoleFillingMode::kNearestFromAround), &nearest);
  EXPECT_EQ(nearest.at(1, 1), 1659.3f);
}

TEST(HoleFillingOptions, DefaultIsFarthestAndRangeIsZeroToTwo) {
  EXPECT_EQ(HoleFillingOptions().hole_filling_mode(), HoleFillingMode::kFarthestFromAround);
  EXPECT_TRUE(HoleFillingOptions().Check());
  HoleFillingOptions bad;
  bad.mode = 3;
  EXPECT_FALSE(bad.Check());
  bad.mode = -1;
  EXPECT_FALSE(bad.Check());
  DepthImage image(3, 3, 0.001);
  EXPECT_THROW(HoleFillingFilter(bad, &image), std::logic_error);
  EXPECT_EQ(HoleFillingModeName(HoleFillingMode::kFillFromLeft), "fill_from_left");
}

}  // namespace
}  // namespace rgbdcal
