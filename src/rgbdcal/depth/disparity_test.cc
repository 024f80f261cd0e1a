#include "rgbdcal/depth/disparity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace rgbdcal {
namespace {

constexpr double kBaselineM = 0.055;
constexpr double kFx = 942.8;

TEST(DisparityFactor, IsBaselineTimesFocalTimes32OverUnits) {
  // realsense.md E: D415 at 1280x720 -> d2d ~ 1.659e6.
  const double expected = kBaselineM * kFx * 32 / 0.001;
  EXPECT_NEAR(DisparityFactor(kBaselineM, kFx, 0.001), expected, expected * 1e-6);
  EXPECT_NEAR(DisparityFactor(kBaselineM, kFx / 2, 0.0001), expected * 5, expected * 5e-6);
  EXPECT_THROW(DisparityFactor(0, kFx, 0.001), std::logic_error);
  EXPECT_THROW(DisparityFactor(kBaselineM, -1, 0.001), std::logic_error);
  EXPECT_THROW(DisparityFactor(kBaselineM, kFx, 0), std::logic_error);
}

TEST(DepthToDisparity, MatchesTheSpecTable) {
  // realsense.md E: 0.5 m -> 3318.7, 1 m -> 1659.3, 2 m -> 829.7, 4 m -> 414.8; 0 stays 0.
  DepthImage depth(5, 1, 0.001);
  const uint16_t z[5] = {500, 1000, 2000, 4000, 0};
  for (int u = 0; u < 5; ++u) depth.data.at<uint16_t>(0, u) = z[u];
  depth.stamp.frame_number = 7;
  const DisparityImage disparity = DepthToDisparity(depth, kBaselineM, kFx);
  EXPECT_NEAR(disparity.at(0, 0), 3318.66, 0.05);
  EXPECT_NEAR(disparity.at(1, 0), 1659.33, 0.05);
  EXPECT_NEAR(disparity.at(2, 0), 829.66, 0.05);
  EXPECT_NEAR(disparity.at(3, 0), 414.83, 0.05);
  EXPECT_EQ(disparity.at(4, 0), 0.0f);
  EXPECT_EQ(disparity.stamp.frame_number, 7u);
  EXPECT_EQ(disparity.depth_units_m, 0.001);
  EXPECT_FLOAT_EQ(disparity.depth_to_disparity, DisparityFactor(kBaselineM, kFx, 0.001));
  // 32 x the stereo disparity in pixels: 1 m -> fx * B / Z = 51.85 px.
  EXPECT_NEAR(disparity.at(1, 0) / 32, kFx * kBaselineM / 1.0, 1e-3);
}

TEST(DisparityToDepth, RoundsToNearestAndRejectsNonNormalValues) {
  DisparityImage disparity;
  disparity.depth_to_disparity = 1000.0f;
  disparity.depth_units_m = 0.001;
  disparity.data.create(1, 9, CV_32FC1);
  const float in[9] = {1.0f,  // 1000 units
                       3.0f,  // 333.33 -> 333
                       1.5f,  // 666.67 -> 667
                       0.0f,
                       -2.0f,  // negative: no data
                       std::numeric_limits<float>::quiet_NaN(),
                       std::numeric_limits<float>::infinity(),
                       std::numeric_limits<float>::denorm_min(),
                       0.01f};  // 100000 units: does not fit Z16 -> no data
  for (int u = 0; u < 9; ++u) disparity.data.at<float>(0, u) = in[u];
  const DepthImage depth = DisparityToDepth(disparity);
  const uint16_t expected[9] = {1000, 333, 667, 0, 0, 0, 0, 0, 0};
  for (int u = 0; u < 9; ++u) EXPECT_EQ(depth.at(u, 0), expected[u]) << u;
  EXPECT_EQ(depth.depth_units_m, 0.001);
}

// realsense.md E round trip: Z16 -> disparity -> Z16 within 1 depth unit, for every Z16 value and
// for the unit/focal-length combinations that occur (decimated fx, 0.1 mm units).
TEST(Disparity, RoundTripWithinOneDepthUnitOverTheWholeRange) {
  struct Case {
    double fx;
    double units;
  };
  for (const Case& c :
       {Case{kFx, 0.001}, Case{kFx / 2, 0.001}, Case{kFx, 0.0001}, Case{423.0, 0.01}}) {
    DepthImage depth(256, 256, c.units);
    for (int i = 0; i < 65536; ++i)
      depth.data.at<uint16_t>(i / 256, i % 256) = static_cast<uint16_t>(i);
    const DepthImage back = DisparityToDepth(DepthToDisparity(depth, kBaselineM, c.fx));
    int worst = 0;
    for (int i = 0; i < 65536; ++i) {
      worst = std::max(worst, std::abs(back.at(i % 256, i / 256) - i));
    }
    EXPECT_LE(worst, 1) << "fx " << c.fx << " units " << c.units;
    EXPECT_EQ(back.at(0, 0), 0);
  }
}

TEST(Disparity, ReusesTheOutputBuffer) {
  DepthImage depth(64, 32, 0.001);
  depth.data.setTo(1234);
  DisparityImage disparity;
  DepthToDisparity(depth, DisparityFactor(kBaselineM, kFx, 0.001), &disparity);
  const void* buffer = disparity.data.data;
  DepthToDisparity(depth, DisparityFactor(kBaselineM, kFx, 0.001), &disparity);
  EXPECT_EQ(disparity.data.data, buffer);
  EXPECT_THROW(DepthToDisparity(depth, 0.0f, &disparity), std::logic_error);
  DisparityImage no_factor;
  no_factor.data.create(2, 2, CV_32FC1);
  EXPECT_THROW(DisparityToDepth(no_factor), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
