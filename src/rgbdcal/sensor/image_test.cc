#include "rgbdcal/sensor/image.h"

#include <gtest/gtest.h>

namespace rgbdcal {
namespace {

TEST(DepthImage, StoresUnitsAndConvertsToMetres) {
  DepthImage depth(4, 3, 0.0001);
  EXPECT_EQ(depth.width(), 4);
  EXPECT_EQ(depth.height(), 3);
  EXPECT_EQ(depth.data.type(), CV_16UC1);
  depth.data.at<uint16_t>(2, 3) = 12345;  // row 2, column 3
  EXPECT_EQ(depth.at(3, 2), 12345);
  EXPECT_DOUBLE_EQ(depth.DepthMetersAt(3, 2), 1.2345);
  EXPECT_EQ(depth.DepthMetersAt(0, 0), 0.0);
}

TEST(DepthImage, CloneOwnsItsPixels) {
  DepthImage depth(2, 2, 0.001);
  DepthImage shared = depth;
  DepthImage owned = depth.Clone();
  depth.data.at<uint16_t>(0, 0) = 7;
  EXPECT_EQ(shared.at(0, 0), 7);
  EXPECT_EQ(owned.at(0, 0), 0);
  EXPECT_EQ(owned.depth_units_m, 0.001);
}

TEST(DepthImage, RejectsImpossibleSizesAndUnits) {
  EXPECT_THROW(DepthImage(0, 5, 0.001), std::logic_error);
  EXPECT_THROW(DepthImage(5, 5, 0.0), std::logic_error);
  EXPECT_THROW(ColorImage(5, -1), std::logic_error);
}

TEST(ColorImage, IsThreeChannelBytes) {
  ColorImage color(8, 6);
  EXPECT_EQ(color.data.type(), CV_8UC3);
  EXPECT_EQ(color.width(), 8);
  EXPECT_FALSE(color.empty());
  EXPECT_TRUE(ColorImage().empty());
}

}  // namespace
}  // namespace rgbdcal
