// Geometry of the shipped rigs: the faces sit where the paper's box and double-sided board put
// them, checked with physical facts (faces perpendicular or opposite, plate edges meeting planes)
// and against the paper's expressions evaluated in the legacy board frame.
#include "rgbdcal/target/rig.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

constexpr double kTol = 1e-12;

// Outward normal of a board's printed face in the rig frame (board z points into the board).
Eigen::Vector3d OutwardNormal(const BoardSpec& board) {
  return -(board.rig_from_board.rotation * Eigen::Vector3d::UnitZ());
}

Eigen::Vector3d InRig(const BoardSpec& board, double x, double y) {
  return board.rig_from_board * Eigen::Vector3d(x, y, 0);
}

// OpenCV before 4.6 (the paper's program): origin at the bottom-left outer corner, y up, z out of
// the board; markers numbered from the top row; corner 0 = pos + (0, m), 1 = pos + (m, m),
// 2 = pos + (m, 0), 3 = pos, with pos the marker's lower-left corner.
Eigen::Vector3d LegacyMarkerCorner(const BoardSpec& board, int label) {
  const Eigen::Vector2i square = MarkerSquare(board, LabelMarkerId(label));
  const double inset = (board.square_length - board.marker_length) / 2;
  const int legacy_row = board.squares_y - 1 - square.y();
  const Eigen::Vector3d pos(square.x() * board.square_length + inset,
                            legacy_row * board.square_length + inset, 0);
  const double m = board.marker_length;
  const Eigen::Vector3d offsets[4] = {{0, m, 0}, {m, m, 0}, {m, 0, 0}, {0, 0, 0}};
  return pos + offsets[LabelCorner(label)];
}

Rigid3d Translation(double x, double y, double z) {
  return Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, z));
}
Rigid3d Rot(const Eigen::Vector3d& axis, double deg) {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(DegToRad(deg), axis)),
                 Eigen::Vector3d::Zero());
}

TEST(Rig, LegacyFrameConversion) {
  const BoardSpec board;
  // Every marker corner, converted from our frame, lands where the legacy layout puts it.
  const Rigid3d legacy_from_board = LegacyBoardFromBoard(board.height());
  for (int label = 0; label < board.NumLabels(); ++label) {
    EXPECT_TRUE((legacy_from_board * MarkerCornerInBoard(board, label))
                    .isApprox(LegacyMarkerCorner(board, label), 1e-12))
        << label;
  }
  // Its own inverse, and conversion there and back is the identity.
  EXPECT_THAT(legacy_from_board * legacy_from_board, Rigid3dNear(Rigid3d(), kTol, kTol));
  const Rigid3d some(Eigen::Quaterniond(0.3, -0.5, 0.2, 0.7), Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_THAT(LegacyBoardFromBoard(0.18) * ConvertLegacyFaceTransform(some, 0.18, 0.18) *
                  LegacyBoardFromBoard(0.18).Inverse(),
              Rigid3dNear(some, 1e-12, 1e-12));
}

// The paper's expressions, applied to legacy corner positions, give the same physical points as
// our rig applies to ours: same label, same place in the front board's legacy frame.
TEST(Rig, CuboidReproducesThePapersGeometry) {
  const RigSpec rig = PaperCuboidRig();
  const BoardSpec& board = rig.boards[0];
  const Rigid3d legacy_front_from_top = Translation(0.280, 0.187, -0.190) *
                                        Rot(Eigen::Vector3d::UnitY(), 180) *
                                        Rot(Eigen::Vector3d::UnitX(), -90);
  const Rigid3d legacy_front_from_back =
      Translation(0.280, 0.000, -0.200) * Rot(Eigen::Vector3d::UnitY(), 180);
  const Rigid3d legacy_from_board = LegacyBoardFromBoard(board.height());
  for (int label : {0, 1, 2, 3, 100, 251}) {
    EXPECT_TRUE((legacy_from_board * rig.MarkerCornerInRig(1, label))
                    .isApprox(legacy_front_from_top * LegacyMarkerCorner(board, label), 1e-12));
    EXPECT_TRUE((legacy_from_board * rig.MarkerCornerInRig(2, label))
                    .isApprox(legacy_front_from_back * LegacyMarkerCorner(board, label), 1e-12));
  }
}

TEST(Rig, CuboidFacesFormABox) {
  const RigSpec rig = PaperCuboidRig();
  ASSERT_EQ(rig.boards.size(), 3u);
  const BoardSpec& front = rig.boards[0];
  const BoardSpec& top = rig.boards[1];
  const BoardSpec& back = rig.boards[2];
  // Front faces the cameras at -z (its y points down, so "up" is -y).
  EXPECT_TRUE(OutwardNormal(front).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(OutwardNormal(top).isApprox(Eigen::Vector3d(0, -1, 0)));  // faces up
  EXPECT_TRUE(OutwardNormal(back).isApprox(Eigen::Vector3d(0, 0, 1)));  // faces away
  EXPECT_NEAR(OutwardNormal(front).dot(OutwardNormal(top)), 0, kTol);
  EXPECT_NEAR(OutwardNormal(front).dot(OutwardNormal(back)), -1, kTol);
  // Every face looks away from the box's centre.
  const Eigen::Vector3d centre = (InRig(front, 0.14, 0.09) + InRig(back, 0.14, 0.09)) / 2;
  for (const BoardSpec& face : rig.boards) {
    EXPECT_GT(OutwardNormal(face).dot(InRig(face, 0.14, 0.09) - centre), 0.05) << face.name;
  }
  // Back: 200 mm behind the front, over the same x and y ranges, x reversed.
  EXPECT_TRUE(InRig(back, 0, 0).isApprox(Eigen::Vector3d(0.28, 0, 0.2)));
  EXPECT_TRUE(InRig(back, 0.28, 0.18).isApprox(Eigen::Vector3d(0, 0.18, 0.2)));
  // Top: 7 mm above the front's squares, spanning the front's x range (reversed); its plate
  // (10 mm margin) reaches exactly from the front plane z = 0 to the back plane z = 0.2.
  EXPECT_TRUE(InRig(top, 0, 0).isApprox(Eigen::Vector3d(0.28, -0.007, 0.01)));
  EXPECT_TRUE(InRig(top, 0.28, 0).isApprox(Eigen::Vector3d(0, -0.007, 0.01)));
  EXPECT_NEAR(InRig(top, 0.1, -top.margin).z(), 0.0, kTol);
  EXPECT_NEAR(InRig(top, 0.1, top.height() + top.margin).z(), InRig(back, 0.1, 0.1).z(), kTol);
  // The top plate's front edge is 3 mm below the front plate's upper edge (y = -margin).
  EXPECT_NEAR(InRig(top, 0.1, 0.05).y() - InRig(front, 0.1, -front.margin).y(), 0.003, kTol);
  // Views as in the paper's table.
  EXPECT_EQ(rig.BoardForView(0), 0);
  EXPECT_EQ(rig.BoardForView(3), 1);
  EXPECT_EQ(rig.BoardForView(5), 2);
  EXPECT_EQ(rig.BoardForView(6), std::nullopt);
  EXPECT_TRUE(rig.BoardsShareIds(0, 1));
  EXPECT_TRUE(rig.BoardsShareIds(1, 2));
}

TEST(Rig, DoubleSidedBoardsAreBackToBack) {
  const RigSpec rig = PaperDoubleSidedRig();
  ASSERT_EQ(rig.boards.size(), 2u);
  const BoardSpec& front = rig.boards[0];
  const BoardSpec& back = rig.boards[1];
  EXPECT_NEAR(OutwardNormal(front).dot(OutwardNormal(back)), -1, kTol);
  // 1.2 mm behind the front plane, same outline, mirrored in x.
  EXPECT_TRUE(InRig(back, 0, 0).isApprox(Eigen::Vector3d(0.28, 0, 0.0012)));
  EXPECT_TRUE(InRig(back, 0.28, 0.18).isApprox(Eigen::Vector3d(0, 0.18, 0.0012)));
  // Marker 0 on the back sits behind the front's top-right square (mirrored).
  const Eigen::Vector3d back_marker0 = rig.MarkerCornerInRig(1, MakeLabel(0, 0));
  EXPECT_NEAR(back_marker0.x(), 0.28 - 0.02222, 1e-9);
  EXPECT_NEAR(back_marker0.y(), 0.00222, 1e-9);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(rig.BoardForView(v), 0);
  EXPECT_EQ(rig.BoardForView(4), 1);
  EXPECT_EQ(rig.BoardForView(5), 1);
  // The paper's statement in the legacy frame: back z = -1.2 mm (legacy z points out).
  const Rigid3d legacy_front_from_back =
      Translation(0.280, 0.0, -0.0012) * Rot(Eigen::Vector3d::UnitY(), 180);
  EXPECT_THAT(
      rig.BoardFromBoard(0, 1),
      Rigid3dNear(ConvertLegacyFaceTransform(legacy_front_from_back, 0.18, 0.18), kTol, kTol));
}

TEST(Rig, HandEyeIsOneBoard) {
  const RigSpec rig = HandEyeBoardRig();
  ASSERT_EQ(rig.boards.size(), 1u);
  EXPECT_EQ(rig.boards[0].NumMarkers(), 63);
  EXPECT_TRUE(rig.views.empty());
  EXPECT_EQ(rig.BoardForView(0), std::nullopt);
}

TEST(Rig, IdSharing) {
  RigSpec rig;
  rig.boards.resize(3);
  rig.boards[0].name = "a";
  rig.boards[1].name = "b";
  rig.boards[1].first_marker_id = 63;  // 63..125: disjoint from a
  rig.boards[2].name = "c";
  rig.boards[2].first_marker_id = 125;  // overlaps b in id 125
  rig.Check();
  EXPECT_FALSE(rig.BoardsShareIds(0, 1));
  EXPECT_TRUE(rig.BoardsShareIds(1, 2));
  rig.boards[2].dictionary = "DICT_6X6_250";
  EXPECT_FALSE(rig.BoardsShareIds(1, 2));
  EXPECT_EQ(rig.FindBoard("b"), 1);
  EXPECT_EQ(rig.FindBoard("z"), std::nullopt);
}

}  // namespace
}  // namespace rgbdcal
