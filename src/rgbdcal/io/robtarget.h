// Robot pose files: one TCP pose in the robot base frame per file (paper §2.7, DESIGN.md dataset
// layout). By default an ABB RAPID robtarget:
//
//   [[x, y, z], [q1, q2, q3, q4], [cf1, cf4, cf6, cfx], [eax_a, ..., eax_f]]
//
// x, y, z: the TCP position in the robot base frame, millimetres. q1..q4: the TCP orientation as a
// unit quaternion in ABB's order (w, x, y, z). Further bracket groups (arm configuration, external
// axes) are ignored. A RAPID declaration around the value (`CONST robtarget p10 := [...];`) is
// accepted.
//
// Other controllers write the same pose flat, `[x, y, z, r...]` (a Universal Robots script pose
// `p[x, y, z, rx, ry, rz]` is metres and a rotation vector in radians); RobTargetOptions names the
// position unit and the rotation's form, and a dataset's rgbdcal.yaml sets them under
// `conventions` (io/dataset.h).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

// How the orientation is written: a unit quaternion (ABB's w,x,y,z, or x,y,z,w as ROS and Eigen
// store it), or a rotation vector (axis times angle in radians, as Universal Robots report it).
enum class RobotRotation { kQuaternionWxyz, kQuaternionXyzw, kRotationVector };

struct RobTargetOptions {
  // |q| may differ from 1 by this much (RAPID prints quaternions with few decimals); the quaternion
  // is normalised. A larger deviation is an error: the file is probably not a quaternion in
  // w,x,y,z.
  double max_quaternion_norm_error = 1e-3;
  double position_unit_m = 1e-3;  // millimetres (ABB); 1 for metres (Universal Robots, ROS)
  RobotRotation rotation = RobotRotation::kQuaternionWxyz;
  bool Check() const;
};

// "mm" / "m" and "quaternion_wxyz" / "quaternion_xyzw" / "rotation_vector", as rgbdcal.yaml
// names them; nullopt for anything else.
std::optional<double> ParsePositionUnit(const std::string& name);
std::optional<RobotRotation> ParseRobotRotation(const std::string& name);
const char* RobotRotationName(RobotRotation rotation);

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
