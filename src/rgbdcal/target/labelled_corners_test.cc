// 3-D corners from depth against the exact board corners, for `paper` and `robust` modes.
#include "rgbdcal/target/labelled_corners.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "rgbdcal/target/synthetic_view.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

struct Scene {
  BoardSpec board;
  Intrinsics k = testing::D415ColorIntrinsics();
  Rigid3d cam_from_board;
  std::vector<LabelledCorner> corners;  // at the exact projected pixels
};

Scene MakeScene(double distance, double yaw, double pitch) {
  Scene scene;
  scene.cam_from_board = testing::LookAtBoard(scene.board, distance, yaw, pitch, 4, {0.02, -0.01});
  for (int label = 0; label < scene.board.NumLabels(); ++label) {
    LabelledCorner corner;
    corner.label = label;
    corner.marker_id = LabelMarkerId(label);
    corner.corner = LabelCorner(label);
    corner.pixel = scene.k.Project(scene.cam_from_board * MarkerCornerInBoard(scene.board, label));
    scene.corners.push_back(corner);
  }
  return scene;
}

struct Stats {
  double mean = 0, rms = 0, median = 0, max = 0;
  int points = 0;
};

Stats ErrorsVsTruth(const Scene& scene, const CornerPoints& points) {
  std::vector<double> errors;
  for (const LabelledCorner& c : points.corners) {
    if (!c.has_point) continue;
    const Eigen::Vector3d truth = scene.cam_from_board * MarkerCornerInBoard(scene.board, c.label);
    errors.push_back((c.point_in_cam - truth).norm());
  }
  Stats s;
  s.points = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  double sum = 0, squares = 0;
  for (const double e : errors) {
    sum += e;
    squares += e * e;
  }
  s.mean = sum / errors.size();
  s.rms = std::sqrt(squares / errors.size());
  std::sort(errors.begin(), errors.end());
  s.median = errors[errors.size() / 2];
  s.max = errors.back();
  return s;
}

CornerDepthOptions Mode(CornerDepthMode mode) {
  CornerDepthOptions options;
  options.mode = mode;
  return options;
}

// Exact depth (0.1 mm units): robust is exact up to the plane fit; paper mode pays for rounding
// the corner to a pixel: up to ~0.55 mm sideways per axis at 1 m.
TEST(LabelledCorners, ExactDepth) {
  const Scene scene = MakeScene(1.0, 30, 10);
  const BoardPattern pattern(scene.board);
  const DepthImage depth = testing::RenderDepth({{&pattern, scene.cam_from_board}}, scene.k, 1e-4);
  const Stats paper = ErrorsVsTruth(
      scene, LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kPaper)));
  const Stats robust = ErrorsVsTruth(
      scene, LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kRobust)));
  std::printf("exact depth: paper mean %.3f max %.3f mm; robust mean %.4f max %.4f mm\n",
              1e3 * paper.mean, 1e3 * paper.max, 1e3 * robust.mean, 1e3 * robust.max);
  EXPECT_EQ(paper.points, 252);
  EXPECT_EQ(robust.points, 252);
  EXPECT_LT(robust.max, 1e-4);
  EXPECT_GT(paper.mean, 0.2e-3);  // rounding
  EXPECT_LT(paper.max, 1.0e-3);
}

// The comparison the issue asks for: D415-like noise, dropouts and flying pixels, 1 mm units,
// corners at their exact pixels (detection error excluded; see view_test.cc for the whole chain).
TEST(LabelledCorners, RobustBeatsPaperOnNoisyDepth) {
  Stats total_paper, total_robust;
  int views = 0;
  for (const auto& [distance, yaw] :
       std::vector<std::pair<double, double>>{{0.8, 0}, {1.0, 25}, {1.0, -40}, {1.2, 15}}) {
    const Scene scene = MakeScene(distance, yaw, 8);
    const BoardPattern pattern(scene.board);
    testing::DepthNoise noise;
    noise.seed = 100 + views;
    const DepthImage depth = testing::AddDepthNoise(
        testing::RenderDepth({{&pattern, scene.cam_from_board}}, scene.k, 0.001), noise);
    const CornerPoints paper_points =
        LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kPaper));
    const CornerPoints robust_points =
        LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kRobust));
    const Stats paper = ErrorsVsTruth(scene, paper_points);
    const Stats robust = ErrorsVsTruth(scene, robust_points);
    std::printf(
        "%.1f m yaw %+3.0f: paper %d pts mean %.2f median %.2f rms %.2f max %.1f mm | robust %d "
        "pts mean %.2f median %.2f rms %.2f max %.2f mm\n",
        distance, yaw, paper.points, 1e3 * paper.mean, 1e3 * paper.median, 1e3 * paper.rms,
        1e3 * paper.max, robust.points, 1e3 * robust.mean, 1e3 * robust.median, 1e3 * robust.rms,
        1e3 * robust.max);
    EXPECT_LT(robust.rms, paper.rms);
    EXPECT_LT(robust.median, paper.median);
    EXPECT_LT(robust.max, 3e-3) << "a flying pixel got through";
    EXPECT_LT(robust.rms, 1e-3);
    // Dropouts cost paper mode the corners that land on them; robust mode needs only a few pixels.
    EXPECT_EQ(paper_points.summary.num_no_depth, 252 - paper.points);
    EXPECT_GE(robust.points, paper.points);
    total_paper.mean += paper.mean;
    total_robust.mean += robust.mean;
    ++views;
  }
  std::printf("mean 3-D corner error over %d views: paper %.2f mm, robust %.2f mm\n", views,
              1e3 * total_paper.mean / views, 1e3 * total_robust.mean / views);
}

TEST(LabelledCorners, HolesFlyingPixelsAndRange) {
  Scene scene = MakeScene(1.0, 0, 0);
  const BoardPattern pattern(scene.board);
  DepthImage depth = testing::RenderDepth({{&pattern, scene.cam_from_board}}, scene.k, 0.001);
  // A hole of 15x15 px around corner 0, a flying pixel exactly at corner 100.
  const Eigen::Vector2d hole = scene.corners[0].pixel;
  depth.data(cv::Rect(static_cast<int>(hole.x()) - 7, static_cast<int>(hole.y()) - 7, 15, 15)) = 0;
  const Eigen::Vector2d fly = scene.corners[100].pixel;
  uint16_t& flying = depth.data.at<uint16_t>(static_cast<int>(std::lround(fly.y())),
                                             static_cast<int>(std::lround(fly.x())));
  flying = static_cast<uint16_t>(flying * 1.3);
  const CornerPoints paper =
      LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kPaper));
  const CornerPoints robust =
      LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kRobust));
  EXPECT_FALSE(paper.corners[0].has_point);
  EXPECT_FALSE(robust.corners[0].has_point);
  EXPECT_EQ(paper.summary.num_no_depth, 1);
  EXPECT_EQ(robust.summary.num_no_depth, 1);
  EXPECT_THAT(robust.summary.message, HasSubstr("251 of 252 corners have a robust 3-D point"));
  const Eigen::Vector3d truth = scene.cam_from_board * MarkerCornerInBoard(scene.board, 100);
  EXPECT_GT((paper.corners[100].point_in_cam - truth).norm(), 0.2);
  EXPECT_LT((robust.corners[100].point_in_cam - truth).norm(), 1e-3);
  EXPECT_EQ(paper.corners[100].depth_samples, 1);
  EXPECT_GT(robust.corners[100].depth_samples, 60);
  // A corner off the image, and a range that excludes the board.
  scene.corners[5].pixel = Eigen::Vector2d(-3, 10);
  CornerDepthOptions near = Mode(CornerDepthMode::kRobust);
  EXPECT_FALSE(LiftCorners(scene.corners, depth, scene.k, Mode(CornerDepthMode::kPaper))
                   .corners[5]
                   .has_point);
  near.max_depth_m = 0.9;
  EXPECT_EQ(LiftCorners(scene.corners, depth, scene.k, near).summary.num_with_point, 0);
}

TEST(LabelledCorners, DepthMustBeAlignedToColour) {
  const Scene scene = MakeScene(1.0, 0, 0);
  const DepthImage small(640, 480, 0.001);
  try {
    LiftCorners(scene.corners, small, scene.k);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("depth image is 640x480 but the colour camera is 1280x720"));
  }
  EXPECT_EQ(ParseCornerDepthMode("paper"), CornerDepthMode::kPaper);
  EXPECT_EQ(ParseCornerDepthMode("fast"), std::nullopt);
}

TEST(LabelledCorners, LabelsFollowEquationTen) {
  Detection detection;
  MarkerDetection marker;
  marker.id = 17;
  marker.board = 1;
  for (int j = 0; j < 4; ++j) marker.corners[j] = Eigen::Vector2d(j, 2 * j);
  detection.markers.push_back(marker);
  MarkerDetection stray = marker;
  stray.board = -1;
  detection.markers.push_back(stray);
  const std::vector<LabelledCorner> corners = LabelCorners(detection);
  ASSERT_EQ(corners.size(), 4u);  // unassigned markers have no labels
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(corners[j].label, 17 * 4 + j);
    EXPECT_EQ(corners[j].board, 1);
    EXPECT_EQ(corners[j].pixel, Eigen::Vector2d(j, 2 * j));
  }
}

}  // namespace
}  // namespace rgbdcal
