#include "rgbdcal/target/board_print.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>

#include "rgbdcal/target/board_pattern.h"

namespace rgbdcal {
namespace {

// A length in mm for the SVG: 0.1 um steps, no trailing zeros.
std::string Mm(double value_mm) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.4f", value_mm);
  std::string out(text);
  out.erase(out.find_last_not_of('0') + 1);
  if (out.back() == '.') out.pop_back();
  return out == "-0" ? "0" : out;
}

// CRC-32 of PNG chunks (ISO 3309, as PNG's specification gives it).
uint32_t Crc32(const uint8_t* data, size_t size) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t n = 0; n < 256; ++n) {
      uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

void PutBigEndian(uint32_t value, std::vector<uint8_t>* out) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<uint8_t>(value >> shift));
}

}  // namespace

std::vector<PrintRect> BoardBlackRects(const BoardSpec& board) {
  const BoardPattern pattern(board);
  const double square_mm = 1e3 * board.square_length;
  const double margin_mm = 1e3 * board.margin;
  const double marker_mm = 1e3 * board.marker_length;
  const int cells = pattern.marker_cells();
  const double cell_mm = marker_mm / cells;
  std::vector<PrintRect> rects;
  for (int iy = 0; iy < board.squares_y; ++iy) {
    for (int ix = 0; ix < board.squares_x; ++ix) {
      const double x_mm = margin_mm + ix * square_mm;
      const double y_mm = margin_mm + iy * square_mm;
      const std::optional<int> marker = MarkerInSquare(board, ix, iy);
      if (!marker) {
        rects.push_back({x_mm, y_mm, square_mm, square_mm});
        continue;
      }
      // The marker sits centred in its white square.
      const double inset_mm = (square_mm - marker_mm) / 2;
      for (int row = 0; row < cells; ++row) {
        for (int col = 0; col < cells;) {
          if (pattern.MarkerCellWhite(*marker, row, col)) {
            ++col;
            continue;
          }
          const int start = col;
          while (col < cells && !pattern.MarkerCellWhite(*marker, row, col)) ++col;
          rects.push_back({x_mm + inset_mm + start * cell_mm, y_mm + inset_mm + row * cell_mm,
                           (col - start) * cell_mm, cell_mm});
        }
      }
    }
  }
  return rects;
}

std::string BoardSvg(const BoardSpec& board) {
  const double width_mm = 1e3 * board.plate_width();
  const double height_mm = 1e3 * board.plate_height();
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << Mm(width_mm)
      << "mm\" height=\"" << Mm(height_mm) << "mm\" viewBox=\"0 0 " << Mm(width_mm) << " "
      << Mm(height_mm) << "\" shape-rendering=\"crispEdges\">\n"
      << "<title>" << board.name << ": " << board.squares_x << " x " << board.squares_y
      << " squares of " << Mm(1e3 * board.square_length) << " mm, " << Mm(1e3 * board.marker_length)
      << " mm markers, " << board.dictionary << " ids " << board.first_marker_id << "-"
      << board.EndMarkerId() - 1 << "; print at 100 %</title>\n"
      << "<rect x=\"0\" y=\"0\" width=\"" << Mm(width_mm) << "\" height=\"" << Mm(height_mm)
      << "\" fill=\"#ffffff\"/>\n<g fill=\"#000000\">\n";
  for (const PrintRect& r : BoardBlackRects(board)) {
    out << "<rect x=\"" << Mm(r.x_mm) << "\" y=\"" << Mm(r.y_mm) << "\" width=\"" << Mm(r.width_mm)
        << "\" height=\"" << Mm(r.height_mm) << "\"/>\n";
  }
  out << "</g>\n</svg>\n";
  return out.str();
}

uint32_t PngPixelsPerMetre(double dots_per_inch) {
  if (!(dots_per_inch >= 1 && dots_per_inch <= 2400)) {
    throw std::invalid_argument("resolution must be 1-2400 dpi, not " +
                                std::to_string(dots_per_inch));
  }
  return static_cast<uint32_t>(std::lround(dots_per_inch / 0.0254));
}

BoardPngImage BoardPng(const BoardSpec& board, double dots_per_inch) {
  const uint32_t pixels_per_metre = PngPixelsPerMetre(dots_per_inch);
  // One sample at each pixel's centre: black or white, no grey edges for a printer to dither.
  const BoardTexture texture = BoardPattern(board).RenderTexture(pixels_per_metre, 1);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", texture.image, png) || png.size() < 33 ||
      std::string(png.begin() + 12, png.begin() + 16) != "IHDR") {
    throw std::runtime_error("BoardPng: OpenCV's PNG encoder gave no IHDR chunk");
  }
  // pHYs right after IHDR (8 signature bytes + 25 of IHDR): x and y pixels per unit, unit metre.
  std::vector<uint8_t> chunk;
  PutBigEndian(9, &chunk);
  for (const char c : std::string("pHYs")) chunk.push_back(static_cast<uint8_t>(c));
  PutBigEndian(pixels_per_metre, &chunk);
  PutBigEndian(pixels_per_metre, &chunk);
  chunk.push_back(1);
  PutBigEndian(Crc32(chunk.data() + 4, chunk.size() - 4), &chunk);
  png.insert(png.begin() + 33, chunk.begin(), chunk.end());
  return {std::move(png), texture.image.cols, texture.image.rows, pixels_per_metre};
}

}  // namespace rgbdcal
