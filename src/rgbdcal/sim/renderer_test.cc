#include "rgbdcal/sim/renderer.h"

#include <gtest/gtest.h>

#include <random>

#include "rgbdcal/sim/scenario.h"

namespace rgbdcal::sim {
namespace {

Intrinsics Camera(int width = 320, int height = 240) {
  Intrinsics intrinsics;
  intrinsics.width = width;
  intrinsics.height = height;
  intrinsics.fx = intrinsics.fy = 0.737 * width;
  intrinsics.cx = width / 2.0 - 0.5;
  intrinsics.cy = height / 2.0 - 0.5;
  return intrinsics;
}

// A 1 m x 1 m rectangle facing the camera (its +z towards -z of the camera) at Z = distance, with
// its corner (s, t) = (0, 0) at camera coordinates (x0, y0, distance).
Rectangle FacingRectangle(double distance, double x0, double y0, double size) {
  Rectangle rectangle;
  // Surface frame axes in camera coordinates: s = +x, t = +y, normal = -z (towards the camera).
  Eigen::Matrix3d rotation;
  rotation << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  // With t along -y the rectangle spans y in [y0 - size, y0].
  rectangle.base_from_surface = Rigid3d(rotation, Eigen::Vector3d(x0, y0, distance));
  rectangle.width_m = size;
  rectangle.height_m = size;
  return rectangle;
}

TEST(RenderGeometry, PlaneDepthIsExactAndEdgesAreWhereTheyProject) {
  Scene scene;
  scene.rectangles.push_back(FacingRectangle(1.25, -0.2, 0.1, 0.5));
  const Intrinsics intrinsics = Camera();
  const GeometryBuffer buffer = RenderGeometry(scene, intrinsics, Rigid3d::Identity());
  int inside = 0;
  for (int v = 0; v < intrinsics.height; ++v) {
    for (int u = 0; u < intrinsics.width; ++u) {
      const Eigen::Vector3d ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.25);
      const bool expected = ray.x() >= -0.2 && ray.x() <= 0.3 && ray.y() >= -0.4 && ray.y() <= 0.1;
      ASSERT_EQ(buffer.surface(v, u) == 0, expected) << u << "," << v;
      if (expected) {
        ++inside;
        ASSERT_NEAR(buffer.z_m(v, u), 1.25, 1e-6);
        ASSERT_NEAR(buffer.cos_incidence(v, u), 1.0 / std::sqrt(ray.squaredNorm() / (1.25 * 1.25)),
                    1e-5);
      } else {
        ASSERT_EQ(buffer.z_m(v, u), 0.0f);
      }
    }
  }
  EXPECT_GT(inside, 1000);
}

TEST(RenderGeometry, NearestSurfaceWinsAndBackFacesAreInvisible) {
  Scene scene;
  scene.rectangles.push_back(FacingRectangle(2.0, -2, 2, 4));        // background
  scene.rectangles.push_back(FacingRectangle(1.0, -0.1, 0.1, 0.2));  // foreground square
  Rectangle back = FacingRectangle(0.5, -1, 1, 2);
  back.base_from_surface = back.base_from_surface *
                           Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(2, 0, 0), 0, 180, 0);
  scene.rectangles.push_back(back);  // a one-sided sheet facing away: must not be seen
  const Intrinsics intrinsics = Camera();
  const GeometryBuffer buffer = RenderGeometry(scene, intrinsics, Rigid3d::Identity());
  const int cu = static_cast<int>(intrinsics.cx + 0.5), cv = static_cast<int>(intrinsics.cy + 0.5);
  EXPECT_EQ(buffer.surface(cv, cu), 1);
  EXPECT_NEAR(buffer.z_m(cv, cu), 1.0, 1e-6);
  EXPECT_EQ(buffer.surface(5, 5), 0);
  EXPECT_NEAR(buffer.z_m(5, 5), 2.0, 1e-6);
}

TEST(RenderGeometry, CameraPoseMovesTheScene) {
  // The same plane seen from a camera displaced by +0.1 m in x appears 0.1 m further left.
  Scene scene;
  scene.rectangles.push_back(FacingRectangle(1.0, 0.0, 0.5, 1.0));  // left edge at x = 0
  const Intrinsics intrinsics = Camera();
  const Rigid3d base_from_cam(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0, 0));
  const GeometryBuffer buffer = RenderGeometry(scene, intrinsics, base_from_cam);
  // In the camera the edge is at x = -0.1: u = cx - 0.1 * fx.
  const double edge_u = intrinsics.cx - 0.1 * intrinsics.fx;
  const int v = static_cast<int>(intrinsics.cy);
  EXPECT_EQ(buffer.surface(v, static_cast<int>(std::ceil(edge_u + 1e-9))), 0);
  EXPECT_EQ(buffer.surface(v, static_cast<int>(std::floor(edge_u - 1e-9))), -1);
}

TEST(RenderRadiance, SupersamplingAveragesAnEdgeByCoverage) {
  // A black texture half covers one pixel column: with 4x4 samples the pixel is the mean.
  Scene scene;
  scene.ambient = 1.0f;
  scene.diffuse = 0.0f;
  Rectangle white = FacingRectangle(1.0, -1, 1, 2);
  white.albedo_rgb = Eigen::Vector3f(1, 1, 1);
  white.pattern_scale_m = 1e9;  // flat
  scene.rectangles.push_back(white);
  Rectangle board = FacingRectangle(0.999, 0, 0.5, 1);
  board.kind = SurfaceKind::kBoard;
  auto texture = std::make_shared<Texture>();
  texture->image = cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  texture->texel_from_st << 10, 0, 0, 0, 10, 0;  // 0.1 m per texel
  texture->black_reflectance = 0;
  board.texture = texture;
  scene.rectangles.push_back(board);
  Intrinsics intrinsics = Camera(64, 48);
  intrinsics.fx = intrinsics.fy = 100;
  intrinsics.cx = 31.75;  // the board edge x = 0 falls at u = 31.75: pixel 32 covers [31.5, 32.5]
  intrinsics.cy = 23.5;
  const GeometryBuffer buffer = RenderGeometry(scene, intrinsics, Rigid3d::Identity());
  const cv::Mat3f radiance = RenderRadiance(scene, intrinsics, Rigid3d::Identity(), buffer);
  const int v = 20;
  // Pixel 32: left quarter [31.5, 31.75] white, the rest black -> 4 of 16 samples white.
  // Sample offsets -0.375, -0.125, 0.125, 0.375: only u = 31.625 lies left of the edge at 31.75.
  const float white_level = radiance(v, 20)[0];
  EXPECT_GT(white_level, 0.5f);
  EXPECT_NEAR(radiance(v, 32)[0], 0.25f * white_level, 1e-5);
  EXPECT_NEAR(radiance(v, 31)[0], white_level, 1e-5);
  EXPECT_NEAR(radiance(v, 40)[0], 0.0, 1e-6);
}

// The renderer tests each rectangle only on the pixels its clipped outline can reach; a brute-force
// cast of every pixel's ray against the whole scene must find the same surface everywhere. The
// paper's cell has a floor and walls that reach behind the camera, and the lens here is strongly
// distorted, so neither the near-plane clip nor the lens can be skipped.
TEST(RenderGeometry, MatchesCastingEveryRayAgainstTheWholeScene) {
  ScenarioOptions options;
  options.scenario = "paper-cuboid";
  options.sets = 1;
  options.width = 320;
  options.height = 180;
  const Scenario scenario = BuildScenario(options);
  for (const bool distorted : {false, true}) {
    Intrinsics intrinsics = scenario.camera.color_intrinsics;
    if (distorted) {
      intrinsics.model = DistortionModel::kBrownConrady;
      intrinsics.coeffs = {-0.28, 0.09, 0.002, -0.001, 0.0};
    }
    const PixelRays rays(intrinsics);
    for (const ScenarioView& view : scenario.views) {
      const GeometryBuffer buffer = RenderGeometry(scenario.scene, rays, view.scene_from_cam_true);
      int mismatches = 0, hits = 0;
      for (int v = 0; v < intrinsics.height; ++v) {
        for (int u = 0; u < intrinsics.width; ++u) {
          const Eigen::Vector3d direction =
              view.scene_from_cam_true.rotation * rays.at(u, v).homogeneous();
          // Distances along (x, y, 1) are camera Z: the near plane is at 1 mm.
          const Hit hit =
              CastRay(scenario.scene, view.scene_from_cam_true.translation, direction, 1e-3);
          hits += hit.surface >= 0;
          mismatches += hit.surface != buffer.surface(v, u);
        }
      }
      EXPECT_EQ(mismatches, 0) << "camera " << view.camera << (distorted ? ", distorted" : "");
      EXPECT_GT(hits, intrinsics.width * intrinsics.height / 2);
    }
  }
}

// PixelsOf is conservative: a ray anywhere in a pixel's footprint that falls in the box puts the
// pixel in the span, through a strongly distorted lens too.
TEST(PixelRays, SpanHoldsEveryPixelWhoseFootprintReachesTheBox) {
  Intrinsics intrinsics = Camera(160, 120);
  intrinsics.model = DistortionModel::kBrownConrady;
  intrinsics.coeffs = {-0.28, 0.09, 0.002, -0.001, 0.0};
  const PixelRays rays(intrinsics);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> offset(-0.5, 0.5);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int u = static_cast<int>(rng() % 160), v = static_cast<int>(rng() % 120);
    const double du = offset(rng), dv = offset(rng);
    const Eigen::Vector2d ray =
        intrinsics.Deproject(Eigen::Vector2d(u + du, v + dv), 1.0).head<2>();
    // A box just around the sample's ray, not the pixel centre's.
    const PixelRays::Span span =
        rays.PixelsOf(ray.x() - 1e-6, ray.x() + 1e-6, ray.y() - 1e-6, ray.y() + 1e-6);
    EXPECT_TRUE(span.Contains(u, v)) << u << "+" << du << ", " << v << "+" << dv;
    // ... and stays small: the footprint margin is the lens's largest step between pixel centres
    // (at the image corners, ~2x the centre's here) along both axes, so a few pixels each way.
    int pixels = 0;
    for (const auto& [first, last] : span.columns) pixels += last - first;
    EXPECT_LE(pixels, 64);
    ++checked;
  }
  EXPECT_EQ(checked, 200);
  EXPECT_TRUE(rays.PixelsOf(5, 6, 5, 6).columns.empty());  // far outside the view
}

}  // namespace
}  // namespace rgbdcal::sim
