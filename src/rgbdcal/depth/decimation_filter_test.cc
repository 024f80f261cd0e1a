#include "rgbdcal/depth/decimation_filter.h"

#include <gtest/gtest.h>

#include <vector>

namespace rgbdcal {
namespace {

DecimationOptions Factor(int factor) {
  DecimationOptions options;
  options.factor = factor;
  return options;
}

// One block of `factor` x `factor` pixels (the rest of the image zero) -> the first output pixel.
uint16_t DecimateBlock(int factor, const std::vector<uint16_t>& block) {
  DepthImage depth(8 * factor, 4 * factor, 0.001);
  for (int i = 0; i < factor * factor; ++i) {
    depth.data.at<uint16_t>(i / factor, i % factor) = block[i];
  }
  DepthImage out;
  DecimationFilter(Factor(factor), depth, &out);
  return out.at(0, 0);
}

TEST(DecimationFilter, FactorTwoIsTheLowerMedianOfTheNonZeroPixels) {
  EXPECT_EQ(DecimateBlock(2, {40, 10, 30, 20}), 20);  // sorted 10 20 30 40 -> [1]
  EXPECT_EQ(DecimateBlock(2, {40, 0, 30, 20}), 30);   // 20 30 40 -> [1]
  EXPECT_EQ(DecimateBlock(2, {40, 0, 0, 20}), 20);    // 20 40 -> [0]
  EXPECT_EQ(DecimateBlock(2, {0, 0, 7, 0}), 7);
  EXPECT_EQ(DecimateBlock(2, {0, 0, 0, 0}), 0);
}

TEST(DecimationFilter, FactorThreeIsTheMedianOfTheNonZeroPixels) {
  EXPECT_EQ(DecimateBlock(3, {9, 1, 8, 2, 7, 3, 6, 4, 5}), 5);
  EXPECT_EQ(DecimateBlock(3, {9, 0, 8, 0, 7, 0, 6, 0, 0}), 7);  // 6 7 8 9 -> [1]
  EXPECT_EQ(DecimateBlock(3, {0, 0, 0, 0, 100, 0, 0, 0, 0}), 100);
}

TEST(DecimationFilter, LargerFactorsAreTheTruncatedMeanOfTheNonZeroPixels) {
  std::vector<uint16_t> block(16, 0);
  block[0] = 100;
  block[5] = 101;
  block[15] = 103;
  EXPECT_EQ(DecimateBlock(4, block), 101);  // 304 / 3 = 101.33
  std::vector<uint16_t> eight(64, 1000);
  eight[0] = 0;
  eight[1] = 1063;
  EXPECT_EQ(DecimateBlock(8, eight), 1001);  // (62 * 1000 + 1063) / 63 = 1001.0
}

TEST(DecimationFilter, OutputIsPaddedToMultiplesOfFourAndIntrinsicsScale) {
  DepthImage depth(1280, 720, 0.001);
  depth.data.setTo(1000);
  depth.stamp.frame_number = 3;
  DepthImage out;
  DecimationFilter(Factor(3), depth, &out);
  // 1280 / 3 = 426 -> 428 columns; 720 / 3 = 240 rows.
  ASSERT_EQ(out.width(), 428);
  ASSERT_EQ(out.height(), 240);
  EXPECT_EQ(out.at(425, 239), 1000);
  EXPECT_EQ(out.at(426, 0), 0);
  EXPECT_EQ(out.at(427, 100), 0);
  EXPECT_EQ(out.stamp.frame_number, 3u);
  DecimationFilter(Factor(5), depth, &out);
  EXPECT_EQ(out.width(), 256);
  EXPECT_EQ(out.height(), 144);
  DecimationFilter(Factor(7), depth, &out);  // 182 -> 184, 102 -> 104
  EXPECT_EQ(out.width(), 184);
  EXPECT_EQ(out.height(), 104);
  EXPECT_EQ(out.at(181, 101), 1000);
  EXPECT_EQ(out.at(100, 102), 0);

  Intrinsics intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = 942.8;
  intrinsics.fy = 941.0;
  intrinsics.cx = 640.2;
  intrinsics.cy = 359.4;
  const Intrinsics half = DecimatedIntrinsics(intrinsics, 2);
  EXPECT_EQ(half.width, 640);
  EXPECT_EQ(half.height, 360);
  EXPECT_DOUBLE_EQ(half.fx, 471.4);
  EXPECT_DOUBLE_EQ(half.fy, 470.5);
  EXPECT_DOUBLE_EQ(half.cx, 320.1);
  EXPECT_DOUBLE_EQ(half.cy, 179.7);
  EXPECT_EQ(DecimatedIntrinsics(intrinsics, 3).width, 428);
}

TEST(DecimationOptions, RangeIsOneToEightDefaultTwo) {
  EXPECT_EQ(DecimationOptions().factor, 2);
  EXPECT_TRUE(Factor(1).Check());
  EXPECT_TRUE(Factor(8).Check());
  EXPECT_FALSE(Factor(0).Check());
  EXPECT_FALSE(Factor(9).Check());
  DepthImage depth(16, 16, 0.001), out;
  EXPECT_THROW(DecimationFilter(Factor(9), depth, &out), std::logic_error);
  EXPECT_THROW(DecimationFilter(Factor(2), depth, &depth), std::logic_error);
  // Factor 1 keeps the values (mean of one pixel).
  depth.data.at<uint16_t>(3, 4) = 77;
  DecimationFilter(Factor(1), depth, &out);
  EXPECT_EQ(out.at(4, 3), 77);
}

}  // namespace
}  // namespace rgbdcal
