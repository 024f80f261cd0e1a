// ABB robot pose files: one RAPID robtarget per file (paper §2.7, DESIGN.md dataset layout).
//
//   [[x, y, z], [q1, q2, q3, q4], [cf1, cf4, cf6, cfx], [eax_a, ..., eax_f]]
//
// x, y, z: the TCP position in the robot base frame, millimetres. q1..q4: the TCP orientation as a
// unit quaternion in ABB's order (w, x, y, z). Further bracket groups (arm configuration, external
// axes) are ignored. A RAPID declaration around the value (`CONST robtarget p10 := [...];`) is
// accepted.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

struct RobTargetOptions {
  // |q| may differ from 1 by this much (RAPID prints quaternions with few decimals); the quaternion
  // is normalised. A larger deviation is an error: the file is probably not a quaternion in
  // w,x,y,z.
  double max_quaternion_norm_error = 1e-3;
};

// base_from_tcp in metres from the text of a robtarget. `file` names the source in errors, which
// also give the line. Throws InputError for: no robtarget, fewer than 3 / 4 numbers in the first
// two groups, a number that is not finite, a quaternion far from unit norm, unbalanced brackets.
Rigid3d ParseRobTarget(std::string_view text, const std::filesystem::path& file,
                       const RobTargetOptions& options = {});
Rigid3d ReadRobTargetFile(const std::filesystem::path& file, const RobTargetOptions& options = {});

// The robtarget text of base_from_tcp (millimetres with 4 decimals, quaternion with 9, w >= 0),
// configuration [0,0,0,0] and unused external axes 9E+09, as a controller would print it.
std::string FormatRobTarget(const Rigid3d& base_from_tcp);

}  // namespace rgbdcal
