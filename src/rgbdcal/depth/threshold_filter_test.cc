#include "rgbdcal/depth/threshold_filter.h"

#include <gtest/gtest.h>

namespace rgbdcal {
namespace {

TEST(ThresholdFilter, KeepsTheInclusiveRangeAndZeroesTheRest) {
  DepthImage depth(8, 1, 0.001);
  const uint16_t in[8] = {0, 99, 100, 101, 2500, 4000, 4001, 65535};
  for (int u = 0; u < 8; ++u) depth.data.at<uint16_t>(0, u) = in[u];
  ThresholdFilter(ThresholdOptions(), &depth);  // 0.1 .. 4 m
  const uint16_t expected[8] = {0, 0, 100, 101, 2500, 4000, 0, 0};
  for (int u = 0; u < 8; ++u) EXPECT_EQ(depth.at(u, 0), expected[u]) << in[u];
}

TEST(ThresholdFilter, UsesTheDepthUnitsInSinglePrecision) {
  DepthImage depth(5, 1, 0.0001);  // 0.1 mm units
  const uint16_t in[5] = {3999, 4000, 4001, 15000, 15001};
  for (int u = 0; u < 5; ++u) depth.data.at<uint16_t>(0, u) = in[u];
  ThresholdOptions options;
  options.min_m = 0.4;
  options.max_m = 1.5;
  ThresholdFilter(options, &depth);
  EXPECT_EQ(depth.at(0, 0), 0);
  EXPECT_EQ(depth.at(2, 0), 4001);
  EXPECT_EQ(depth.at(3, 0), 15000);
  EXPECT_EQ(depth.at(4, 0), 0);
  // Exactly at the bound the SDK's float product decides: 0.0001f * 4000 = 0.39999998 < 0.4f.
  const bool kept = 0.0001f * 4000.0f >= 0.4f;
  EXPECT_EQ(depth.at(1, 0), kept ? 4000 : 0);
}

TEST(ThresholdOptions, RangesAndDefaultsAreTheSdks) {
  const ThresholdOptions defaults;
  EXPECT_EQ(defaults.min_m, 0.1);
  EXPECT_EQ(defaults.max_m, 4.0);
  EXPECT_TRUE(defaults.Check());
  ThresholdOptions options;
  options.min_m = 2;
  options.max_m = 1;
  EXPECT_FALSE(options.Check());
  options.min_m = -0.1;
  options.max_m = 1;
  EXPECT_FALSE(options.Check());
  options.min_m = 0;
  options.max_m = 16.5;
  EXPECT_FALSE(options.Check());
  options.max_m = 16;
  EXPECT_TRUE(options.Check());
  DepthImage depth(2, 2, 0.001);
  options.max_m = 20;
  EXPECT_THROW(ThresholdFilter(options, &depth), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
