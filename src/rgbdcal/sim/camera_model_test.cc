#include "rgbdcal/sim/camera_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>

namespace rgbdcal::sim {
namespace {

Intrinsics D415Depth() {
  Intrinsics intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = intrinsics.fy = 942.8;
  intrinsics.cx = 639.5;
  intrinsics.cy = 359.5;
  intrinsics.model = DistortionModel::kBrownConrady;
  return intrinsics;
}

// A wall at Z = distance filling the view, seen straight on, as a board (so blob artefacts apply).
struct Wall {
  GeometryBuffer left, right;
  cv::Mat1b right_sees, board;
};

Wall MakeWall(double distance, const Intrinsics& intrinsics, double baseline_m) {
  Scene scene;
  Rectangle wall;
  Eigen::Matrix3d rotation;
  rotation << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  wall.base_from_surface = Rigid3d(rotation, Eigen::Vector3d(-5, 5, distance));
  wall.width_m = wall.height_m = 10;
  wall.kind = SurfaceKind::kBoard;
  scene.rectangles.push_back(wall);
  Wall result;
  result.left = RenderGeometry(scene, intrinsics, Rigid3d::Identity());
  result.right =
      RenderGeometry(scene, intrinsics,
                     Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(baseline_m, 0, 0)));
  result.right_sees = RightImagerSees(result.left, result.right, intrinsics, baseline_m);
  result.board = result.left.surface == 0;
  return result;
}

// Per-pixel temporal RMS of Z over frames, in the centre of the image, against the model
// RMS = Z^2 * 0.08 / (fx * B) (plus the 1 mm quantisation, sqrt(1/12) mm, added in quadrature).
TEST(D415Depth, NoiseRmsMatchesTheModelAt06_10_15Metres) {
  // A 320x240 window of the D415's 1280x720 sensor (same focal length) keeps the test fast.
  Intrinsics intrinsics = D415Depth();
  intrinsics.width = 320;
  intrinsics.height = 240;
  intrinsics.cx = 159.5;
  intrinsics.cy = 119.5;
  D415DepthOptions options;
  options.board_blob_density = 0;  // measure the noise alone, as on a plain wall
  options.flying_pixel_probability = 0;
  options.dropout_probability = 0;
  for (double distance : {0.6, 1.0, 1.5}) {
    const Wall wall = MakeWall(distance, intrinsics, options.baseline_m);
    FastRandom rng(static_cast<uint64_t>(distance * 1000));
    const cv::Rect roi(140, 80, 80, 80);  // right of the invalid band at every distance
    cv::Mat1d sum(roi.size(), 0.0), sum_sq(roi.size(), 0.0);
    const int frames = 30;
    for (int k = 0; k < frames; ++k) {
      const DepthImage depth =
          SimulateDepth(wall.left, wall.right_sees, wall.board, intrinsics, options, rng);
      for (int v = 0; v < roi.height; ++v) {
        for (int u = 0; u < roi.width; ++u) {
          const double z = depth.DepthMetersAt(roi.x + u, roi.y + v);
          ASSERT_GT(z, 0);
          sum(v, u) += z;
          sum_sq(v, u) += z * z;
        }
      }
    }
    double variance = 0;
    for (int v = 0; v < roi.height; ++v) {
      for (int u = 0; u < roi.width; ++u) {
        const double mean = sum(v, u) / frames;
        variance += (sum_sq(v, u) / frames - mean * mean) * frames / (frames - 1);
      }
    }
    const double measured = std::sqrt(variance / roi.area());
    const double model =
        std::hypot(D415DepthRms(distance, intrinsics.fx, options), 0.001 / std::sqrt(12.0));
    std::printf("D415 depth RMS at %.1f m: measured %.3f mm, model %.3f mm (ratio %.3f)\n",
                distance, measured * 1e3, model * 1e3, measured / model);
    EXPECT_NEAR(measured / model, 1.0, 0.2)
        << distance << " m: measured " << measured * 1e3 << " mm, model " << model * 1e3 << " mm";
  }
}

TEST(D415Depth, InvalidBandAtTheLeftEdgeIsAboutTheDisparityWide) {
  const Intrinsics intrinsics = D415Depth();
  D415DepthOptions options;
  for (double distance : {0.6, 1.0, 2.0}) {
    const Wall wall = MakeWall(distance, intrinsics, options.baseline_m);
    FastRandom rng(3);
    const DepthImage depth =
        SimulateDepth(wall.left, wall.right_sees, wall.board, intrinsics, options, rng);
    // The first valid column of the centre row, against fx * B / Z.
    int first = -1;
    for (int u = 0; u < intrinsics.width && first < 0; ++u) {
      if (depth.at(u, 360) > 0 && depth.at(u + 1, 360) > 0) first = u;
    }
    const double expected = intrinsics.fx * options.baseline_m / distance;
    EXPECT_NEAR(first, expected, 3) << distance << " m";
    // The rest of the row is filled, save the rare artefacts.
    int valid = 0;
    for (int u = first; u < intrinsics.width; ++u) valid += depth.at(u, 360) > 0;
    EXPECT_GT(valid, 0.97 * (intrinsics.width - first));
  }
}

TEST(D415Depth, FillRateOnABoardAndMinZ) {
  const Intrinsics intrinsics = D415Depth();
  D415DepthOptions options;
  const Wall wall = MakeWall(1.0, intrinsics, options.baseline_m);
  FastRandom rng(4);
  const DepthImage depth =
      SimulateDepth(wall.left, wall.right_sees, wall.board, intrinsics, options, rng);
  const cv::Rect roi(200, 100, 800, 500);
  const double fill = cv::countNonZero(depth.data(roi)) / static_cast<double>(roi.area());
  // Expected loss: blobs (digital disks of radius 3, 29 px) at 3e-4 per pixel, half of them holes,
  // plus random dropouts; overlaps are negligible at this density.
  const double expected_loss = options.board_blob_density * 29 * options.board_blob_hole_fraction +
                               options.dropout_probability;
  EXPECT_NEAR(fill, 1 - expected_loss, 0.0015);
  // Closer than MinZ = fx B / 126 = 0.41 m: nothing.
  const Wall near = MakeWall(0.35, intrinsics, options.baseline_m);
  const DepthImage empty =
      SimulateDepth(near.left, near.right_sees, near.board, intrinsics, options, rng);
  EXPECT_EQ(cv::countNonZero(empty.data), 0);
}

TEST(D415Depth, DisabledNoiseIsExactToDepthUnits) {
  const Intrinsics intrinsics = D415Depth();
  D415DepthOptions options;
  options.enabled = false;
  options.depth_units_m = 0.0001;
  const Wall wall = MakeWall(1.23456, intrinsics, options.baseline_m);
  FastRandom rng(5);
  const DepthImage depth =
      SimulateDepth(wall.left, wall.right_sees, wall.board, intrinsics, options, rng);
  EXPECT_EQ(cv::countNonZero(depth.data), intrinsics.width * intrinsics.height);
  EXPECT_EQ(depth.at(0, 0), 12346);
  EXPECT_EQ(depth.at(1279, 719), 12346);
}

TEST(D415Depth, DepthScaleBiasScalesDepth) {
  const Intrinsics intrinsics = D415Depth();
  D415DepthOptions options;
  options.subpixel_rms_px = 0;
  options.board_blob_density = 0;
  options.depth_scale_bias = 0.004;
  const Wall wall = MakeWall(1.0, intrinsics, options.baseline_m);
  FastRandom rng(6);
  const DepthImage depth =
      SimulateDepth(wall.left, wall.right_sees, wall.board, intrinsics, options, rng);
  // 1.004 m up to the 1/32 px disparity step (~0.6 mm at 1 m) and 1 mm units.
  EXPECT_NEAR(depth.DepthMetersAt(640, 360), 1.004, 0.0012);
}

TEST(ColorCamera, ExposureIsUnbiasedAndNoisy) {
  const cv::Mat3f flat(100, 100, cv::Vec3f(0.2f, 0.2f, 0.2f));
  ColorCameraOptions options;
  FastRandom rng(7);
  const cv::Mat image = ExposeColor(BlurRadiance(flat, options), options, rng);
  const cv::Scalar mean = cv::mean(image);
  // sRGB of 0.2 * 0.95 = 0.19 linear is 0.474 -> 121 of 255.
  EXPECT_NEAR(mean[0], 121, 1.5);
  cv::Scalar m, sd;
  cv::meanStdDev(image, m, sd);
  EXPECT_GT(sd[0], 1.0);
  EXPECT_LT(sd[0], 8.0);
}

}  // namespace
}  // namespace rgbdcal::sim
