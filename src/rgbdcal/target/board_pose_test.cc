#include "rgbdcal/target/board_pose.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/target/synthetic_view.h"

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

struct Correspondences {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
};

Correspondences Project(const BoardSpec& board, const Rigid3d& cam_from_board, const Intrinsics& k,
                        double noise_px = 0, uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  Correspondences c;
  for (int id = 0; id < board.NumCharucoCorners(); ++id) {
    const Eigen::Vector3d point = CharucoCornerInBoard(board, id);
    Eigen::Vector2d pixel = k.Project(cam_from_board * point);
    if (noise_px > 0) {
      // y then x: one draw per statement (argument order is unspecified; GCC's order).
      const double dy = noise(rng), dx = noise(rng);
      pixel += Eigen::Vector2d(dx, dy) * noise_px;
    }
    c.pixels.push_back(pixel);
    c.points.push_back(point);
  }
  return c;
}

TEST(BoardPose, PnpRecoversExactPoses) {
  const BoardSpec board;
  Intrinsics k = testing::D415ColorIntrinsics();
  for (const DistortionModel model : {DistortionModel::kNone, DistortionModel::kBrownConrady,
                                      DistortionModel::kInverseBrownConrady}) {
    k.model = model;
    k.coeffs = model == DistortionModel::kNone
                   ? std::array<double, kLensCoefficients>{}
                   : std::array<double, kLensCoefficients>{0.1, -0.2, 0.001, 0.002, 0.05};
    const Rigid3d truth = testing::LookAtBoard(board, 1.0, 30, -20, 10, {0.1, 0.05});
    const Correspondences c = Project(board, truth, k);
    const BoardPose pose = EstimatePosePnp(c.pixels, c.points, k);
    ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
    EXPECT_THAT(pose.cam_from_board, Rigid3dNear(truth, 1e-8, 1e-8));
    EXPECT_LT(pose.summary.reprojection_rms_px, 1e-5);
    EXPECT_EQ(pose.summary.points_used, 104);
    EXPECT_LT(pose.summary.ambiguity_ratio, 0.5);
    EXPECT_TRUE(pose.summary.reason.empty()) << pose.summary.reason;
  }
}

// With 0.1 px of corner noise (more than our synthetic detection error) at 1 m.
TEST(BoardPose, PnpWithPixelNoise) {
  const BoardSpec board;
  const Intrinsics k = testing::D415ColorIntrinsics();
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Rigid3d truth = testing::LookAtBoard(board, 1.0, 10.0 * seed - 30, 5, 0);
    const Correspondences c = Project(board, truth, k, 0.1, seed);
    const BoardPose pose = EstimatePosePnp(c.pixels, c.points, k);
    ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
    EXPECT_THAT(pose.cam_from_board, Rigid3dNear(truth, DegToRad(0.1), 0.001));
    EXPECT_NEAR(pose.summary.reprojection_rms_px, 0.1 * std::sqrt(2.0), 0.03);
  }
}

TEST(BoardPose, PnpSaysWhyItFails) {
  const BoardSpec board;
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d truth = testing::LookAtBoard(board, 1.0, 20, 0, 0);
  Correspondences c = Project(board, truth, k);
  // Too few.
  BoardPose pose = EstimatePosePnp({c.pixels.begin(), c.pixels.begin() + 5},
                                   {c.points.begin(), c.points.begin() + 5}, k);
  EXPECT_FALSE(pose.summary.success);
  EXPECT_THAT(pose.summary.reason, HasSubstr("only 5 ChArUco corners; PnP needs at least 6"));
  // One row of corners (ids 0..12).
  pose = EstimatePosePnp({c.pixels.begin(), c.pixels.begin() + 13},
                         {c.points.begin(), c.points.begin() + 13}, k);
  EXPECT_FALSE(pose.summary.success);
  EXPECT_THAT(pose.summary.reason, HasSubstr("lie on one line"));
  // A third of the corners misdetected by 8 px.
  for (size_t i = 0; i < c.pixels.size(); i += 3) c.pixels[i].x() += 8;
  pose = EstimatePosePnp(c.pixels, c.points, k);
  EXPECT_FALSE(pose.summary.success);
  EXPECT_THAT(pose.summary.reason, HasSubstr("reprojection RMS"));
  EXPECT_GT(pose.summary.reprojection_rms_px, 2.0);
}

// Few corners of a small, far, frontal patch: the mirrored planar pose fits nearly as well.
TEST(BoardPose, PnpReportsTiltAmbiguity) {
  const BoardSpec board;
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d truth = testing::LookAtBoard(board, 4.0, 3, 2, 0);
  const Correspondences all = Project(board, truth, k, 0.3, 7);
  Correspondences patch;
  for (const int id : {0, 1, 2, 13, 14, 15, 26, 27, 28}) {
    patch.pixels.push_back(all.pixels[id]);
    patch.points.push_back(all.points[id]);
  }
  const BoardPose pose = EstimatePosePnp(patch.pixels, patch.points, k);
  ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
  EXPECT_GT(pose.summary.ambiguity_ratio, 0.7);
  EXPECT_THAT(pose.summary.reason, HasSubstr("tilt ambiguous"));
}

std::vector<LabelledCorner> LiftedCorners(const BoardSpec& board, const Rigid3d& cam_from_board,
                                          double noise_m, int outliers, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  std::vector<LabelledCorner> corners;
  for (int label = 0; label < board.NumLabels(); ++label) {
    LabelledCorner c;
    c.board = 0;
    c.label = label;
    c.has_point = true;
    Eigen::Vector3d error;  // z to x, one draw per statement (GCC's argument order)
    for (int k = 2; k >= 0; --k) error(k) = noise(rng);
    c.point_in_cam = cam_from_board * MarkerCornerInBoard(board, label) + noise_m * error;
    if (label % 25 == 3 && outliers-- > 0) c.point_in_cam.z() += 0.05;  // flying pixels
    corners.push_back(c);
  }
  return corners;
}

TEST(BoardPose, RgbdRecoversThePose) {
  const BoardSpec board;
  const Rigid3d truth = testing::LookAtBoard(board, 1.0, -25, 15, 5);
  BoardPose pose = EstimateBoardPoseRgbd(LiftedCorners(board, truth, 0, 0, 1), 0, board);
  ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
  EXPECT_THAT(pose.cam_from_board, Rigid3dNear(truth, 1e-9, 1e-9));
  // 1 mm of noise per axis and 10 gross outliers.
  pose = EstimateBoardPoseRgbd(LiftedCorners(board, truth, 0.001, 10, 2), 0, board);
  ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
  EXPECT_THAT(pose.cam_from_board, Rigid3dNear(truth, DegToRad(0.2), 0.0005));
  EXPECT_EQ(pose.summary.points_given, 252);
  EXPECT_LE(pose.summary.points_used, 242);
  EXPECT_GE(pose.summary.points_used, 230);
  EXPECT_NEAR(pose.summary.rms_residual_m, 0.001 * std::sqrt(3.0), 0.0005);
}

TEST(BoardPose, RgbdSaysWhyItFails) {
  const BoardSpec board;
  const Rigid3d truth = testing::LookAtBoard(board, 1.0, 0, 0, 0);
  std::vector<LabelledCorner> corners = LiftedCorners(board, truth, 0, 0, 1);
  for (size_t i = 5; i < corners.size(); ++i) corners[i].has_point = false;
  BoardPose pose = EstimateBoardPoseRgbd(corners, 0, board);
  EXPECT_FALSE(pose.summary.success);
  EXPECT_THAT(pose.summary.reason, HasSubstr("only 5 corners with depth"));
  EXPECT_THAT(pose.summary.reason, HasSubstr("247 corners had no valid depth"));
  // Corners of another board do not count.
  pose = EstimateBoardPoseRgbd(LiftedCorners(board, truth, 0, 0, 1), 1, board);
  EXPECT_FALSE(pose.summary.success);
  EXPECT_EQ(pose.summary.points_given, 0);
}

}  // namespace
}  // namespace rgbdcal
