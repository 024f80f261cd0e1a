#include "rgbdcal/depth/point_cloud.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rgbdcal/depth/test_scene.h"

namespace rgbdcal {
namespace {

using depth_test::D415Geometry;

Intrinsics Small() {
  Intrinsics intrinsics;
  intrinsics.width = 4;
  intrinsics.height = 3;
  intrinsics.fx = 100;
  intrinsics.fy = 200;
  intrinsics.cx = 1.5;
  intrinsics.cy = 1.0;
  return intrinsics;
}

TEST(DeprojectDepth, IsThePapersEquationsFiveToSeven) {
  // z = d * units, x = (u - cx) / fx * z, y = (v - cy) / fy * z (y from the row index).
  DepthImage depth(4, 3, 0.001);
  depth.data.at<uint16_t>(0, 0) = 1000;  // u 0, v 0
  depth.data.at<uint16_t>(2, 3) = 500;   // u 3, v 2
  DeprojectOptions options;
  options.keep_pixels = true;
  const PointCloud cloud = DeprojectDepth(depth, Small(), options);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_FALSE(cloud.has_colors());
  EXPECT_NEAR(cloud.points_m[0].x(), (0 - 1.5) / 100 * 1.0, 1e-6);
  EXPECT_NEAR(cloud.points_m[0].y(), (0 - 1.0) / 200 * 1.0, 1e-6);
  EXPECT_NEAR(cloud.points_m[0].z(), 1.0, 1e-6);
  EXPECT_NEAR(cloud.points_m[1].x(), (3 - 1.5) / 100 * 0.5, 1e-6);
  EXPECT_NEAR(cloud.points_m[1].y(), (2 - 1.0) / 200 * 0.5, 1e-6);
  EXPECT_NEAR(cloud.points_m[1].z(), 0.5, 1e-6);
  EXPECT_EQ(cloud.pixels[0], Eigen::Vector2i(0, 0));
  EXPECT_EQ(cloud.pixels[1], Eigen::Vector2i(3, 2));
}

TEST(DeprojectDepth, ZRangeIsStrictLikeThePapersProgram) {
  DepthImage depth(4, 3, 0.001);
  const uint16_t values[6] = {399, 400, 401, 1499, 1500, 1501};
  for (int i = 0; i < 6; ++i) depth.data.at<uint16_t>(i / 4, i % 4) = values[i];
  const PointCloud cloud = DeprojectDepth(depth, Small(), DeprojectOptions::Paper());
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_NEAR(cloud.points_m[0].z(), 0.401, 1e-6);
  EXPECT_NEAR(cloud.points_m[1].z(), 1.499, 1e-6);
  // The defaults keep every pixel with data.
  EXPECT_EQ(DeprojectDepth(depth, Small()).size(), 6u);
}

TEST(DeprojectDepth, PointsLieOnTheRenderedSurfaces) {
  // A tilted plane rendered with 0.1 mm units: every point within half a unit (times the ray
  // length) of the plane.
  depth_test::Scene scene;
  const Eigen::Vector3d normal = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  scene.AddPlane(normal, 1.0);
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  depth_test::RenderOptions render;
  render.depth_units_m = 0.0001;
  const DepthImage depth = depth_test::RenderDepth(scene, intrinsics, Rigid3d(), render);
  const PointCloud cloud = DeprojectDepth(depth, intrinsics);
  ASSERT_EQ(cloud.size(), 1280u * 720u);
  double worst = 0;
  for (const Eigen::Vector3f& p : cloud.points_m) {
    worst = std::max(worst, std::abs(normal.dot(p.cast<double>()) - 1.0));
  }
  EXPECT_LT(worst, 0.5 * 0.0001 * 1.3 + 1e-6);
}

TEST(DeprojectDepth, DistortedIntrinsicsProjectBackToThePixels) {
  Intrinsics intrinsics = depth_test::D415ColorIntrinsics();
  intrinsics.coeffs = {0.12, -0.25, 0.0012, -0.0008, 0.09};
  DepthImage depth(intrinsics.width, intrinsics.height, 0.001);
  depth.data.setTo(1234);
  DeprojectOptions options;
  options.keep_pixels = true;
  PointCloud cloud;
  for (int pass = 0; pass < 2; ++pass) {  // the second pass uses the cached rays
    DeprojectDepth(depth, intrinsics, options, &cloud);
    ASSERT_EQ(cloud.size(), static_cast<size_t>(intrinsics.width) * intrinsics.height);
    double worst = 0;
    for (size_t i = 0; i < cloud.size(); i += 97) {
      const Eigen::Vector2d back = intrinsics.Project(cloud.points_m[i].cast<double>());
      worst = std::max(worst, (back - cloud.pixels[i].cast<double>()).norm());
    }
    EXPECT_LT(worst, 1e-3);
  }
}

TEST(DeprojectRgbd, AlignedDepthTakesTheColourOfTheSamePixel) {
  RgbdGeometry geometry = D415Geometry();
  geometry.depth_intrinsics = geometry.color_intrinsics;
  geometry.color_from_depth = Rigid3d();
  geometry.depth_aligned_to_color = true;
  DepthImage depth(1280, 720, 0.001);
  depth.data.at<uint16_t>(10, 20) = 1000;
  depth.data.at<uint16_t>(700, 1000) = 800;
  const ColorImage color = depth_test::PatternColor(1280, 720);
  const PointCloud cloud = DeprojectRgbd(depth, color, geometry);
  ASSERT_EQ(cloud.size(), 2u);
  ASSERT_TRUE(cloud.has_colors());
  EXPECT_FALSE(cloud.has_pixels());
  EXPECT_EQ(cloud.colors_rgb[0], (std::array<uint8_t, 3>{20, 10, 0}));
  EXPECT_EQ(cloud.colors_rgb[1], (std::array<uint8_t, 3>{1000 % 256, 700 % 256, 3 * 16 + 2}));
  // In the colour frame, deprojected with the colour intrinsics.
  const Eigen::Vector3d expected =
      geometry.color_intrinsics.Deproject(Eigen::Vector2d(1000, 700), 0.8);
  EXPECT_LT((cloud.points_m[1].cast<double>() - expected).norm(), 1e-6);
}

TEST(DeprojectRgbd, UnalignedDepthLooksUpTheProjectedColourPixel) {
  const RgbdGeometry geometry = D415Geometry();
  DepthImage depth(1280, 720, 0.001);
  depth.data.setTo(1000);
  depth.data.at<uint16_t>(0, 0) = 0;
  const ColorImage color = depth_test::PatternColor(1280, 720);
  DeprojectOptions options;
  options.keep_pixels = true;
  const PointCloud cloud = DeprojectRgbd(depth, color, geometry, options);
  ASSERT_GT(cloud.size(), 0u);
  size_t checked = 0;
  for (size_t i = 0; i < cloud.size(); i += 101) {
    const Eigen::Vector2i& pixel = cloud.pixels[i];
    // Points stay in the depth frame.
    const Eigen::Vector3d p = geometry.depth_intrinsics.Deproject(pixel.cast<double>(), 1.0);
    ASSERT_LT((cloud.points_m[i].cast<double>() - p).norm(), 1e-5);
    const Eigen::Vector2d c = geometry.color_intrinsics.Project(geometry.color_from_depth * p);
    const auto& rgb = cloud.colors_rgb[i];
    const int pu = rgb[0] + 256 * (rgb[2] / 16), pv = rgb[1] + 256 * (rgb[2] % 16);
    EXPECT_LE(std::abs(pu - c.x()), 0.5 + 1e-3);
    EXPECT_LE(std::abs(pv - c.y()), 0.5 + 1e-3);
    ++checked;
  }
  EXPECT_GT(checked, 5000u);
  // The colour camera sees less than the depth camera at the left edge: those points are
  // dropped by default and black when kept.
  options.drop_uncolored = false;
  const PointCloud all = DeprojectRgbd(depth, color, geometry, options);
  EXPECT_EQ(all.size(), 1280u * 720u - 1);
  EXPECT_LT(cloud.size(), all.size());
}

TEST(DeprojectPixel, ReturnsThePointOrNothing) {
  DepthImage depth(4, 3, 0.001);
  depth.data.at<uint16_t>(1, 2) = 750;
  const auto point = DeprojectPixel(depth, Small(), 2, 1);
  ASSERT_TRUE(point.has_value());
  EXPECT_NEAR(point->x(), (2 - 1.5) / 100 * 0.75, 1e-12);
  EXPECT_NEAR(point->z(), 0.75, 1e-12);
  EXPECT_FALSE(DeprojectPixel(depth, Small(), 0, 0).has_value());
  EXPECT_FALSE(DeprojectPixel(depth, Small(), 4, 0).has_value());
  EXPECT_FALSE(DeprojectPixel(depth, Small(), -1, 0).has_value());
}

TEST(DeprojectOptions, CheckAndPreconditions) {
  EXPECT_TRUE(DeprojectOptions().Check());
  EXPECT_TRUE(DeprojectOptions::Paper().Check());
  DeprojectOptions bad;
  bad.min_z_m = 2;
  bad.max_z_m = 1;
  EXPECT_FALSE(bad.Check());
  bad.min_z_m = -1;
  EXPECT_FALSE(bad.Check());
  DepthImage depth(4, 3, 0.001);
  EXPECT_THROW(DeprojectDepth(depth, Small(), bad), std::logic_error);
  DepthImage wrong(5, 3, 0.001);
  EXPECT_THROW(DeprojectDepth(wrong, Small()), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
