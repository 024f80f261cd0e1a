// A whole view through AnalyzeView: detection, 3-D corners, both poses and the diagnosis.
#include "rgbdcal/target/view.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/target/annotate.h"
#include "rgbdcal/target/synthetic_view.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

TEST(View, RgbdViewOfOneBoard) {
  const RigSpec rig = HandEyeBoardRig();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d truth = testing::LookAtBoard(rig.boards[0], 1.0, 25, -10, 5);
  testing::RenderOptions render;
  render.blur_sigma_px = 0.6;
  render.noise_sigma = 2;
  const ColorImage color = testing::RenderColor({{&pattern, truth}}, k, render);
  const DepthImage depth = testing::AddDepthNoise(testing::RenderDepth({{&pattern, truth}}, k), {});
  const BoardDetector detector(rig);
  for (const CornerDepthMode mode : {CornerDepthMode::kPaper, CornerDepthMode::kRobust}) {
    ViewOptions options;
    options.depth.mode = mode;
    const ViewResult view = AnalyzeView(detector, color.data, &k, &depth, 0, options);
    ASSERT_EQ(view.boards.size(), 1u);
    const BoardViewResult& board = view.boards[0];
    EXPECT_TRUE(board.found) << board.reason;
    EXPECT_TRUE(view.summary.success);
    EXPECT_EQ(board.markers_found, 63);
    EXPECT_EQ(board.markers_expected, 63);
    EXPECT_EQ(board.charuco_corners, 104);
    EXPECT_EQ(board.corners_with_depth + board.corners_without_depth, 252);
    ASSERT_TRUE(board.has_pnp && board.has_rgbd);
    EXPECT_THAT(board.pnp.cam_from_board, Rigid3dNear(truth, DegToRad(0.1), 0.001));
    ASSERT_TRUE(board.rgbd.summary.success) << board.rgbd.summary.reason;
    const double t_mm = 1e3 * TranslationDistance(board.rgbd.cam_from_board, truth);
    const double r_deg = RadToDeg(RotationDistanceRad(board.rgbd.cam_from_board, truth));
    std::printf(
        "%s: RGB-D pose %.2f mm %.3f deg, %d/%d corners used, residual %.2f mm; PnP %.3f mm\n",
        CornerDepthModeName(mode), t_mm, r_deg, board.rgbd.summary.points_used,
        board.rgbd.summary.points_given, 1e3 * board.rgbd.summary.rms_residual_m,
        1e3 * TranslationDistance(board.pnp.cam_from_board, truth));
    EXPECT_LT(t_mm, mode == CornerDepthMode::kRobust ? 1.0 : 3.0);
    EXPECT_LT(r_deg, mode == CornerDepthMode::kRobust ? 0.2 : 0.5);
    ASSERT_TRUE(view.depth_summary.has_value());
    EXPECT_EQ(view.depth_summary->mode, mode);
  }
}

TEST(View, DiagnosesMissingBoards) {
  const RigSpec rig = HandEyeBoardRig();
  const Intrinsics k = testing::D415ColorIntrinsics();
  const BoardDetector detector(rig);
  // Nothing there.
  const cv::Mat empty(k.height, k.width, CV_8UC1, cv::Scalar(120));
  ViewResult view = AnalyzeView(detector, empty, &k, nullptr, std::nullopt);
  EXPECT_FALSE(view.summary.success);
  EXPECT_FALSE(view.boards[0].found);
  EXPECT_THAT(view.boards[0].reason,
              HasSubstr("no marker of this board found (ids 0..62, DICT_5X5_250)"));
  // Only the two leftmost columns of squares in the image: a few markers, too few corners.
  const BoardPattern pattern(rig.boards[0]);
  const Rigid3d edge = testing::LookAtBoard(rig.boards[0], 0.7, 0, 0, 0, {0.59, 0});
  const cv::Mat gray = testing::RenderGray({{&pattern, edge}}, k);
  view = AnalyzeView(detector, gray, &k, nullptr, std::nullopt);
  EXPECT_FALSE(view.boards[0].found);
  EXPECT_GT(view.boards[0].markers_found, 0);
  EXPECT_THAT(view.boards[0].reason, HasSubstr("ChArUco corners interpolated"));
  EXPECT_THAT(view.boards[0].reason, HasSubstr("a pose needs 6"));
  // Without intrinsics: found from the detection alone, and it says so.
  const Rigid3d centre = testing::LookAtBoard(rig.boards[0], 1.0, 0, 0, 0);
  const cv::Mat seen = testing::RenderGray({{&pattern, centre}}, k);
  view = AnalyzeView(detector, seen, nullptr, nullptr, std::nullopt);
  EXPECT_TRUE(view.boards[0].found);
  EXPECT_FALSE(view.boards[0].has_pnp);
  EXPECT_THAT(view.boards[0].reason, HasSubstr("no camera intrinsics"));
  // Intrinsics for another image size.
  Intrinsics other = k;
  other.width = 640;
  EXPECT_THROW(AnalyzeView(detector, seen, &other, nullptr, std::nullopt), InputError);
}

TEST(View, CuboidViewsSayWhichFaceTheySee) {
  const RigSpec rig = PaperCuboidRig();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d truth = testing::LookAtBoard(rig.boards[1], 1.0, 0, 30, 0);
  const cv::Mat gray = testing::RenderGray({{&pattern, truth}}, k);
  const BoardDetector detector(rig);
  const ViewResult view = AnalyzeView(detector, gray, &k, nullptr, 3);
  ASSERT_EQ(view.boards.size(), 3u);
  EXPECT_FALSE(view.boards[0].found);
  EXPECT_FALSE(view.boards[0].considered);
  EXPECT_THAT(view.boards[0].reason, HasSubstr("not assigned to view 3"));
  EXPECT_TRUE(view.boards[1].found) << view.boards[1].reason;
  EXPECT_THAT(view.boards[1].pnp.cam_from_board, Rigid3dNear(truth, DegToRad(0.1), 0.001));
  EXPECT_EQ(view.summary.message, "found top");
  // Without the view: found, but flagged.
  const ViewResult any = AnalyzeView(detector, gray, &k, nullptr, std::nullopt);
  EXPECT_TRUE(any.boards[0].found);
  EXPECT_TRUE(any.boards[0].ambiguous_ids);
  EXPECT_THAT(any.boards[0].reason, HasSubstr("share marker ids"));
  EXPECT_THAT(any.boards[1].reason, HasSubstr("no marker of this board found"));
  // Drawing touches the image and keeps its size.
  cv::Mat canvas = gray.clone();
  DrawView(view, rig, &k, &canvas);
  EXPECT_EQ(canvas.type(), CV_8UC3);
  EXPECT_EQ(canvas.size(), gray.size());
}

}  // namespace
}  // namespace rgbdcal
