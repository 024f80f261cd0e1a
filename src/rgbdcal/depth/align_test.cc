#include "rgbdcal/depth/align.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "rgbdcal/depth/test_scene.h"

namespace rgbdcal {
namespace {

using depth_test::BoardsScene;
using depth_test::BoxesScene;
using depth_test::D415Geometry;
using depth_test::PixelRay;
using depth_test::RenderDepth;
using depth_test::RenderOptions;
using depth_test::Scene;

Intrinsics Pinhole(int width, int height, double f, double c) {
  Intrinsics intrinsics;
  intrinsics.width = width;
  intrinsics.height = height;
  intrinsics.fx = intrinsics.fy = f;
  intrinsics.cx = intrinsics.cy = c;
  return intrinsics;
}

// Which object each colour pixel sees (ray cast from the colour camera).
std::vector<int> ColorObjectIds(const Scene& scene, const RgbdGeometry& geometry) {
  const Intrinsics& color = geometry.color_intrinsics;
  const Rigid3d depth_from_color = geometry.color_from_depth.Inverse();
  std::vector<int> ids(static_cast<size_t>(color.width) * color.height, -1);
  for (int v = 0; v < color.height; ++v) {
    for (int u = 0; u < color.width; ++u) {
      Eigen::Vector3d origin, direction;
      PixelRay(color, depth_from_color, u, v, &origin, &direction);
      const auto hit = scene.Cast(origin, direction);
      if (hit) ids[static_cast<size_t>(v) * color.width + u] = hit->object;
    }
  }
  return ids;
}

// True if the 3x3 neighbourhood of (u, v) lies inside the image and sees only `object`: the pixel
// is not at an occlusion boundary, where one colour pixel legitimately mixes two surfaces.
bool InteriorOf(const std::vector<int>& ids, int width, int height, int u, int v, int object) {
  if (u < 1 || v < 1 || u >= width - 1 || v >= height - 1) return false;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      if (ids[static_cast<size_t>(v + dv) * width + u + du] != object) return false;
    }
  }
  return true;
}

// The pixel round trip depth -> colour -> depth: each depth pixel is projected into colour (with
// the ground-truth geometry, in double precision), the aligned depth is read at the nearest colour
// pixel, deprojected there and projected back into the depth image. Counts the depth pixels whose
// round trip lands more than 1 px from where it started, among the pixels whose surface the
// colour camera sees away from occlusion boundaries (elsewhere a colour pixel mixes surfaces).
struct RoundTrip {
  int64_t checked = 0;
  int64_t off = 0;
  double Fraction() const { return checked ? static_cast<double>(off) / checked : 1.0; }
};

RoundTrip MeasureRoundTrip(const DepthImage& depth, const std::vector<int>& depth_ids,
                           const std::vector<int>& color_ids, const DepthImage& aligned,
                           const RgbdGeometry& geometry, AlignedDepthValue value, int step) {
  const Intrinsics& di = geometry.depth_intrinsics;
  const Intrinsics& ci = geometry.color_intrinsics;
  const Rigid3d& color_from_depth = geometry.color_from_depth;
  const Rigid3d depth_from_color = color_from_depth.Inverse();
  RoundTrip result;
  for (int v = 0; v < depth.height(); v += step) {
    for (int u = 0; u < depth.width(); u += step) {
      const uint16_t d = depth.at(u, v);
      if (d == 0) continue;
      const int object = depth_ids[static_cast<size_t>(v) * depth.width() + u];
      if (!InteriorOf(depth_ids, depth.width(), depth.height(), u, v, object)) continue;
      const Eigen::Vector3d p = di.Deproject(Eigen::Vector2d(u, v), d * depth.depth_units_m);
      const Eigen::Vector2d c = ci.Project(color_from_depth * p);
      const int cu = static_cast<int>(std::floor(c.x() + 0.5));
      const int cv = static_cast<int>(std::floor(c.y() + 0.5));
      if (!InteriorOf(color_ids, ci.width, ci.height, cu, cv, object)) continue;
      ++result.checked;
      const uint16_t a = aligned.at(cu, cv);
      if (a == 0) {
        ++result.off;
        continue;
      }
      // The point on colour ray (cu, cv) that the aligned value describes.
      const Eigen::Vector3d ray = ci.Deproject(Eigen::Vector2d(cu, cv), 1.0);
      double s;
      if (value == AlignedDepthValue::kTargetZ) {
        s = a * aligned.depth_units_m;  // the colour camera's Z
      } else {
        // The depth camera's Z: solve (depth_from_color * (s * ray)).z = a * units.
        const Eigen::Vector3d r = depth_from_color.rotation * ray;
        s = (a * aligned.depth_units_m - depth_from_color.translation.z()) / r.z();
      }
      const Eigen::Vector2d back = di.Project(depth_from_color * (s * ray));
      if ((back - Eigen::Vector2d(u, v)).norm() > 1.0) ++result.off;
    }
  }
  return result;
}

// Hand-made case with a target twice as dense as the source and corners 0.25 px away from the
// rounding thresholds: source corner x - 0.5 lands at 2x - 0.25, x + 0.5 at 2x + 1.75, so depth
// pixel x covers target columns [2x, 2x + 2] (same for rows) and the last source column/row
// (whose rectangle would reach column 8) is skipped entirely.
TEST(AlignDepthToColor, SplatsFootprintRectanglesNearestWinsAndSkipsPartialPixels) {
  RgbdGeometry geometry;
  geometry.depth_intrinsics = Pinhole(4, 4, 100, 1.5);
  geometry.color_intrinsics = Pinhole(8, 8, 200, 3.75);
  DepthImage depth(4, 4, 0.001);
  const uint16_t values[4][4] = {
      {900, 800, 700, 50}, {600, 0, 500, 50}, {400, 300, 1000, 50}, {50, 50, 50, 50}};
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) depth.data.at<uint16_t>(y, x) = values[y][x];
  }
  AlignSummary summary;
  const DepthImage aligned = AlignDepthToColor(depth, geometry, {}, &summary);
  ASSERT_EQ(aligned.width(), 8);
  ASSERT_EQ(aligned.height(), 8);
  // Expected: min over the non-zero source pixels (x, y <= 2) with 2x <= i <= 2x + 2 and
  // 2y <= j <= 2y + 2; the 50s in the last row and column never appear.
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 8; ++i) {
      uint16_t expected = 0;
      for (int y = 0; y <= 2; ++y) {
        for (int x = 0; x <= 2; ++x) {
          if (values[y][x] == 0 || i < 2 * x || i > 2 * x + 2 || j < 2 * y || j > 2 * y + 2) {
            continue;
          }
          expected = expected == 0 ? values[y][x] : std::min(expected, values[y][x]);
        }
      }
      EXPECT_EQ(aligned.at(i, j), expected) << "target pixel (" << i << ", " << j << ")";
    }
  }
  // A few by hand: (0, 0) only from (0, 0); (2, 2) is shared by the four top-left pixels, whose
  // zero does not count; column 7 and row 7 are never reached.
  EXPECT_EQ(aligned.at(0, 0), 900);
  EXPECT_EQ(aligned.at(2, 2), 600);
  EXPECT_EQ(aligned.at(3, 3), 0);  // only the zero source pixel (1, 1) covers it
  EXPECT_EQ(aligned.at(4, 4), 300);
  EXPECT_EQ(aligned.at(7, 7), 0);
  EXPECT_EQ(summary.source_valid_pixels, 15);
  EXPECT_EQ(summary.source_splatted_pixels, 8);
}

TEST(AlignDepthToColor, TranslationShiftsTheFootprintByTheDisparity) {
  // Same focal length, colour camera 10 cm to the left (x_in_color = x_in_depth - 0.1 m) and its
  // principal point 0.25 px further right, over a plane 1 m away: a point moves by
  // -f * 0.1 / z + 0.25 = -9.75 px, so depth corner x - 0.5 lands at x - 10.25 and x + 0.5 at
  // x - 9.25, which round to the colour columns [x - 10, x - 9].
  RgbdGeometry geometry;
  geometry.depth_intrinsics = Pinhole(64, 8, 100, 31.25);
  geometry.color_intrinsics = Pinhole(64, 8, 100, 31.5);
  geometry.color_from_depth = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.1, 0, 0));
  DepthImage depth(64, 8, 0.001);
  depth.data.setTo(1000);
  depth.data.at<uint16_t>(4, 40) = 990;  // a slightly nearer pixel, to find it again
  const DepthImage aligned = AlignDepthToColor(depth, geometry);
  EXPECT_EQ(aligned.at(30, 4), 990);
  EXPECT_EQ(aligned.at(31, 4), 990);
  EXPECT_EQ(aligned.at(29, 4), 1000);
  EXPECT_EQ(aligned.at(32, 4), 1000);
  EXPECT_EQ(aligned.at(54, 4), 1000);                                 // from depth column 63
  for (int u = 55; u < 64; ++u) EXPECT_EQ(aligned.at(u, 4), 0) << u;  // outside the depth view
  // Depth column 9 has its left corner at -0.75, which int(p + 0.5) rounds to 0: kept.
  EXPECT_EQ(aligned.at(0, 4), 1000);
}

TEST(AlignDepthToColor, RejectsBadInputs) {
  RgbdGeometry geometry = D415Geometry();
  DepthImage depth(640, 360, 0.001);
  EXPECT_THROW(AlignDepthToColor(depth, geometry), std::logic_error);  // wrong size
  DepthImage right(1280, 720, 0.001);
  geometry.depth_aligned_to_color = true;
  EXPECT_THROW(AlignDepthToColor(right, geometry), std::logic_error);
  DepthAligner aligner;
  EXPECT_THROW(aligner.AlignDepthToColor(right, D415Geometry(), &right), std::logic_error);
}

TEST(AlignedToColorGeometry, TakesTheColourIntrinsicsAndIdentity) {
  const RgbdGeometry geometry = D415Geometry();
  const RgbdGeometry aligned = AlignedToColorGeometry(geometry);
  EXPECT_TRUE(aligned.depth_aligned_to_color);
  EXPECT_EQ(aligned.depth_intrinsics, geometry.color_intrinsics);
  EXPECT_EQ(aligned.color_intrinsics, geometry.color_intrinsics);
  EXPECT_LT(aligned.color_from_depth.translation.norm(), 1e-15);
  EXPECT_LT(aligned.color_from_depth.RotationAngleRad(), 1e-15);
}

struct RoundTripCase {
  const char* name;
  AlignedDepthValue value;
  bool distorted_color;
  bool distorted_depth;
  // The distorted streams' lens is the rational_polynomial one below.
  bool rational = false;
};

// A rational lens with coefficients of the size an Azure Kinect's colour calibration states (k1,
// k2, p1, p2, k3, k4, k5, k6 at 1280x720).
constexpr std::array<double, kLensCoefficients> kRationalLens = {0.5157, -2.6167, 0.0007,  -0.0002,
                                                                 1.5485, 0.3964,  -2.4426, 1.4748};

class AlignRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

// The acceptance test of issue 5: on a simulated D415 recording (boxes at 0.6-1.5 m, depth noise
// of 0.08 px subpixel), the round trip depth -> colour -> depth leaves fewer than 0.1 % of valid
// depth pixels off by more than 1 px.
TEST_P(AlignRoundTrip, FewerThanOnePerMilleOffByMoreThanOnePixel) {
  const RoundTripCase& param = GetParam();
  RgbdGeometry geometry = D415Geometry();
  if (param.distorted_color)
    geometry.color_intrinsics.coeffs = {0.12, -0.25, 0.0012, -0.0008, 0.09};
  if (param.distorted_depth) {
    geometry.depth_intrinsics.coeffs = {0.05, -0.08, 0.0005, 0.0003, 0.01};
  }
  for (Intrinsics* lens : {&geometry.color_intrinsics, &geometry.depth_intrinsics}) {
    if (param.rational && lens->HasDistortion()) {
      lens->model = DistortionModel::kRationalPolynomial;
      lens->coeffs = kRationalLens;
    }
  }
  const Scene scene = BoxesScene();
  RenderOptions render;
  render.subpixel_noise_px = 0.08;
  std::vector<int> depth_ids;
  const DepthImage depth =
      RenderDepth(scene, geometry.depth_intrinsics, Rigid3d(), render, &depth_ids);
  const std::vector<int> color_ids = ColorObjectIds(scene, geometry);
  AlignOptions options;
  options.value = param.value;
  AlignSummary summary;
  const DepthImage aligned = AlignDepthToColor(depth, geometry, options, &summary);
  const int step = param.distorted_color || param.distorted_depth ? 3 : 1;
  const RoundTrip trip =
      MeasureRoundTrip(depth, depth_ids, color_ids, aligned, geometry, param.value, step);
  EXPECT_GT(trip.checked, 800000 / (step * step));
  EXPECT_LT(trip.Fraction(), 1e-3) << trip.off << " of " << trip.checked << " off by > 1 px";
  EXPECT_GT(summary.source_splatted_pixels, summary.source_valid_pixels * 9 / 10);
  RecordProperty("off_fraction", std::to_string(trip.Fraction()));
}

INSTANTIATE_TEST_SUITE_P(
    Modes, AlignRoundTrip,
    ::testing::Values(
        RoundTripCase{"source_z", AlignedDepthValue::kSourceZ, false, false},
        RoundTripCase{"target_z", AlignedDepthValue::kTargetZ, false, false},
        RoundTripCase{"source_z_distorted_color", AlignedDepthValue::kSourceZ, true, false},
        RoundTripCase{"target_z_distorted_depth", AlignedDepthValue::kTargetZ, false, true},
        RoundTripCase{"source_z_rational_color", AlignedDepthValue::kSourceZ, true, false, true},
        RoundTripCase{"target_z_rational_both", AlignedDepthValue::kTargetZ, true, true, true}),
    [](const auto& info) { return std::string(info.param.name); });

// Every colour pixel that sees, away from occlusion boundaries, a surface the depth camera also
// sees gets a depth value: splatting whole footprints leaves no pin-holes.
TEST(AlignDepthToColor, LeavesNoPinholesOnSurfacesBothCamerasSee) {
  const RgbdGeometry geometry = D415Geometry();
  const Scene scene = BoxesScene();
  std::vector<int> depth_ids;
  const DepthImage depth =
      RenderDepth(scene, geometry.depth_intrinsics, Rigid3d(), RenderOptions(), &depth_ids);
  const std::vector<int> color_ids = ColorObjectIds(scene, geometry);
  const DepthImage aligned = AlignDepthToColor(depth, geometry);
  const Intrinsics& ci = geometry.color_intrinsics;
  const Intrinsics& di = geometry.depth_intrinsics;
  const Rigid3d depth_from_color = geometry.color_from_depth.Inverse();
  int64_t checked = 0, holes = 0;
  for (int v = 0; v < ci.height; ++v) {
    for (int u = 0; u < ci.width; ++u) {
      const int object = color_ids[static_cast<size_t>(v) * ci.width + u];
      if (object < 0 || !InteriorOf(color_ids, ci.width, ci.height, u, v, object)) continue;
      Eigen::Vector3d origin, direction;
      PixelRay(ci, depth_from_color, u, v, &origin, &direction);
      const auto hit = scene.Cast(origin, direction);
      const Eigen::Vector2d pixel = di.Project(origin + hit->t * direction);
      const int du = static_cast<int>(std::floor(pixel.x() + 0.5));
      const int dv = static_cast<int>(std::floor(pixel.y() + 0.5));
      if (!InteriorOf(depth_ids, di.width, di.height, du, dv, object)) continue;
      ++checked;
      holes += aligned.at(u, v) == 0;
    }
  }
  EXPECT_GT(checked, 700000);
  EXPECT_LT(static_cast<double>(holes) / checked, 1e-3) << holes << " of " << checked;
}

// Distance from the aligned depth, deprojected with the colour intrinsics, to the surface the
// colour pixel sees (exact depth in 0.1 mm units on boards facing the camera within 20 degrees),
// over colour pixels away from occlusion boundaries.
double MaxSurfaceErrorM(const RgbdGeometry& geometry, AlignedDepthValue value,
                        int64_t* checked_out) {
  const Scene scene = BoardsScene();
  RenderOptions render;
  render.depth_units_m = 0.0001;
  const DepthImage depth = RenderDepth(scene, geometry.depth_intrinsics, Rigid3d(), render);
  const std::vector<int> color_ids = ColorObjectIds(scene, geometry);
  AlignOptions options;
  options.value = value;
  const DepthImage aligned = AlignDepthToColor(depth, geometry, options);
  const Intrinsics& ci = geometry.color_intrinsics;
  const Rigid3d depth_from_color = geometry.color_from_depth.Inverse();
  double worst = 0;
  int64_t checked = 0;
  for (int v = 0; v < ci.height; ++v) {
    for (int u = 0; u < ci.width; ++u) {
      const uint16_t a = aligned.at(u, v);
      const int object = color_ids[static_cast<size_t>(v) * ci.width + u];
      if (a == 0 || !InteriorOf(color_ids, ci.width, ci.height, u, v, object)) continue;
      ++checked;
      Eigen::Vector3d origin, direction;
      PixelRay(ci, depth_from_color, u, v, &origin, &direction);
      const auto hit = scene.Cast(origin, direction);
      // Along the colour ray the surface is at colour Z = hit->t; the aligned point is at colour
      // Z = a * units. The distance to the (planar) surface is the gap along the ray times the
      // cosine to the normal, bounded by the gap along the ray; we use the full gap (stricter).
      const double gap_z = std::abs(a * aligned.depth_units_m - hit->t);
      worst = std::max(worst, gap_z * direction.norm());
    }
  }
  *checked_out = checked;
  return worst;
}

TEST(AlignDepthToColor, TargetZLandsOnTheTrueSurfacesWithinOneMillimetre) {
  int64_t checked = 0;
  const double worst = MaxSurfaceErrorM(D415Geometry(), AlignedDepthValue::kTargetZ, &checked);
  EXPECT_GT(checked, 700000);
  EXPECT_LE(worst, 0.001);
  RecordProperty("worst_mm", std::to_string(worst * 1000));
}

TEST(AlignDepthToColor, SourceZLandsOnTheTrueSurfacesWithinOneMillimetreWithoutRotation) {
  RgbdGeometry geometry = D415Geometry();
  geometry.color_from_depth = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.015, 0, 0));
  int64_t checked = 0;
  const double worst = MaxSurfaceErrorM(geometry, AlignedDepthValue::kSourceZ, &checked);
  EXPECT_LE(worst, 0.001);
  EXPECT_GT(checked, 700000);
  RecordProperty("worst_mm", std::to_string(worst * 1000));
}

// The SDK's aligned depth is the depth camera's Z: with the D415's half-degree rotation,
// deprojecting it with the colour intrinsics is off by millimetres at the image edges (this is
// why kTargetZ exists). Pins the documented SDK semantics.
TEST(AlignDepthToColor, SourceZKeepsTheDepthCamerasZUnderRotation) {
  const RgbdGeometry geometry = D415Geometry();
  int64_t checked = 0;
  const double worst = MaxSurfaceErrorM(geometry, AlignedDepthValue::kSourceZ, &checked);
  EXPECT_GT(worst, 0.0015);
  // Bounded by the Z change a rotation by angle a and a shift t can cause on points within 2 m,
  // times the longest ray (|ray| < 1.3 at the image corners), plus the 1 mm of kTargetZ.
  const double bound = (geometry.color_from_depth.RotationAngleRad() * 2.0 +
                        geometry.color_from_depth.translation.norm()) *
                           1.3 +
                       0.001;
  EXPECT_LT(worst, bound);
  RecordProperty("worst_mm", std::to_string(worst * 1000));
}

TEST(AlignColorToDepth, TakesTheColourOfTheLastRectanglePixel) {
  const RgbdGeometry geometry = D415Geometry();
  const Scene scene = BoxesScene();
  DepthImage depth = RenderDepth(scene, geometry.depth_intrinsics, Rigid3d(), RenderOptions());
  depth.data.at<uint16_t>(100, 100) = 0;
  const ColorImage color =
      depth_test::PatternColor(geometry.color_intrinsics.width, geometry.color_intrinsics.height);
  AlignSummary summary;
  const ColorImage aligned = AlignColorToDepth(color, depth, geometry, &summary);
  ASSERT_EQ(aligned.width(), depth.width());
  ASSERT_EQ(aligned.height(), depth.height());
  const Intrinsics& di = geometry.depth_intrinsics;
  const Intrinsics& ci = geometry.color_intrinsics;
  int64_t checked = 0;
  for (int v = 0; v < depth.height(); v += 2) {
    for (int u = 0; u < depth.width(); u += 2) {
      const cv::Vec3b rgb = aligned.data.at<cv::Vec3b>(v, u);
      const uint16_t d = depth.at(u, v);
      if (d == 0) {
        EXPECT_EQ(rgb, cv::Vec3b(0, 0, 0));
        continue;
      }
      // The bottom-right footprint corner, rounded as the SDK does, names the colour pixel.
      const double z = d * depth.depth_units_m;
      const Eigen::Vector2d corner = ci.Project(geometry.color_from_depth *
                                                di.Deproject(Eigen::Vector2d(u + 0.5, v + 0.5), z));
      const int cu = static_cast<int>(corner.x() + 0.5), cv = static_cast<int>(corner.y() + 0.5);
      if (cu < 2 || cv < 2 || cu >= ci.width - 2 || cv >= ci.height - 2) continue;
      // Decode the pattern (R = u % 256, G = v % 256, B = 16 (u / 256) + v / 256).
      const int pu = rgb[0] + 256 * (rgb[2] / 16), pv = rgb[1] + 256 * (rgb[2] % 16);
      // Single precision in the aligner vs double here: off by one only at a rounding edge.
      EXPECT_LE(std::abs(pu - cu), 1) << u << "," << v;
      EXPECT_LE(std::abs(pv - cv), 1) << u << "," << v;
      checked += pu == cu && pv == cv;
    }
  }
  EXPECT_GT(checked, 200000);
  EXPECT_EQ(aligned.data.at<cv::Vec3b>(100, 100), cv::Vec3b(0, 0, 0));
  EXPECT_GT(summary.source_splatted_pixels, 0);
}

// One aligner over streams of different intrinsics and extrinsics gives what fresh aligners give:
// the ray cache is keyed correctly.
TEST(DepthAligner, CacheFollowsIntrinsicsAndRotation) {
  const Scene scene = BoxesScene();
  RgbdGeometry a = D415Geometry();
  RgbdGeometry b = a;
  b.depth_intrinsics.fx = b.depth_intrinsics.fy = 930;
  RgbdGeometry c = a;
  c.color_from_depth = Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.015, 0, 0), 1, 0, 0);
  DepthAligner shared;
  for (const RgbdGeometry* geometry : {&a, &b, &c, &a}) {
    const DepthImage depth =
        RenderDepth(scene, geometry->depth_intrinsics, Rigid3d(), RenderOptions());
    DepthImage from_shared, from_fresh;
    shared.AlignDepthToColor(depth, *geometry, &from_shared);
    DepthAligner fresh;
    fresh.AlignDepthToColor(depth, *geometry, &from_fresh);
    EXPECT_EQ(cv::norm(from_shared.data, from_fresh.data, cv::NORM_INF), 0);
  }
}

}  // namespace
}  // namespace rgbdcal
