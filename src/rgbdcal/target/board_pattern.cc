#include "rgbdcal/target/board_pattern.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "rgbdcal/target/aruco_adapter.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {

Eigen::Vector2d BoardTexture::PixelFromBoard(const Eigen::Vector2d& xy_in_board) const {
  return (xy_in_board.array() + margin) * pixels_per_metre - 0.5;
}

Eigen::Vector2d BoardTexture::BoardFromPixel(const Eigen::Vector2d& pixel) const {
  return (pixel.array() + 0.5) / pixels_per_metre - margin;
}

BoardPattern::BoardPattern(const BoardSpec& spec) : spec_(spec) {
  spec_.Check();
  const DictionaryInfo* info = FindDictionary(spec_.dictionary);
  cells_ = info->marker_bits + 2;
  marker_cells_.reserve(spec_.NumMarkers());
  for (int id = spec_.first_marker_id; id < spec_.EndMarkerId(); ++id) {
    marker_cells_.push_back(aruco_adapter::MarkerCells(info->opencv_id, id));
  }
}

double BoardPattern::ReflectanceAt(const Eigen::Vector2d& xy_in_board) const {
  const double x = xy_in_board.x();
  const double y = xy_in_board.y();
  const double s = spec_.square_length;
  if (!(x >= -spec_.margin && y >= -spec_.margin && x < spec_.width() + spec_.margin &&
        y < spec_.height() + spec_.margin)) {
    return -1;
  }
  if (x < 0 || y < 0 || x >= spec_.width() || y >= spec_.height()) return 1;  // margin
  const int ix = std::min(static_cast<int>(x / s), spec_.squares_x - 1);
  const int iy = std::min(static_cast<int>(y / s), spec_.squares_y - 1);
  if ((ix + iy) % 2 == 0) return 0;  // black square
  const double inset = (s - spec_.marker_length) / 2;
  const double mx = (x - ix * s - inset) / spec_.marker_length;
  const double my = (y - iy * s - inset) / spec_.marker_length;
  if (mx < 0 || my < 0 || mx >= 1 || my >= 1) return 1;  // white around the marker
  const int index = (iy * spec_.squares_x + ix) / 2;
  const int cx = std::min(static_cast<int>(mx * cells_), cells_ - 1);
  const int cy = std::min(static_cast<int>(my * cells_), cells_ - 1);
  return marker_cells_[index].at<uint8_t>(cy, cx) > 127 ? 1.0 : 0.0;
}

bool BoardPattern::MarkerCellWhite(int marker_id, int row, int col) const {
  THROW_CHECK(spec_.HasMarker(marker_id)) << marker_id;
  THROW_CHECK(row >= 0 && row < cells_ && col >= 0 && col < cells_) << row << " " << col;
  return marker_cells_[static_cast<size_t>(marker_id - spec_.first_marker_id)].at<uint8_t>(
             row, col) > 127;
}

namespace {

// Where one coordinate of a board point falls, along one axis. ReflectanceAt's tests split by
// axis, so a texture's samples are classified once per column and once per row, not per sample.
struct AxisCell {
  bool beyond = false;  // outside the plate
  bool margin = false;  // on the plate, outside the squares
  int square = 0;       // square index along the axis
  int cell = -1;        // marker cell index along the axis; -1: outside the marker
};

AxisCell ClassifyAxis(double x, double squares_length, int squares, double square_length,
                      double marker_length, double margin, int cells) {
  AxisCell a;
  if (!(x >= -margin && x < squares_length + margin)) {
    a.beyond = true;
    return a;
  }
  if (x < 0 || x >= squares_length) {
    a.margin = true;
    return a;
  }
  a.square = std::min(static_cast<int>(x / square_length), squares - 1);
  const double inset = (square_length - marker_length) / 2;
  const double m = (x - a.square * square_length - inset) / marker_length;
  if (m >= 0 && m < 1) a.cell = std::min(static_cast<int>(m * cells), cells - 1);
  return a;
}

}  // namespace

BoardTexture BoardPattern::RenderTexture(double pixels_per_metre, int supersampling) const {
  THROW_CHECK(pixels_per_metre > 0 && std::isfinite(pixels_per_metre)) << pixels_per_metre;
  THROW_CHECK(supersampling >= 1) << supersampling;
  BoardTexture texture;
  texture.pixels_per_metre = pixels_per_metre;
  texture.margin = spec_.margin;
  const double cols = std::round(spec_.plate_width() * pixels_per_metre);
  const double rows = std::round(spec_.plate_height() * pixels_per_metre);
  if (cols < 1 || rows < 1 || cols * rows > double(1 << 28)) {
    throw std::invalid_argument("RenderTexture: texture of " + std::to_string(cols) + " x " +
                                std::to_string(rows) + " pixels");
  }
  texture.image.create(static_cast<int>(rows), static_cast<int>(cols), CV_8UC1);
  const int n = supersampling;
  const double samples = double(n) * n;
  // Sample k of texel i along an axis sits at i - 0.5 + (k + 0.5) / n.
  auto classify = [&](int texels, bool along_x) {
    std::vector<AxisCell> cells(static_cast<size_t>(texels) * n);
    for (int i = 0; i < texels; ++i) {
      for (int k = 0; k < n; ++k) {
        const double position = i - 0.5 + (k + 0.5) / n;
        const Eigen::Vector2d xy = texture.BoardFromPixel(Eigen::Vector2d(position, position));
        cells[static_cast<size_t>(i) * n + k] =
            along_x ? ClassifyAxis(xy.x(), spec_.width(), spec_.squares_x, spec_.square_length,
                                   spec_.marker_length, spec_.margin, cells_)
                    : ClassifyAxis(xy.y(), spec_.height(), spec_.squares_y, spec_.square_length,
                                   spec_.marker_length, spec_.margin, cells_);
      }
    }
    return cells;
  };
  const std::vector<AxisCell> x_cells = classify(texture.image.cols, true);
  const std::vector<AxisCell> y_cells = classify(texture.image.rows, false);
  // ReflectanceAt from the two axes' cells, samples beyond the plate (a texture rounded up) white.
  auto value = [&](const AxisCell& x, const AxisCell& y) -> double {
    if (x.beyond || y.beyond || x.margin || y.margin) return 1.0;
    if ((x.square + y.square) % 2 == 0) return 0.0;  // black square
    if (x.cell < 0 || y.cell < 0) return 1.0;        // white around the marker
    const int index = (y.square * spec_.squares_x + x.square) / 2;
    return marker_cells_[static_cast<size_t>(index)].at<uint8_t>(y.cell, x.cell) > 127 ? 1.0 : 0.0;
  };
  for (int r = 0; r < texture.image.rows; ++r) {
    uint8_t* row = texture.image.ptr<uint8_t>(r);
    for (int c = 0; c < texture.image.cols; ++c) {
      double sum = 0;
      for (int a = 0; a < n; ++a) {
        const AxisCell& y = y_cells[static_cast<size_t>(r) * n + a];
        for (int b = 0; b < n; ++b) sum += value(x_cells[static_cast<size_t>(c) * n + b], y);
      }
      row[c] = static_cast<uint8_t>(std::lround(255.0 * sum / samples));
    }
  }
  return texture;
}

}  // namespace rgbdcal
