// A ChArUco board: its description (mirrored 1:1 by the `boards:` entries of a rig file, see
// rig_io.h) and its geometry in the board frame.
//
// Board frame (the frame of OpenCV 4.6's cv::aruco::CharucoBoard, so that `cam_from_board` from
// PnP and `rig_from_board` in rig files refer to the same frame):
//  - origin at the outer corner of the squares that is the top-left one when the board is seen
//    upright, i.e. when marker `first_marker_id` is in the top row, second square from the left;
//  - x along the first row of squares (squares_x of them, to the right), y down along the columns
//    (squares_y of them), z = x cross y, pointing *into* the board (away from a camera that sees
//    it); the printed surface is the plane z = 0;
//  - metres.
// The top-left square (x in [0, s], y in [0, s], s = square_length) is black; a square (ix, iy)
// is black when ix and iy have the same parity. Markers sit centred in the white squares, numbered
// row by row from the top (y = 0), left to right, starting at `first_marker_id`. OpenCV before 4.6
// used a different frame (origin bottom-left, y up, z out of the board); see rig_io.h for how the
// paper's geometry, written in that older frame, was converted.
//
// Marker corners: corner j of a marker is, in OpenCV's order, j = 0 top-left (smallest x and y),
// 1 top-right, 2 bottom-right, 3 bottom-left; clockwise as seen in an image of the upright board.
// Label (paper eq. 10): label = marker_id * 4 + j.
//
// ChArUco corners: the (squares_x - 1) * (squares_y - 1) inner corners of the chessboard, id
// c = ix + iy * (squares_x - 1) at ((ix + 1) s, (iy + 1) s, 0), ix in [0, squares_x - 2].
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

// One of OpenCV's predefined ArUco dictionaries.
struct DictionaryInfo {
  std::string_view name;  // "DICT_5X5_250", as in cv::aruco::PREDEFINED_DICTIONARY_NAME
  int marker_bits = 0;    // bits per side of a marker, without the black border
  int size = 0;           // number of markers; valid ids are 0 .. size - 1
  int opencv_id = 0;      // the enum value of cv::aruco::PREDEFINED_DICTIONARY_NAME
};

// Every predefined dictionary of OpenCV 4.6, in enum order.
const std::vector<DictionaryInfo>& KnownDictionaries();
// nullptr for unknown names (names are case-sensitive, as OpenCV spells them).
const DictionaryInfo* FindDictionary(std::string_view name);

// A ChArUco board and where it sits in its rig. Defaults are the paper's board (Calib.io, 14 x 9
// squares of 20 mm, 15.56 mm markers, DICT_5X5_250, ids 0..62, on a 300 x 200 mm plate).
struct BoardSpec {
  std::string name = "board";
  int squares_x = 14;              // squares along the board's x axis
  int squares_y = 9;               // squares along the board's y axis
  double square_length = 0.020;    // metres
  double marker_length = 0.01556;  // metres; < square_length
  std::string dictionary = "DICT_5X5_250";
  int first_marker_id = 0;  // id of the first (top-left) marker; ids are consecutive
  // White border of the plate around the squares on each side, metres (optional in rig files).
  // The paper's plates are 300 x 200 mm around 280 x 180 mm of squares: 0.010. Only the
  // simulator's rendering uses it; detection does not depend on it.
  double margin = 0.010;
  // Pose of the board frame in the rig frame (x_in_rig = rig_from_board * x_in_board).
  Rigid3d rig_from_board;

  // Throws InputError naming `where` (e.g. "boards[1] (top)") and the key for: an empty name or
  // one with characters other than letters, digits, '_', '-', '.'; fewer
  // than 2 squares in a direction, non-positive or non-finite lengths, marker_length >=
  // square_length, negative margin, unknown dictionary, ids beyond the dictionary.
  void Check(const std::string& where = "board") const;

  // Number of markers: the white squares, floor(squares_x * squares_y / 2).
  int NumMarkers() const;
  int NumCharucoCorners() const { return (squares_x - 1) * (squares_y - 1); }
  // One past the last marker id.
  int EndMarkerId() const { return first_marker_id + NumMarkers(); }
  bool HasMarker(int marker_id) const;
  int NumLabels() const { return 4 * NumMarkers(); }
  // Labels run from first_marker_id * 4 to EndMarkerId() * 4 - 1.
  bool HasLabel(int label) const;

  double width() const { return squares_x * square_length; }   // x extent of the squares, m
  double height() const { return squares_y * square_length; }  // y extent of the squares, m
  double plate_width() const { return width() + 2 * margin; }  // the plate, margin included, m
  double plate_height() const { return height() + 2 * margin; }
};

// Square (column ix, row iy) holding a marker. Precondition: board.HasMarker(marker_id).
Eigen::Vector2i MarkerSquare(const BoardSpec& board, int marker_id);
// The marker in square (ix, iy), or nullopt for a black square or one outside the board.
std::optional<int> MarkerInSquare(const BoardSpec& board, int ix, int iy);

// Board-frame position (metres, z = 0) of a marker corner. Precondition: board.HasLabel(label).
Eigen::Vector3d MarkerCornerInBoard(const BoardSpec& board, int label);
// All four corners of a marker, j = 0..3.
std::vector<Eigen::Vector3d> MarkerCornersInBoard(const BoardSpec& board, int marker_id);
// Board-frame position of a ChArUco corner. Precondition: 0 <= id < NumCharucoCorners().
Eigen::Vector3d CharucoCornerInBoard(const BoardSpec& board, int charuco_id);
// The ChArUco corner at chessboard grid point (gx, gy) (gx in [0, squares_x], gy in [0,
// squares_y], at (gx s, gy s)), or nullopt if that grid point is on the outer border.
std::optional<int> CharucoCornerAtGrid(const BoardSpec& board, int gx, int gy);

// Splits a label into (marker id, corner j).
inline int LabelMarkerId(int label) { return label / 4; }
inline int LabelCorner(int label) { return label % 4; }
inline int MakeLabel(int marker_id, int corner) { return marker_id * 4 + corner; }

}  // namespace rgbdcal
