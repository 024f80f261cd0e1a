// What a board looks like: the printed pattern as a function of board-frame position, and a
// texture image of it for renderers (the simulator maps it onto the plate).
//
// Frames and units as in board.h (board frame, metres, z = 0 on the printed surface). The plate
// extends `margin` beyond the squares on every side and is white there.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "rgbdcal/target/board.h"

namespace rgbdcal {

// A rendered board: image(r, c) is the plate's reflectance over texture pixel (c, r).
//
// Mapping (pixel-centre convention of sensor/intrinsics.h: texture pixel (c, r) covers
// [c - 0.5, c + 0.5] x [r - 0.5, r + 0.5]), with p = pixels_per_metre and m = margin:
//   c = (x_in_board + m) * p - 0.5,   r = (y_in_board + m) * p - 0.5.
// So the texture's outer edge (-0.5, -0.5) is the plate corner (-m, -m) and its rows grow with the
// board's y (no flip). The image is cols = round((width + 2m) p) by rows = round((height + 2m) p);
// choose p so that these are integers (e.g. 10000 px/m for the paper's 300 x 200 mm plate) and
// the texture ends exactly at the plate edge.
struct BoardTexture {
  cv::Mat image;  // CV_8UC1: 0 black, 255 white; area-averaged (anti-aliased) per pixel
  double pixels_per_metre = 0;
  double margin = 0;  // metres

  // Texture pixel (c, r) of a board-frame point (x, y) in metres.
  Eigen::Vector2d PixelFromBoard(const Eigen::Vector2d& xy_in_board) const;
  // Board-frame point (x, y) in metres of a texture position (c, r).
  Eigen::Vector2d BoardFromPixel(const Eigen::Vector2d& pixel) const;
};

// The printed pattern of one board. Construction reads the marker bit patterns once; queries are
// then cheap and thread-safe.
class BoardPattern {
 public:
  // Precondition: spec.Check() passes.
  explicit BoardPattern(const BoardSpec& spec);

  const BoardSpec& spec() const { return spec_; }

  // Reflectance at a board-frame point (metres): 0 on black (chessboard squares, marker border and
  // black bits), 1 on white (white squares, white bits, the plate margin). Points beyond the plate
  // (more than `margin` outside the squares) return -1. Cell boundaries belong to the cell with
  // the larger coordinate.
  double ReflectanceAt(const Eigen::Vector2d& xy_in_board) const;

  // Renders the plate at `pixels_per_metre` (> 0), averaging `supersampling`^2 point samples
  // (>= 1) per texture pixel. Throws std::invalid_argument for a texture above 2^28 pixels.
  BoardTexture RenderTexture(double pixels_per_metre, int supersampling = 4) const;

  // A marker's pattern: cells per side (the dictionary's bits plus the black border), and whether
  // cell (row, col) of marker `marker_id` is white. Precondition: spec().HasMarker(marker_id),
  // row and col in [0, marker_cells()).
  int marker_cells() const { return cells_; }
  bool MarkerCellWhite(int marker_id, int row, int col) const;

 private:
  BoardSpec spec_;
  int cells_ = 0;                      // marker_bits + 2 (bits plus the black border)
  std::vector<cv::Mat> marker_cells_;  // per marker index (id - first_marker_id)
};

}  // namespace rgbdcal
