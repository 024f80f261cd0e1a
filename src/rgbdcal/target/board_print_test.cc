#include "rgbdcal/target/board_print.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <regex>
#include <set>
#include <string>

#include "rgbdcal/target/board_pattern.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {
namespace {

// The paper's board, and a small one of another dictionary whose ids do not start at 0.
std::vector<BoardSpec> Boards() {
  BoardSpec small;
  small.name = "small";
  small.squares_x = 5;
  small.squares_y = 7;
  small.square_length = 0.030;
  small.marker_length = 0.022;
  small.dictionary = "DICT_4X4_50";
  small.first_marker_id = 10;
  small.margin = 0.004;
  return {BoardSpec(), small};
}

bool InRects(const std::vector<PrintRect>& rects, double x_mm, double y_mm) {
  for (const PrintRect& r : rects) {
    if (x_mm >= r.x_mm && x_mm < r.x_mm + r.width_mm && y_mm >= r.y_mm &&
        y_mm < r.y_mm + r.height_mm) {
      return true;
    }
  }
  return false;
}

// The rectangles of an SVG that BoardSvg wrote, read back from its text.
std::vector<PrintRect> SvgBlackRects(const std::string& svg) {
  const std::string black = svg.substr(svg.find("<g fill=\"#000000\">"));
  static const std::regex rect(
      R"re(<rect x="([-0-9.]+)" y="([-0-9.]+)" width="([0-9.]+)" height="([0-9.]+)"/>)re");
  std::vector<PrintRect> rects;
  for (auto it = std::sregex_iterator(black.begin(), black.end(), rect);
       it != std::sregex_iterator(); ++it) {
    rects.push_back(
        {std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])});
  }
  return rects;
}

TEST(BoardPrint, BlackRectsAreExactlyThePatternsBlack) {
  for (const BoardSpec& board : Boards()) {
    const BoardPattern pattern(board);
    const std::vector<PrintRect> rects = BoardBlackRects(board);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> x(-board.margin, board.width() + board.margin);
    std::uniform_real_distribution<double> y(-board.margin, board.height() + board.margin);
    int black = 0;
    for (int i = 0; i < 20000; ++i) {
      const Eigen::Vector2d p(x(rng), y(rng));
      const bool is_black = pattern.ReflectanceAt(p) == 0;
      black += is_black;
      ASSERT_EQ(InRects(rects, 1e3 * (p.x() + board.margin), 1e3 * (p.y() + board.margin)),
                is_black)
          << board.name << " at (" << p.x() << ", " << p.y() << ") m";
    }
    // Half the squares are black, and the markers add their border and bits: a real test.
    EXPECT_GT(black, 20000 * 0.45) << board.name;
  }
}

TEST(BoardPrint, SvgHasTheTrueSizeAndTheSameRects) {
  for (const BoardSpec& board : Boards()) {
    const std::string svg = BoardSvg(board);
    const double width_mm = 1e3 * (board.width() + 2 * board.margin);
    const double height_mm = 1e3 * (board.height() + 2 * board.margin);
    std::smatch size;
    ASSERT_TRUE(std::regex_search(
        svg, size,
        std::regex(
            R"re(width="([0-9.]+)mm" height="([0-9.]+)mm" viewBox="0 0 ([0-9.]+) ([0-9.]+)")re")))
        << svg.substr(0, 300);
    EXPECT_NEAR(std::stod(size[1]), width_mm, 1e-4);
    EXPECT_NEAR(std::stod(size[2]), height_mm, 1e-4);
    EXPECT_NEAR(std::stod(size[3]), width_mm, 1e-4);
    EXPECT_NEAR(std::stod(size[4]), height_mm, 1e-4);
    const std::vector<PrintRect> expected = BoardBlackRects(board);
    const std::vector<PrintRect> read = SvgBlackRects(svg);
    ASSERT_EQ(read.size(), expected.size()) << board.name;
    for (size_t i = 0; i < read.size(); ++i) {
      EXPECT_NEAR(read[i].x_mm, expected[i].x_mm, 1e-4);
      EXPECT_NEAR(read[i].y_mm, expected[i].y_mm, 1e-4);
      EXPECT_NEAR(read[i].width_mm, expected[i].width_mm, 1e-4);
      EXPECT_NEAR(read[i].height_mm, expected[i].height_mm, 1e-4);
    }
  }
  EXPECT_NE(BoardSvg(BoardSpec()).find("DICT_5X5_250 ids 0-62"), std::string::npos);
}

// CRC-32 as PNG's specification defines it, bit by bit (the code under test uses a table).
uint32_t Crc32BitByBit(const uint8_t* data, size_t size) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

uint32_t BigEndian(const std::vector<uint8_t>& bytes, size_t at) {
  return (uint32_t{bytes[at]} << 24) | (uint32_t{bytes[at + 1]} << 16) |
         (uint32_t{bytes[at + 2]} << 8) | bytes[at + 3];
}

TEST(BoardPrint, PngStatesItsResolutionAndDetectsAsTheBoard) {
  // At 254 dpi (10 px/mm) both boards' squares and margins are whole pixels, so the chessboard's
  // edges fall on pixel edges; at 200 dpi each edge is within half a pixel of the true one (a
  // corner within 0.71 px).
  for (const auto& [dpi, corner_bound_px] : {std::pair{254.0, 0.1}, std::pair{200.0, 0.75}})
    for (const BoardSpec& board : Boards()) {
      const BoardPngImage written = BoardPng(board, dpi);
      const std::vector<uint8_t>& png = written.bytes;
      const uint32_t ppm = PngPixelsPerMetre(dpi);
      EXPECT_EQ(ppm, dpi == 254.0 ? 10000u : 7874u);
      EXPECT_EQ(written.pixels_per_metre, ppm);
      // Walk the chunks: every CRC holds, and there is one pHYs, in metres, of ppm both ways.
      ASSERT_GT(png.size(), 8u);
      int phys = 0;
      for (size_t at = 8; at + 12 <= png.size();) {
        const uint32_t length = BigEndian(png, at);
        ASSERT_LE(at + 12 + length, png.size());
        const std::string type(png.begin() + at + 4, png.begin() + at + 8);
        if (type == "pHYs") {
          ++phys;
          ASSERT_EQ(length, 9u);
          EXPECT_EQ(BigEndian(png, at + 8), ppm);
          EXPECT_EQ(BigEndian(png, at + 12), ppm);
          EXPECT_EQ(png[at + 16], 1);
        }
        // The CRC covers the type and the data. libpng only warns of a bad one in an ancillary
        // chunk such as pHYs and drops the chunk, so decoding would not show it.
        EXPECT_EQ(BigEndian(png, at + 8 + length), Crc32BitByBit(&png[at + 4], 4 + length)) << type;
        at += 12 + length;
      }
      EXPECT_EQ(phys, 1) << board.name;
      const cv::Mat image = cv::imdecode(png, cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(image.empty()) << board.name << ": libpng rejected the file";
      ASSERT_EQ(image.type(), CV_8UC1);
      EXPECT_EQ(image.cols, std::lround(board.plate_width() * ppm));
      EXPECT_EQ(image.rows, std::lround(board.plate_height() * ppm));
      EXPECT_EQ(written.width_px, image.cols);
      EXPECT_EQ(written.height_px, image.rows);

      // The printed board is the detector's board: every marker, with its id, where it belongs.
      RigSpec rig;
      rig.boards = {board};
      const Detection detection = BoardDetector(rig).Detect(image);
      ASSERT_TRUE(detection.summary.success) << detection.summary.message;
      EXPECT_EQ(detection.summary.boards.at(0).markers_found, board.NumMarkers()) << board.name;
      // Each marker's id in its square (its corners within a quarter of a cell: marker corners are
      // refined less exactly than the chessboard's), and every ChArUco corner where it belongs.
      const double cell_px = board.marker_length / BoardPattern(board).marker_cells() * ppm;
      auto pixel_of = [&](const Eigen::Vector3d& in_board) -> Eigen::Vector2d {
        return (in_board.head<2>().array() + board.margin) * static_cast<double>(ppm) - 0.5;
      };
      std::set<int> ids;
      for (const MarkerDetection& marker : detection.markers) {
        ids.insert(marker.id);
        for (int j = 0; j < 4; ++j) {
          const Eigen::Vector2d expected = pixel_of(MarkerCornersInBoard(board, marker.id)[j]);
          EXPECT_LT((marker.corners[j] - expected).norm(), cell_px / 4)
              << board.name << " marker " << marker.id << " corner " << j;
        }
      }
      EXPECT_EQ(static_cast<int>(detection.charuco_corners.size()), board.NumCharucoCorners());
      double worst_px = 0;
      for (const CharucoCornerDetection& corner : detection.charuco_corners) {
        worst_px = std::max(
            worst_px, (corner.pixel - pixel_of(CharucoCornerInBoard(board, corner.id))).norm());
      }
      EXPECT_LT(worst_px, corner_bound_px) << board.name << " at " << dpi << " dpi";
      EXPECT_EQ(*ids.begin(), board.first_marker_id);
      EXPECT_EQ(*ids.rbegin(), board.EndMarkerId() - 1);
    }
}

TEST(BoardPrint, RejectsResolutionsOutOfRange) {
  EXPECT_THROW(PngPixelsPerMetre(0), std::invalid_argument);
  EXPECT_THROW(PngPixelsPerMetre(std::nan("")), std::invalid_argument);
  EXPECT_THROW(PngPixelsPerMetre(5000), std::invalid_argument);
  EXPECT_THROW(BoardPng(BoardSpec(), -1), std::invalid_argument);
}

}  // namespace
}  // namespace rgbdcal
