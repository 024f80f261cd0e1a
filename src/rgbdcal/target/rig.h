// A rig: one or more ChArUco boards fixed to each other (the paper's cuboid, its double-sided
// board, or a single board), and which camera position sees which board. Mirrored 1:1 by rig files
// (rig_io.h).
//
// Frames: the rig frame is arbitrary (the shipped rigs use the front board's frame); each board's
// `rig_from_board` maps its board frame (board.h, OpenCV 4.6's ChArUco frame) into it.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/target/board.h"

namespace rgbdcal {

struct RigSpec {
  std::vector<BoardSpec> boards;
  // Camera position (the <cam> of a dataset's file names) -> name of the board it sees. Needed
  // when boards share marker ids (the cuboid: three identical boards); optional otherwise.
  std::map<int, std::string> views;

  // Throws InputError naming the entry and the problem: no boards, a bad board (BoardSpec::Check),
  // duplicate board names, a view naming an unknown board or a negative camera position.
  void Check() const;

  // Index into `boards`, or nullopt.
  std::optional<int> FindBoard(const std::string& name) const;
  // The board a camera position is assigned to by `views`, or nullopt if it has no entry.
  std::optional<int> BoardForView(int view) const;
  // True if boards `a` and `b` use the same dictionary and overlapping id ranges, so a marker
  // alone cannot tell them apart.
  bool BoardsShareIds(int a, int b) const;

  // Marker corner `label` of board `board` in the rig frame, metres.
  Eigen::Vector3d MarkerCornerInRig(int board, int label) const;
  // face_from_face: maps board `b`'s frame into board `a`'s (a_from_b).
  Rigid3d BoardFromBoard(int a, int b) const;
};

// The paper's rigs and the hand-eye board, as shipped in data/rigs/ (the files are the reference;
// these build the same values in code for tests and the simulator).
//  - PaperCuboidRig(): boards front, top, back (identical, ids 0..62), rig frame = front's frame;
//    views 0,1 -> front, 2,3 -> top, 4,5 -> back.
//  - PaperDoubleSidedRig(): front and back 1.2 mm apart; views 0..3 -> front, 4,5 -> back.
//  - HandEyeBoardRig(): one board "board", rig frame = its frame.
RigSpec PaperCuboidRig();
RigSpec PaperDoubleSidedRig();
RigSpec HandEyeBoardRig();

// The paper's face geometry is written in the board frame of OpenCV before 4.6 (origin at the
// bottom-left outer corner, y up, z out of the board). For a board of height h = squares_y *
// square_length, legacy_from_board = Translation(0, h, 0) * RotX(180 deg) (its own inverse), so
// a face-to-face transform converts as
//   a_from_b = board_from_legacy(h_a) * legacy_a_from_legacy_b * legacy_from_board(h_b).
Rigid3d LegacyBoardFromBoard(double board_height);
Rigid3d ConvertLegacyFaceTransform(const Rigid3d& legacy_a_from_legacy_b, double height_a,
                                   double height_b);

}  // namespace rgbdcal
