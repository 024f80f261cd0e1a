#include "rgbdcal/io/robtarget.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

class Parser {
 public:
  Parser(std::string_view text, const std::filesystem::path& file) : text_(text), file_(file) {}

  [[noreturn]] void Fail(size_t at, const std::string& reason) const {
    // Text that ends too early is reported on its last line with content, not after it.
    std::string what = reason;
    if (at >= text_.size()) {
      at = text_.find_last_not_of(" \t\r\n");
      at = at == std::string_view::npos ? 0 : at;
      what = "ends early: " + reason;
    }
    size_t line = 1;
    for (size_t i = 0; i < at && i < text_.size(); ++i) line += text_[i] == '\n';
    throw InputError(file_, "line " + std::to_string(line) + ": " + what);
  }

  // Reads the outer group and returns the numbers of each of its first `groups` inner groups; or,
  // when the outer group holds numbers (`[x, y, z, r...]`), those numbers as one group.
  std::vector<std::vector<double>> Groups(size_t groups) {
    const size_t open = text_.find('[');
    if (open == std::string_view::npos)
      Fail(0, "no robtarget ('[[x,y,z],[q1,q2,q3,q4],...]') found");
    pos_ = open + 1;
    SkipSpace();
    if (Peek() != '[') {
      return {Numbers()};  // what follows is ignored, as after a robtarget's groups
    }
    std::vector<std::vector<double>> result;
    while (result.size() < groups) {
      SkipSpace();
      if (Peek() != '[') {
        Fail(pos_, "expected '[' to open group " + std::to_string(result.size() + 1) +
                       " (position [x,y,z] in mm, then quaternion [q1,q2,q3,q4] as w,x,y,z)");
      }
      ++pos_;
      result.push_back(Numbers());
      SkipSpace();
      if (result.size() < groups) {
        if (Peek() != ',') Fail(pos_, "expected ',' after group " + std::to_string(result.size()));
        ++pos_;
      }
    }
    // The rest (configuration, external axes) is ignored, but the brackets must balance.
    int depth = 1;
    for (; pos_ < text_.size() && depth > 0; ++pos_) {
      depth += text_[pos_] == '[';
      depth -= text_[pos_] == ']';
    }
    if (depth != 0) Fail(pos_, "unbalanced brackets: the robtarget is cut off");
    return result;
  }

 private:
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }

  std::vector<double> Numbers() {
    std::vector<double> numbers;
    while (true) {
      SkipSpace();
      if (Peek() == ']') {
        ++pos_;
        return numbers;
      }
      if (!numbers.empty()) {
        if (Peek() != ',') Fail(pos_, "expected ',' or ']' between numbers");
        ++pos_;
        SkipSpace();
      }
      const size_t start = pos_;
      while (pos_ < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '.' ||
              text_[pos_] == '-' || text_[pos_] == '+')) {
        ++pos_;
      }
      const std::string token(text_.substr(start, pos_ - start));
      if (token.empty()) Fail(start, "expected a number");
      char* end = nullptr;
      errno = 0;
      const double value = std::strtod(token.c_str(), &end);
      if (end != token.c_str() + token.size()) Fail(start, "'" + token + "' is not a number");
      if (!std::isfinite(value)) Fail(start, "'" + token + "' is not a finite number");
      numbers.push_back(value);
    }
  }

  std::string_view text_;
  const std::filesystem::path& file_;
  size_t pos_ = 0;
};

}  // namespace

bool RobTargetOptions::Check() const {
  return max_quaternion_norm_error >= 0 && (position_unit_m == 1e-3 || position_unit_m == 1);
}

std::optional<double> ParsePositionUnit(const std::string& name) {
  if (name == "mm") return 1e-3;
  if (name == "m") return 1.0;
  return std::nullopt;
}

std::optional<RobotRotation> ParseRobotRotation(const std::string& name) {
  for (RobotRotation r : {RobotRotation::kQuaternionWxyz, RobotRotation::kQuaternionXyzw,
                          RobotRotation::kRotationVector}) {
    if (name == RobotRotationName(r)) return r;
  }
  return std::nullopt;
}

const char* RobotRotationName(RobotRotation rotation) {
  switch (rotation) {
    case RobotRotation::kQuaternionWxyz:
      return "quaternion_wxyz";
    case RobotRotation::kQuaternionXyzw:
      return "quaternion_xyzw";
    case RobotRotation::kRotationVector:
      return "rotation_vector";
  }
  return "?";
}

Rigid3d ParseRobTarget(std::string_view text, const std::filesystem::path& file,
                       const RobTargetOptions& options) {
  THROW_CHECK(options.Check());
  Parser parser(text, file);
  const bool metres = options.position_unit_m == 1;
  const char* unit = metres ? "m" : "mm";
  const size_t rotation_size = options.rotation == RobotRotation::kRotationVector ? 3 : 4;
  const char* rotation_form = options.rotation == RobotRotation::kQuaternionWxyz ? "w,x,y,z"
                              : options.rotation == RobotRotation::kQuaternionXyzw
                                  ? "x,y,z,w"
                                  : "rx,ry,rz (rad)";
  std::vector<std::vector<double>> groups = parser.Groups(2);
  if (groups.size() == 1) {
    // Flat: [x, y, z, r...].
    const std::vector<double> all = std::move(groups[0]);
    if (all.size() != 3 + rotation_size) {
      parser.Fail(0, "a flat pose must have " + std::to_string(3 + rotation_size) +
                         " numbers [x,y,z," + rotation_form + "], found " +
                         std::to_string(all.size()));
    }
    groups = {std::vector<double>(all.begin(), all.begin() + 3),
              std::vector<double>(all.begin() + 3, all.end())};
  }
  const std::vector<double>& position = groups[0];
  const std::vector<double>& r = groups[1];
  if (position.size() != 3) {
    parser.Fail(0, std::string("position must have 3 numbers [x,y,z] (") + unit + "), found " +
                       std::to_string(position.size()));
  }
  if (r.size() != rotation_size) {
    parser.Fail(0, "orientation must have " + std::to_string(rotation_size) + " numbers (" +
                       rotation_form + "), found " + std::to_string(r.size()));
  }
  for (double x : position) {
    if (std::abs(x) * options.position_unit_m > kMaxInputDistanceM) {
      char reason[120];
      std::snprintf(reason, sizeof(reason),
                    "position %g %s is beyond 1 km of the robot base (positions are %s)", x, unit,
                    metres ? "metres" : "millimetres");
      parser.Fail(0, reason);
    }
  }
  const Eigen::Vector3d translation_m =
      Eigen::Vector3d(position[0], position[1], position[2]) * options.position_unit_m;
  if (options.rotation == RobotRotation::kRotationVector) {
    const Eigen::Vector3d rotation_vector(r[0], r[1], r[2]);
    const double angle = rotation_vector.norm();
    if (angle > 2 * kPi + 1e-6) {
      char reason[160];
      std::snprintf(reason, sizeof(reason),
                    "rotation vector [%g,%g,%g] turns %g rad, more than a full turn (radians "
                    "expected, not degrees)",
                    r[0], r[1], r[2], angle);
      parser.Fail(0, reason);
    }
    return Rigid3d(QuaternionFromRotationVector(rotation_vector), translation_m);
  }
  const double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  if (std::abs(norm - 1.0) > options.max_quaternion_norm_error) {
    char reason[160];
    std::snprintf(reason, sizeof(reason), "quaternion [%g,%g,%g,%g] has norm %.6f, not 1 (%s%s)",
                  r[0], r[1], r[2], r[3], norm,
                  options.rotation == RobotRotation::kQuaternionWxyz ? "ABB order is " : "order ",
                  rotation_form);
    parser.Fail(0, reason);
  }
  return options.rotation == RobotRotation::kQuaternionWxyz
             ? Rigid3d::FromQuaternionWxyz(r[0], r[1], r[2], r[3], translation_m)
             : Rigid3d::FromQuaternionXyzw(r[0], r[1], r[2], r[3], translation_m);
}

Rigid3d ReadRobTargetFile(const std::filesystem::path& file, const RobTargetOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw InputError(file, "is a folder, expected a robot pose file");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot open robot pose file");
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(file, "cannot read robot pose file");
  return ParseRobTarget(text.str(), file, options);
}

std::string FormatRobTarget(const Rigid3d& base_from_tcp) {
  Eigen::Quaterniond q = base_from_tcp.rotation.normalized();
  if (q.w() < 0) q.coeffs() *= -1;
  const Eigen::Vector3d t_mm = base_from_tcp.translation * 1e3;
  // %.4f of a large position prints every integer digit (over 300 for 1e300 mm): sized to fit,
  // not cut off.
  const char* format =
      "[[%.4f,%.4f,%.4f],[%.9f,%.9f,%.9f,%.9f],[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]\n";
  const int length =
      std::snprintf(nullptr, 0, format, t_mm.x(), t_mm.y(), t_mm.z(), q.w(), q.x(), q.y(), q.z());
  THROW_CHECK(length > 0);
  std::string text(static_cast<size_t>(length) + 1, '\0');
  std::snprintf(text.data(), text.size(), format, t_mm.x(), t_mm.y(), t_mm.z(), q.w(), q.x(), q.y(),
                q.z());
  text.resize(static_cast<size_t>(length));
  return text;
}

}  // namespace rgbdcal
