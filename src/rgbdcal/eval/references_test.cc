#include "rgbdcal/eval/references.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rgbdcal {
namespace {

// With exact points, the paper's reference (camera 0's points replicated through the rig) equals
// the model reference, which equals the true corners.
TEST(References, PaperAndModelEqualTheTruthOnExactData) {
  const RigSpec rig = PaperCuboidRig();
  const Rigid3d base_from_rig = Rigid3d::FromTranslationEulerXyzDeg({1.3, -0.1, 1.0}, -90, 0, 3);
  const Rigid3d base_from_cam0 =
      base_from_rig * Rigid3d::FromTranslationEulerXyzDeg({0.1, 0.1, -1.0}, 20, 5, 1);
  const Rigid3d cam0_from_board0 =
      base_from_cam0.Inverse() * base_from_rig * rig.boards[0].rig_from_board;
  std::map<int, Eigen::Vector3d> points_in_cam0;
  const BoardSpec& board = rig.boards[0];
  for (int label = 0; label < board.NumLabels(); ++label) {
    points_in_cam0[label] = cam0_from_board0 * MarkerCornerInBoard(board, label);
  }
  const ReferencePoints paper =
      PaperReference(rig, 0, points_in_cam0, base_from_cam0, cam0_from_board0);
  const ReferencePoints model = ModelReference(rig, base_from_rig);
  ASSERT_EQ(paper.size(), 3u * 252);
  ASSERT_EQ(model.size(), 3u * 252);
  for (const auto& [key, point] : model) {
    const Eigen::Vector3d truth = base_from_rig * rig.MarkerCornerInRig(key.first, key.second);
    EXPECT_LT((point - truth).norm(), 1e-12);
    EXPECT_LT((paper.at(key) - truth).norm(), 1e-9);
  }
}

TEST(References, PoseErrorAtPointsIsHowFarThePoseMovesThem) {
  const Rigid3d exact = Rigid3d::FromTranslationEulerXyzDeg({1.0, -0.2, 0.8}, 10, -80, 35);
  const std::map<int, Eigen::Vector3d> points = {{0, {1.5, 0.0, 0.8}}, {1, {1.5, 0.1, 0.9}}};
  EXPECT_NEAR(PoseErrorAtPointsMm(exact, exact, points), 0.0, 1e-9);
  EXPECT_EQ(PoseErrorAtPointsMm(exact, exact, {}), 0.0);
  // The camera 2 mm off along base x: every point 2 mm off.
  const Rigid3d shifted(exact.rotation, exact.translation + Eigen::Vector3d(0.002, 0, 0));
  EXPECT_NEAR(PoseErrorAtPointsMm(shifted, exact, points), 2.0, 1e-9);
  // Turned by 0.1 deg about base z through the first point: it stays, the second (0.1 m from the
  // axis) moves 0.1 m * 0.1 deg; RMS over the two.
  const Rigid3d turn_about_first =
      Rigid3d(Eigen::Quaterniond::Identity(), points.at(0)) *
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(DegToRad(0.1), Eigen::Vector3d::UnitZ())),
              Eigen::Vector3d::Zero()) *
      Rigid3d(Eigen::Quaterniond::Identity(), -points.at(0));
  const double arc_mm = 2 * 100.0 * std::sin(DegToRad(0.1) / 2);
  EXPECT_NEAR(PoseErrorAtPointsMm(turn_about_first * exact, exact, points), arc_mm / std::sqrt(2.0),
              1e-9);
}

}  // namespace
}  // namespace rgbdcal
