#include "rgbdcal/target/board_pattern.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "rgbdcal/target/aruco_adapter.h"

namespace rgbdcal {
namespace {

TEST(BoardPattern, ReflectanceFollowsTheLayout) {
  const BoardSpec board;
  const BoardPattern pattern(board);
  // Black squares: (0, 0) and (1, 1); white square (1, 0) holds marker 0.
  EXPECT_EQ(pattern.ReflectanceAt({0.010, 0.010}), 0);
  EXPECT_EQ(pattern.ReflectanceAt({0.030, 0.030}), 0);
  // The white inset of square (1, 0) around marker 0 (marker spans x in [22.22, 37.78] mm).
  EXPECT_EQ(pattern.ReflectanceAt({0.0210, 0.010}), 1);
  EXPECT_EQ(pattern.ReflectanceAt({0.0390, 0.010}), 1);
  // Marker 0's black border (first of 7 cells of 2.2229 mm).
  EXPECT_EQ(pattern.ReflectanceAt({0.0230, 0.010}), 0);
  EXPECT_EQ(pattern.ReflectanceAt({0.030, 0.0030}), 0);
  // The plate margin is white; beyond it there is no plate.
  EXPECT_EQ(pattern.ReflectanceAt({-0.005, 0.05}), 1);
  EXPECT_EQ(pattern.ReflectanceAt({0.285, 0.185}), 1);
  EXPECT_EQ(pattern.ReflectanceAt({-0.011, 0.05}), -1);
  EXPECT_EQ(pattern.ReflectanceAt({0.05, 0.1901}), -1);
}

TEST(BoardPattern, MarkerBitsAreTheDictionarys) {
  BoardSpec board;
  board.first_marker_id = 40;
  const BoardPattern pattern(board);
  const DictionaryInfo* info = FindDictionary(board.dictionary);
  const cv::Mat cells = aruco_adapter::MarkerCells(info->opencv_id, 45);
  ASSERT_EQ(cells.rows, 7);
  const double inset = (board.square_length - board.marker_length) / 2;
  const Eigen::Vector2i square = MarkerSquare(board, 45);
  const double cell = board.marker_length / 7;
  for (int r = 0; r < 7; ++r) {
    for (int c = 0; c < 7; ++c) {
      const Eigen::Vector2d centre(square.x() * board.square_length + inset + (c + 0.5) * cell,
                                   square.y() * board.square_length + inset + (r + 0.5) * cell);
      EXPECT_EQ(pattern.ReflectanceAt(centre), cells.at<uint8_t>(r, c) > 127 ? 1 : 0) << r << c;
    }
  }
}

TEST(BoardPattern, TextureMappingIsExact) {
  const BoardSpec board;  // 300 x 200 mm plate
  const BoardPattern pattern(board);
  const BoardTexture texture = pattern.RenderTexture(10000, 2);
  EXPECT_EQ(texture.image.cols, 3000);
  EXPECT_EQ(texture.image.rows, 2000);
  EXPECT_EQ(texture.image.type(), CV_8UC1);
  // The outer texture edge is the plate corner; the squares' origin is 10 mm in.
  EXPECT_TRUE(texture.PixelFromBoard({-0.010, -0.010}).isApprox(Eigen::Vector2d(-0.5, -0.5)));
  EXPECT_TRUE(texture.PixelFromBoard({0, 0}).isApprox(Eigen::Vector2d(99.5, 99.5)));
  EXPECT_TRUE(texture.PixelFromBoard({0.290, 0.190}).isApprox(Eigen::Vector2d(2999.5, 1999.5)));
  const Eigen::Vector2d p(0.1234, 0.0567);
  EXPECT_TRUE(texture.BoardFromPixel(texture.PixelFromBoard(p)).isApprox(p));
  // Pixels well inside cells have the cell's value; a pixel straddling a square edge is grey.
  auto at = [&](double x, double y) {
    const Eigen::Vector2d px = texture.PixelFromBoard({x, y});
    return static_cast<int>(texture.image.at<uint8_t>(static_cast<int>(std::lround(px.y())),
                                                      static_cast<int>(std::lround(px.x()))));
  };
  EXPECT_EQ(at(0.010, 0.010), 0);
  EXPECT_EQ(at(0.0210, 0.010), 255);
  EXPECT_EQ(at(-0.005, 0.100), 255);
  // The square edge x = 20 mm falls on a pixel boundary (pixel 299 covers [19.9, 20.0] mm).
  const Eigen::Vector2d edge = texture.PixelFromBoard({0.020, 0.010});
  EXPECT_NEAR(edge.x(), 299.5, 1e-9);
  // At 1 px per 0.15 mm the edge x = 40 mm (white inset of square 1 | black square 2) falls
  // inside pixel 333, which covers [39.95, 40.10] mm: a third white, so an area average of ~85.
  const BoardTexture coarse = pattern.RenderTexture(1.0 / 0.00015, 8);
  const Eigen::Vector2d px = coarse.PixelFromBoard({0.040, 0.010});
  ASSERT_EQ(std::lround(px.x()), 333);
  const int value = coarse.image.at<uint8_t>(static_cast<int>(std::lround(px.y())), 333);
  EXPECT_NEAR(value, 255.0 / 3.0, 255.0 / 8 + 1);
}

// RenderTexture classifies samples per axis; every texel must be what sampling ReflectanceAt at
// each of its n x n sample positions gives (beyond the plate counted white), exactly.
TEST(BoardPattern, TextureIsTheAverageOfReflectanceSamples) {
  BoardSpec odd;  // odd square counts, another dictionary, a texture rounded past the plate
  odd.squares_x = 7;
  odd.squares_y = 5;
  odd.square_length = 0.0333;
  odd.marker_length = 0.025;
  odd.dictionary = "DICT_4X4_50";
  odd.first_marker_id = 3;
  odd.margin = 0.0071;
  for (const auto& [board, pixels_per_metre, n] :
       {std::tuple{BoardSpec(), 1500.0, 2}, std::tuple{odd, 1234.5, 3},
        std::tuple{odd, 700.0, 1}}) {
    const BoardPattern pattern(board);
    const BoardTexture texture = pattern.RenderTexture(pixels_per_metre, n);
    int mismatches = 0, grey = 0;
    for (int r = 0; r < texture.image.rows; ++r) {
      for (int c = 0; c < texture.image.cols; ++c) {
        double sum = 0;
        for (int a = 0; a < n; ++a) {
          for (int b = 0; b < n; ++b) {
            const double value = pattern.ReflectanceAt(texture.BoardFromPixel(
                Eigen::Vector2d(c - 0.5 + (b + 0.5) / n, r - 0.5 + (a + 0.5) / n)));
            sum += value < 0 ? 1.0 : value;
          }
        }
        const int expected = static_cast<int>(std::lround(255.0 * sum / (n * n)));
        mismatches += texture.image.at<uint8_t>(r, c) != expected;
        grey += expected != 0 && expected != 255;
      }
    }
    EXPECT_EQ(mismatches, 0) << pixels_per_metre << " px/m, " << n << " x " << n;
    if (n > 1) {
      EXPECT_GT(grey, 100);  // the comparison covered edges, not only flat cells
    }
  }
}

}  // namespace
}  // namespace rgbdcal
