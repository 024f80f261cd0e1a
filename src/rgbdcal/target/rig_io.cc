#include "rgbdcal/target/rig_io.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// Error helper: "<key>: <what> (line N)".
[[noreturn]] void Fail(const std::string& key, const std::string& what, const YAML::Node& node) {
  std::string message = key + ": " + what;
  const YAML::Mark mark = node.Mark();
  if (!mark.is_null()) message += " (line " + std::to_string(mark.line + 1) + ")";
  throw InputError(message);
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

void RejectUnknownKeys(const YAML::Node& map, const std::string& key,
                       const std::set<std::string>& allowed) {
  for (const auto& entry : map) {
    const std::string name = entry.first.as<std::string>();
    if (!allowed.count(name)) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(key.empty() ? name : key + "." + name, "unknown key (expected " + list + ")",
           entry.first);
    }
  }
}

const YAML::Node Required(const YAML::Node& map, const std::string& key, const char* name) {
  const YAML::Node node = map[name];
  if (!node) Fail(key + "." + name, "missing", map);
  return node;
}

int AsInt(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(key, "expected an integer, got " + Describe(node), node);
  try {
    // yaml-cpp accepts "1e3" for double but not for int; a decimal point is a type error here.
    return node.as<int>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected an integer, got " + Describe(node), node);
  }
}

double AsDouble(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(key, "expected a number, got " + Describe(node), node);
  double value = 0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    Fail(key, "expected a number, got " + Describe(node), node);
  }
  if (!std::isfinite(value)) Fail(key, "expected a finite number, got " + Describe(node), node);
  return value;
}

std::string AsString(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) Fail(key, "expected a string, got " + Describe(node), node);
  return node.Scalar();
}

std::vector<double> AsVector(const YAML::Node& node, const std::string& key, size_t size) {
  if (!node.IsSequence() || node.size() != size) {
    Fail(key,
         "expected a list of " + std::to_string(size) + " numbers, got " + Describe(node) +
             (node.IsSequence() ? " of " + std::to_string(node.size()) : ""),
         node);
  }
  std::vector<double> values;
  for (size_t i = 0; i < size; ++i) {
    values.push_back(AsDouble(node[i], key + "[" + std::to_string(i) + "]"));
  }
  return values;
}

Rigid3d ParseRigid(const YAML::Node& node, const std::string& key) {
  if (!node.IsMap())
    Fail(key, "expected {translation: [x, y, z], rotation_xyzw: [x, y, z, w]}", node);
  RejectUnknownKeys(node, key, {"translation", "rotation_xyzw"});
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  if (node["translation"]) {
    const std::vector<double> t = AsVector(node["translation"], key + ".translation", 3);
    translation = Eigen::Vector3d(t[0], t[1], t[2]);
    if (translation.lpNorm<Eigen::Infinity>() > kMaxInputDistanceM) {
      Fail(key + ".translation", "beyond 1 km; translations are in metres", node["translation"]);
    }
  }
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  if (node["rotation_xyzw"]) {
    const std::string qkey = key + ".rotation_xyzw";
    const std::vector<double> q = AsVector(node["rotation_xyzw"], qkey, 4);
    rotation = Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
    const double norm = rotation.norm();
    if (std::abs(norm - 1) > 1e-3) {
      std::ostringstream what;
      what << "not a unit quaternion (norm " << norm << "; order is x, y, z, w)";
      Fail(qkey, what.str(), node["rotation_xyzw"]);
    }
    rotation.normalize();
  }
  return Rigid3d(rotation, translation);
}

BoardSpec ParseBoard(const YAML::Node& node, const std::string& key) {
  if (!node.IsMap()) Fail(key, "expected a board (a mapping), got " + Describe(node), node);
  RejectUnknownKeys(node, key,
                    {"name", "squares_x", "squares_y", "square_length", "marker_length",
                     "dictionary", "first_marker_id", "margin", "rig_from_board"});
  BoardSpec board;
  board.name = AsString(Required(node, key, "name"), key + ".name");
  board.squares_x = AsInt(Required(node, key, "squares_x"), key + ".squares_x");
  board.squares_y = AsInt(Required(node, key, "squares_y"), key + ".squares_y");
  board.square_length = AsDouble(Required(node, key, "square_length"), key + ".square_length");
  board.marker_length = AsDouble(Required(node, key, "marker_length"), key + ".marker_length");
  board.dictionary = AsString(Required(node, key, "dictionary"), key + ".dictionary");
  if (node["first_marker_id"]) {
    board.first_marker_id = AsInt(node["first_marker_id"], key + ".first_marker_id");
  }
  if (node["margin"]) board.margin = AsDouble(node["margin"], key + ".margin");
  if (node["rig_from_board"]) {
    board.rig_from_board = ParseRigid(node["rig_from_board"], key + ".rig_from_board");
  }
  return board;
}

RigSpec ParseRoot(const YAML::Node& root) {
  if (!root.IsMap()) Fail("(top level)", "expected a mapping with 'boards'", root);
  RejectUnknownKeys(root, "", {"boards", "views"});
  RigSpec rig;
  const YAML::Node boards = root["boards"];
  if (!boards) Fail("boards", "missing", root);
  if (!boards.IsSequence() || boards.size() == 0) {
    Fail("boards", "expected a non-empty list of boards, got " + Describe(boards), boards);
  }
  for (size_t i = 0; i < boards.size(); ++i) {
    rig.boards.push_back(ParseBoard(boards[i], "boards[" + std::to_string(i) + "]"));
  }
  if (const YAML::Node views = root["views"]) {
    if (!views.IsMap())
      Fail("views", "expected a mapping camera -> board, got " + Describe(views), views);
    for (const auto& entry : views) {
      const std::string key = "views." + entry.first.Scalar();
      const int view = AsInt(entry.first, key);
      if (rig.views.count(view)) Fail(key, "camera position listed twice", entry.first);
      rig.views[view] = AsString(entry.second, key);
    }
  }
  rig.Check();
  return rig;
}

// Shortest decimal text that reads back to the same double.
std::string Exact(double value) {
  char text[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(text, sizeof(text), "%.*g", precision, value);
    if (std::strtod(text, nullptr) == value) break;
  }
  return text;
}

// A board name as a YAML string: quoted, since names such as "null", "Null" or "-" would
// otherwise read back as something else (RigSpec::Check allows letters, digits, '_', '-', '.').
std::string Quoted(const std::string& name) { return "\"" + name + "\""; }

}  // namespace

RigSpec ParseRigYaml(std::string_view text, const std::filesystem::path& file) {
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    return ParseRoot(root);
  } catch (const InputError& e) {
    throw e.WithFile(file);
  } catch (const YAML::ParserException& e) {
    throw InputError(
        file, "not valid YAML: " + e.msg + " (line " + std::to_string(e.mark.line + 1) + ")");
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("cannot read the rig: ") + e.what());
  }
}

RigSpec ReadRigFile(const std::filesystem::path& file) {
  std::error_code error;
  if (!std::filesystem::exists(file, error)) throw InputError(file, "does not exist");
  if (std::filesystem::is_directory(file, error)) {
    throw InputError(file, "is a folder, expected a rig file (.yaml)");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(file, "cannot be read");
  return ParseRigYaml(text.str(), file);
}

std::string RigToYaml(const RigSpec& rig) {
  std::ostringstream out;
  out << "boards:\n";
  for (const BoardSpec& b : rig.boards) {
    const Eigen::Vector3d& t = b.rig_from_board.translation;
    const Eigen::Quaterniond& q = b.rig_from_board.rotation;
    out << "  - name: " << Quoted(b.name) << "\n"
        << "    squares_x: " << b.squares_x << "\n"
        << "    squares_y: " << b.squares_y << "\n"
        << "    square_length: " << Exact(b.square_length) << "\n"
        << "    marker_length: " << Exact(b.marker_length) << "\n"
        << "    dictionary: " << b.dictionary << "\n"
        << "    first_marker_id: " << b.first_marker_id << "\n"
        << "    margin: " << Exact(b.margin) << "\n"
        << "    rig_from_board: {translation: [" << Exact(t.x()) << ", " << Exact(t.y()) << ", "
        << Exact(t.z()) << "], rotation_xyzw: [" << Exact(q.x()) << ", " << Exact(q.y()) << ", "
        << Exact(q.z()) << ", " << Exact(q.w()) << "]}\n";
  }
  if (!rig.views.empty()) {
    out << "views:\n";
    for (const auto& [view, name] : rig.views) out << "  " << view << ": " << Quoted(name) << "\n";
  }
  return out.str();
}

}  // namespace rgbdcal
