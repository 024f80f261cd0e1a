#include "rgbdcal/target/board.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

// The test checks our layout against OpenCV's own board objects, so it includes the aruco API
// (allowed in target/ only).
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <set>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

// The paper's board, by hand (board.h): square 20 mm, marker 15.56 mm, inset 2.22 mm.
TEST(Board, PaperBoardGeometryByHand) {
  const BoardSpec board;
  EXPECT_EQ(board.NumMarkers(), 63);
  EXPECT_EQ(board.NumCharucoCorners(), 13 * 8);
  EXPECT_EQ(board.NumLabels(), 252);
  EXPECT_NEAR(board.width(), 0.280, 1e-12);
  EXPECT_NEAR(board.height(), 0.180, 1e-12);
  // Marker 0 is in the top row, second square; corner 0 top-left, clockwise.
  EXPECT_EQ(MarkerSquare(board, 0), Eigen::Vector2i(1, 0));
  EXPECT_TRUE(MarkerCornerInBoard(board, 0).isApprox(Eigen::Vector3d(0.02222, 0.00222, 0), 1e-9));
  EXPECT_TRUE(MarkerCornerInBoard(board, 1).isApprox(Eigen::Vector3d(0.03778, 0.00222, 0), 1e-9));
  EXPECT_TRUE(MarkerCornerInBoard(board, 2).isApprox(Eigen::Vector3d(0.03778, 0.01778, 0), 1e-9));
  EXPECT_TRUE(MarkerCornerInBoard(board, 3).isApprox(Eigen::Vector3d(0.02222, 0.01778, 0), 1e-9));
  // Row 0 holds markers 0..6 (odd columns), row 1 starts with marker 7 in column 0.
  EXPECT_EQ(MarkerSquare(board, 6), Eigen::Vector2i(13, 0));
  EXPECT_EQ(MarkerSquare(board, 7), Eigen::Vector2i(0, 1));
  EXPECT_EQ(MarkerSquare(board, 62), Eigen::Vector2i(13, 8));
  // Marker 62, corner 2 (label 250): bottom-right of the last square, inset 2.22 mm.
  EXPECT_TRUE(MarkerCornerInBoard(board, 250).isApprox(Eigen::Vector3d(0.27778, 0.17778, 0), 1e-9));
  // ChArUco corners: id 0 at (s, s), id 12 at the end of the first inner row, id 13 below id 0.
  EXPECT_TRUE(CharucoCornerInBoard(board, 0).isApprox(Eigen::Vector3d(0.02, 0.02, 0)));
  EXPECT_TRUE(CharucoCornerInBoard(board, 12).isApprox(Eigen::Vector3d(0.26, 0.02, 0)));
  EXPECT_TRUE(CharucoCornerInBoard(board, 13).isApprox(Eigen::Vector3d(0.02, 0.04, 0)));
  EXPECT_TRUE(CharucoCornerInBoard(board, 103).isApprox(Eigen::Vector3d(0.26, 0.16, 0)));
}

TEST(Board, SquareMarkerAndGridLookupsAgree) {
  for (const auto& [sx, sy] : std::vector<std::pair<int, int>>{{14, 9}, {5, 7}, {4, 4}, {3, 6}}) {
    BoardSpec board;
    board.squares_x = sx;
    board.squares_y = sy;
    board.first_marker_id = 17;
    std::set<int> seen;
    for (int iy = 0; iy < sy; ++iy) {
      for (int ix = 0; ix < sx; ++ix) {
        const std::optional<int> id = MarkerInSquare(board, ix, iy);
        EXPECT_EQ(id.has_value(), (ix + iy) % 2 == 1) << ix << "," << iy;
        if (!id) continue;
        EXPECT_EQ(MarkerSquare(board, *id), Eigen::Vector2i(ix, iy));
        seen.insert(*id);
      }
    }
    EXPECT_EQ(static_cast<int>(seen.size()), board.NumMarkers());
    EXPECT_EQ(*seen.begin(), 17);
    EXPECT_EQ(*seen.rbegin(), board.EndMarkerId() - 1);
    for (int id = 0; id < board.NumCharucoCorners(); ++id) {
      const Eigen::Vector3d p = CharucoCornerInBoard(board, id);
      const int gx = static_cast<int>(std::lround(p.x() / board.square_length));
      const int gy = static_cast<int>(std::lround(p.y() / board.square_length));
      EXPECT_EQ(CharucoCornerAtGrid(board, gx, gy), id);
    }
    EXPECT_FALSE(CharucoCornerAtGrid(board, 0, 1));
    EXPECT_FALSE(CharucoCornerAtGrid(board, sx, 1));
  }
}

// Our board frame must be OpenCV 4.6's: the marker corners and chessboard corners of its
// CharucoBoard, for several layouts including an even number of rows.
TEST(Board, MatchesOpenCvCharucoBoard) {
  for (const auto& [sx, sy] : std::vector<std::pair<int, int>>{{14, 9}, {5, 7}, {6, 4}, {3, 3}}) {
    BoardSpec board;
    board.squares_x = sx;
    board.squares_y = sy;
    board.square_length = 0.03;
    board.marker_length = 0.021;
    const cv::Ptr<cv::aruco::CharucoBoard> opencv = cv::aruco::CharucoBoard::create(
        sx, sy, 0.03f, 0.021f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_250));
    ASSERT_EQ(static_cast<int>(opencv->ids.size()), board.NumMarkers());
    ASSERT_EQ(static_cast<int>(opencv->chessboardCorners.size()), board.NumCharucoCorners());
    for (size_t m = 0; m < opencv->ids.size(); ++m) {
      for (int j = 0; j < 4; ++j) {
        const cv::Point3f& expected = opencv->objPoints[m][j];
        const Eigen::Vector3d ours = MarkerCornerInBoard(board, MakeLabel(opencv->ids[m], j));
        EXPECT_NEAR(ours.x(), expected.x, 1e-6) << sx << "x" << sy << " marker " << m;
        EXPECT_NEAR(ours.y(), expected.y, 1e-6);
        EXPECT_NEAR(ours.z(), expected.z, 1e-6);
      }
    }
    for (size_t c = 0; c < opencv->chessboardCorners.size(); ++c) {
      const Eigen::Vector3d ours = CharucoCornerInBoard(board, static_cast<int>(c));
      EXPECT_NEAR(ours.x(), opencv->chessboardCorners[c].x, 1e-6);
      EXPECT_NEAR(ours.y(), opencv->chessboardCorners[c].y, 1e-6);
    }
  }
}

TEST(Board, DictionaryTableMatchesOpenCv) {
  for (const DictionaryInfo& info : KnownDictionaries()) {
    const cv::Ptr<cv::aruco::Dictionary> dictionary =
        cv::aruco::getPredefinedDictionary(info.opencv_id);
    EXPECT_EQ(dictionary->markerSize, info.marker_bits) << info.name;
    EXPECT_EQ(dictionary->bytesList.rows, info.size) << info.name;
    EXPECT_EQ(FindDictionary(info.name), &info);
  }
  EXPECT_EQ(FindDictionary("DICT_5X5_250")->opencv_id, cv::aruco::DICT_5X5_250);
  EXPECT_EQ(FindDictionary("dict_5x5_250"), nullptr);
}

std::string CheckError(const BoardSpec& board) {
  try {
    board.Check("boards[0] (front)");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Board, CheckNamesTheKeyAndTheProblem) {
  EXPECT_EQ(CheckError(BoardSpec()), "");
  auto with = [](auto change) {
    BoardSpec board;
    change(board);
    return CheckError(board);
  };
  EXPECT_THAT(with([](BoardSpec& b) { b.squares_x = 0; }),
              HasSubstr("boards[0] (front): squares_x: must be at least 2, got 0"));
  EXPECT_THAT(with([](BoardSpec& b) { b.squares_y = 1; }), HasSubstr("squares_y"));
  EXPECT_THAT(with([](BoardSpec& b) { b.squares_x = 5000; }), HasSubstr("more than 1000"));
  EXPECT_THAT(with([](BoardSpec& b) { b.square_length = 0; }), HasSubstr("square_length"));
  EXPECT_THAT(with([](BoardSpec& b) { b.square_length = NAN; }), HasSubstr("square_length"));
  EXPECT_THAT(with([](BoardSpec& b) { b.marker_length = -1; }), HasSubstr("marker_length"));
  EXPECT_THAT(with([](BoardSpec& b) { b.marker_length = 0.02; }),
              HasSubstr("marker_length: must be smaller than square_length (0.02 m)"));
  EXPECT_THAT(with([](BoardSpec& b) { b.margin = -0.001; }), HasSubstr("margin"));
  EXPECT_THAT(with([](BoardSpec& b) { b.dictionary = "DICT_5X5_251"; }),
              HasSubstr("dictionary: unknown dictionary 'DICT_5X5_251'"));
  EXPECT_THAT(with([](BoardSpec& b) { b.first_marker_id = -1; }), HasSubstr("first_marker_id"));
  EXPECT_THAT(with([](BoardSpec& b) { b.first_marker_id = 200; }),
              HasSubstr("needs ids 200..262 but DICT_5X5_250 has only 250"));
  EXPECT_THAT(with([](BoardSpec& b) { b.dictionary = "DICT_4X4_50"; }), HasSubstr("only 50"));
  EXPECT_THAT(with([](BoardSpec& b) { b.name = ""; }), HasSubstr("name: must not be empty"));
  EXPECT_THAT(with([](BoardSpec& b) { b.name = "a b"; }), HasSubstr("name"));
  // The largest first id that still fits.
  EXPECT_EQ(with([](BoardSpec& b) { b.first_marker_id = 187; }), "");
}

TEST(Board, LabelsAndIdRanges) {
  BoardSpec board;
  board.first_marker_id = 63;
  EXPECT_FALSE(board.HasMarker(62));
  EXPECT_TRUE(board.HasMarker(63));
  EXPECT_TRUE(board.HasMarker(125));
  EXPECT_FALSE(board.HasMarker(126));
  EXPECT_FALSE(board.HasLabel(251));
  EXPECT_TRUE(board.HasLabel(252));
  EXPECT_TRUE(board.HasLabel(503));
  EXPECT_FALSE(board.HasLabel(504));
  EXPECT_EQ(LabelMarkerId(503), 125);
  EXPECT_EQ(LabelCorner(503), 3);
  // A board with shifted ids has the same geometry by marker index.
  EXPECT_TRUE(MarkerCornerInBoard(board, MakeLabel(63, 0))
                  .isApprox(MarkerCornerInBoard(BoardSpec(), MakeLabel(0, 0))));
  EXPECT_THROW(MarkerCornerInBoard(board, 0), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
