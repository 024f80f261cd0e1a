#include "rgbdcal/target/board.h"

#include <cctype>
#include <cmath>
#include <sstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& key, const std::string& what) {
  throw InputError(where + ": " + key + ": " + what);
}

std::string Number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

const std::vector<DictionaryInfo>& KnownDictionaries() {
  static const std::vector<DictionaryInfo> dictionaries = {
      {"DICT_4X4_50", 4, 50, 0},
      {"DICT_4X4_100", 4, 100, 1},
      {"DICT_4X4_250", 4, 250, 2},
      {"DICT_4X4_1000", 4, 1000, 3},
      {"DICT_5X5_50", 5, 50, 4},
      {"DICT_5X5_100", 5, 100, 5},
      {"DICT_5X5_250", 5, 250, 6},
      {"DICT_5X5_1000", 5, 1000, 7},
      {"DICT_6X6_50", 6, 50, 8},
      {"DICT_6X6_100", 6, 100, 9},
      {"DICT_6X6_250", 6, 250, 10},
      {"DICT_6X6_1000", 6, 1000, 11},
      {"DICT_7X7_50", 7, 50, 12},
      {"DICT_7X7_100", 7, 100, 13},
      {"DICT_7X7_250", 7, 250, 14},
      {"DICT_7X7_1000", 7, 1000, 15},
      {"DICT_ARUCO_ORIGINAL", 5, 1024, 16},
      {"DICT_APRILTAG_16h5", 4, 30, 17},
      {"DICT_APRILTAG_25h9", 5, 35, 18},
      {"DICT_APRILTAG_36h10", 6, 2320, 19},
      {"DICT_APRILTAG_36h11", 6, 587, 20},
  };
  return dictionaries;
}

const DictionaryInfo* FindDictionary(std::string_view name) {
  for (const DictionaryInfo& info : KnownDictionaries()) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

void BoardSpec::Check(const std::string& where) const {
  if (name.empty()) Fail(where, "name", "must not be empty");
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') {
      Fail(where, "name", "'" + name + "': use letters, digits, '_', '-' and '.' only");
    }
  }
  if (squares_x < 2) Fail(where, "squares_x", "must be at least 2, got " + Number(squares_x));
  if (squares_y < 2) Fail(where, "squares_y", "must be at least 2, got " + Number(squares_y));
  // Bounds that keep id arithmetic far from overflow; real boards have a few hundred squares.
  if (squares_x > 1000 || squares_y > 1000) {
    Fail(where, squares_x > 1000 ? "squares_x" : "squares_y", "more than 1000 squares");
  }
  if (!std::isfinite(square_length) || square_length <= 0) {
    Fail(where, "square_length",
         "must be a positive length in metres, got " + Number(square_length));
  }
  if (!std::isfinite(marker_length) || marker_length <= 0) {
    Fail(where, "marker_length",
         "must be a positive length in metres, got " + Number(marker_length));
  }
  if (marker_length >= square_length) {
    Fail(where, "marker_length",
         "must be smaller than square_length (" + Number(square_length) + " m), got " +
             Number(marker_length) + " m");
  }
  if (!std::isfinite(margin) || margin < 0) {
    Fail(where, "margin", "must be a non-negative length in metres, got " + Number(margin));
  }
  const DictionaryInfo* info = FindDictionary(dictionary);
  if (info == nullptr) {
    Fail(where, "dictionary",
         "unknown dictionary '" + dictionary + "' (expected one of OpenCV's, e.g. DICT_5X5_250)");
  }
  if (first_marker_id < 0) {
    Fail(where, "first_marker_id", "must be non-negative, got " + Number(first_marker_id));
  }
  if (first_marker_id > info->size || NumMarkers() > info->size - first_marker_id) {
    Fail(where, "first_marker_id",
         "the board needs ids " + Number(first_marker_id) + ".." +
             Number(first_marker_id + NumMarkers() - 1) + " but " + dictionary + " has only " +
             Number(info->size) + " markers");
  }
  if (!rig_from_board.translation.allFinite()) {
    Fail(where, "rig_from_board.translation", "must be finite");
  }
}

int BoardSpec::NumMarkers() const { return squares_x * squares_y / 2; }

bool BoardSpec::HasMarker(int marker_id) const {
  return marker_id >= first_marker_id && marker_id < EndMarkerId();
}

bool BoardSpec::HasLabel(int label) const { return label >= 0 && HasMarker(LabelMarkerId(label)); }

Eigen::Vector2i MarkerSquare(const BoardSpec& board, int marker_id) {
  THROW_CHECK(board.HasMarker(marker_id)) << "marker " << marker_id << " not on " << board.name;
  // Squares in row-major order from the top-left; every second one (starting with the second) is
  // white and holds the next marker. Square k is white iff (ix + iy) is odd.
  const int index = marker_id - board.first_marker_id;
  // Row iy holds the white squares with ix of parity (iy + 1) % 2; count them row by row.
  int remaining = index;
  for (int iy = 0; iy < board.squares_y; ++iy) {
    const int first_ix = (iy + 1) % 2;
    const int in_row = (board.squares_x - first_ix + 1) / 2;
    if (remaining < in_row) return Eigen::Vector2i(first_ix + 2 * remaining, iy);
    remaining -= in_row;
  }
  throw std::logic_error("MarkerSquare: inconsistent board layout");
}

std::optional<int> MarkerInSquare(const BoardSpec& board, int ix, int iy) {
  if (ix < 0 || iy < 0 || ix >= board.squares_x || iy >= board.squares_y) return std::nullopt;
  if ((ix + iy) % 2 == 0) return std::nullopt;  // black square
  // Squares before (ix, iy) in row-major order, of which every white one holds a marker.
  const int linear = iy * board.squares_x + ix;
  return board.first_marker_id + linear / 2;
}

Eigen::Vector3d MarkerCornerInBoard(const BoardSpec& board, int label) {
  THROW_CHECK(board.HasLabel(label)) << "label " << label << " not on " << board.name;
  const Eigen::Vector2i square = MarkerSquare(board, LabelMarkerId(label));
  const double inset = (board.square_length - board.marker_length) / 2;
  const double x0 = square.x() * board.square_length + inset;
  const double y0 = square.y() * board.square_length + inset;
  const double m = board.marker_length;
  switch (LabelCorner(label)) {
    case 0:
      return {x0, y0, 0};
    case 1:
      return {x0 + m, y0, 0};
    case 2:
      return {x0 + m, y0 + m, 0};
    default:
      return {x0, y0 + m, 0};
  }
}

std::vector<Eigen::Vector3d> MarkerCornersInBoard(const BoardSpec& board, int marker_id) {
  std::vector<Eigen::Vector3d> corners;
  for (int j = 0; j < 4; ++j)
    corners.push_back(MarkerCornerInBoard(board, MakeLabel(marker_id, j)));
  return corners;
}

Eigen::Vector3d CharucoCornerInBoard(const BoardSpec& board, int charuco_id) {
  THROW_CHECK(charuco_id >= 0 && charuco_id < board.NumCharucoCorners())
      << "ChArUco corner " << charuco_id << " not on " << board.name;
  const int ix = charuco_id % (board.squares_x - 1);
  const int iy = charuco_id / (board.squares_x - 1);
  return {(ix + 1) * board.square_length, (iy + 1) * board.square_length, 0};
}

std::optional<int> CharucoCornerAtGrid(const BoardSpec& board, int gx, int gy) {
  if (gx < 1 || gy < 1 || gx > board.squares_x - 1 || gy > board.squares_y - 1) return std::nullopt;
  return (gx - 1) + (gy - 1) * (board.squares_x - 1);
}

}  // namespace rgbdcal
