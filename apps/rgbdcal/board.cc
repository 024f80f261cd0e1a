// rgbdcal board: a rig's boards as print-ready artwork at true size, exactly the boards the
// detector and the simulator assume.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "rgbdcal/target/board_print.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Two boards print alike when everything but their name and place in the rig agrees.
bool SameArtwork(const BoardSpec& a, const BoardSpec& b) {
  return a.squares_x == b.squares_x && a.squares_y == b.squares_y &&
         a.square_length == b.square_length && a.marker_length == b.marker_length &&
         a.dictionary == b.dictionary && a.first_marker_id == b.first_marker_id &&
         a.margin == b.margin;
}

// Millimetres to 0.1 um, so that 0.3 m reads 300, not 300.00000000000006.
double RoundedMm(double metres) { return std::round(1e7 * metres) / 1e4; }

std::string Millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", 1e3 * metres);
  return text;
}

}  // namespace

CommandAction SetupBoard(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string rig, out;
    std::vector<std::string> boards;
    double dpi = 300;
    bool json = false;
  };
  auto state = std::make_shared<State>();
  app.add_option("RIG", state->rig,
                 "Rig file (YAML; data/rigs/ has the paper's rigs), or a dataset's rgbdcal.yaml "
                 "or folder")
      ->required();
  app.add_option("-o,--out", state->out,
                 "Folder to write <board>.svg and <board>.png into (created if needed)")
      ->required();
  app.add_option("--board", state->boards, "Only these boards, by name (repeatable)");
  app.add_option("--dpi", state->dpi, "Resolution of the PNG, dots per inch (default 300)")
      ->check(CLI::Range(50.0, 1200.0));
  app.add_flag("--json", state->json, "Print one JSON object on stdout");
  return [state, &globals] {
    const RigSpec rig = ReadRigArgument(state->rig);
    std::set<std::string> wanted(state->boards.begin(), state->boards.end());
    for (const std::string& name : wanted) {
      bool found = false;
      std::string names;
      for (const BoardSpec& board : rig.boards) {
        found |= board.name == name;
        names += (names.empty() ? "" : ", ") + board.name;
      }
      if (!found) {
        throw InputError(state->rig, "has no board '" + name + "' (its boards: " + names + ")");
      }
    }
    const fs::path out_dir(state->out);
    OutputDirectory out(out_dir);  // an unwritable folder fails before any work

    // Everything is rendered before the first file is written, so a bad board writes nothing.
    struct Artwork {
      const BoardSpec* board;
      std::string svg;
      BoardPngImage png;
      const BoardSpec* same_as = nullptr;
    };
    std::vector<Artwork> artworks;
    for (const BoardSpec& board : rig.boards) {
      if (!wanted.empty() && !wanted.count(board.name)) continue;
      Artwork artwork{&board, BoardSvg(board), {}};
      try {
        artwork.png = BoardPng(board, state->dpi);
      } catch (const std::invalid_argument& e) {
        throw InputError(state->rig, "board '" + board.name + "' at " + std::to_string(state->dpi) +
                                         " dpi: " + e.what() + "; choose a lower --dpi");
      }
      for (const Artwork& earlier : artworks) {
        if (SameArtwork(*earlier.board, board)) {
          artwork.same_as = earlier.board;
          break;
        }
      }
      artworks.push_back(std::move(artwork));
    }
    json written = json::array();
    for (const Artwork& artwork : artworks) {
      const BoardSpec& board = *artwork.board;
      const fs::path svg = out_dir / (board.name + ".svg");
      const fs::path png = out_dir / (board.name + ".png");
      WriteFileAtomically(svg, artwork.svg);
      WriteFileAtomically(png,
                          std::string_view(reinterpret_cast<const char*>(artwork.png.bytes.data()),
                                           artwork.png.bytes.size()));
      const double width_m = board.plate_width();
      const double height_m = board.plate_height();
      const int width_px = artwork.png.width_px;
      const int height_px = artwork.png.height_px;
      written.push_back({{"board", board.name},
                         {"svg", svg.string()},
                         {"png", png.string()},
                         {"plate_mm", {RoundedMm(width_m), RoundedMm(height_m)}},
                         {"png_px", {width_px, height_px}},
                         {"png_dpi", state->dpi},
                         {"squares", {board.squares_x, board.squares_y}},
                         {"square_mm", RoundedMm(board.square_length)},
                         {"marker_mm", RoundedMm(board.marker_length)},
                         {"dictionary", board.dictionary},
                         {"marker_ids", {board.first_marker_id, board.EndMarkerId() - 1}},
                         {"same_artwork_as", artwork.same_as ? artwork.same_as->name : ""}});
      if (state->json) continue;
      std::cout << board.name << ": plate " << Millimetres(width_m) << " x "
                << Millimetres(height_m) << " mm, " << board.squares_x << " x " << board.squares_y
                << " squares of " << Millimetres(board.square_length) << " mm, markers "
                << Millimetres(board.marker_length) << " mm, " << board.dictionary << " ids "
                << board.first_marker_id << "-" << board.EndMarkerId() - 1;
      if (artwork.same_as) std::cout << " (the same artwork as " << artwork.same_as->name << ")";
      std::cout << "\n  " << svg.string() << " (vector, true size)\n  " << png.string() << " ("
                << state->dpi << " dpi, " << width_px << " x " << height_px << " px)\n";
    }
    out.Keep();
    if (state->json) {
      std::cout << json{{"rig", state->rig}, {"boards", written}}.dump(2) << "\n";
    } else if (!globals.quiet && !artworks.empty()) {
      const BoardSpec& first = *artworks.front().board;
      std::cout << "Print at 100 % (no \"fit to page\") and measure: the " << first.squares_x
                << " squares across " << first.name << " should span " << Millimetres(first.width())
                << " mm. A print 1 % off in scale puts every camera the detector places 1 % off "
                   "in distance; give the rig file the square and marker sizes you measure.\n";
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
