#include "rgbdcal/eval/references.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace rgbdcal
