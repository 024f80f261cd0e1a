// Print-ready artwork of a board, at true size (beyond the paper: whoever builds a rig needs its
// boards printed exactly as the detector and the simulator assume them, as Kalibr, multical and
// MC-Calib provide for their targets).
//
// The artwork is the whole plate: the squares and the white margin around them (board.h). Artwork
// coordinates are millimetres from the plate's top-left corner, x to the right and y down, so a
// board-frame point (x, y) in metres is at (1000 (x + margin), 1000 (y + margin)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rgbdcal/target/board.h"

namespace rgbdcal {

// A black rectangle of the artwork, mm. It covers [x, x + width) x [y, y + height).
struct PrintRect {
  double x_mm = 0, y_mm = 0, width_mm = 0, height_mm = 0;
};

// The plate's black areas: the black squares, then each marker's black cells merged into runs
// along its rows. Together they are exactly BoardPattern::ReflectanceAt's black set.
// Precondition: board.Check() passes.
std::vector<PrintRect> BoardBlackRects(const BoardSpec& board);

// The plate as an SVG 1.1 document whose width and height are its size in millimetres (the viewBox
// is in millimetres too), so that printing at 100 % gives the true size: a white plate and the
// black rectangles, as vectors, exact to 0.1 um.
std::string BoardSvg(const BoardSpec& board);

// The plate as an 8-bit grey PNG of `dots_per_inch` (1-2400), one sample per pixel at its centre
// (crisp edges, each within half a pixel), with the resolution in its pHYs chunk so that viewers
// and printers know the true size. Throws std::invalid_argument for a resolution out of range or
// an image over 2^28 pixels.
struct BoardPngImage {
  std::vector<uint8_t> bytes;  // the PNG file
  int width_px = 0, height_px = 0;
  uint32_t pixels_per_metre = 0;  // as pHYs states it
};
BoardPngImage BoardPng(const BoardSpec& board, double dots_per_inch);

// The pixels per metre BoardPng uses (and writes into pHYs) for `dots_per_inch`: rounded to an
// integer, as PNG stores it.
uint32_t PngPixelsPerMetre(double dots_per_inch);

}  // namespace rgbdcal
