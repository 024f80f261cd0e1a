// Rig files: the YAML form of RigSpec (rig.h), one key per field.
//
//   boards:
//     - name: front
//       squares_x: 14                 # squares along the board's x axis
//       squares_y: 9
//       square_length: 0.020          # metres
//       marker_length: 0.01556        # metres, < square_length
//       dictionary: DICT_5X5_250      # an OpenCV predefined dictionary
//       first_marker_id: 0            # optional, default 0
//       margin: 0.010                 # optional, metres of white plate around the squares
//       rig_from_board: {translation: [0, 0, 0], rotation_xyzw: [0, 0, 0, 1]}  # optional
//   views:                            # optional: camera position -> board name
//     0: front
//
// rig_from_board maps the board frame of board.h (OpenCV 4.6's ChArUco frame: origin at the
// top-left outer corner of the squares, x right, y down, z into the board) into the rig frame;
// translation in metres, quaternion in (x, y, z, w) order, normalised on reading (its norm must be
// within 1e-3 of 1). Unknown keys are errors (they are usually typos), as are missing required
// keys (name, squares_x, squares_y, square_length, marker_length, dictionary) and values of the
// wrong type. A file with a single board is a rig of one board.
//
// Reading these files is target's own configuration and so lives here rather than in io/ (which
// would sit above target); it is the only use of yaml-cpp in target/.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "rgbdcal/target/rig.h"

namespace rgbdcal {

// Reads and checks a rig file. Throws InputError naming `file`, the key (e.g. "boards[1].
// marker_length") and the line for: a missing or unreadable file, invalid YAML, unknown or missing
// keys, wrong types, bad quaternions, and everything RigSpec::Check rejects.
RigSpec ReadRigFile(const std::filesystem::path& file);

// The same from text; `file` only names the source in messages.
RigSpec ParseRigYaml(std::string_view text, const std::filesystem::path& file = {});

// YAML text that ParseRigYaml reads back to an equal rig (numbers printed to round-trip).
std::string RigToYaml(const RigSpec& rig);

}  // namespace rgbdcal
