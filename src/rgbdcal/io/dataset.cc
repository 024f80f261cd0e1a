#include "rgbdcal/io/dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/io/rosbag2.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;

namespace {

std::vector<double> Numbers(const YAML::Node& node, size_t count, const fs::path& file,
                            const std::string& key) {
  if (!node.IsSequence() || node.size() != count) {
    throw InputError(file, "'" + key + "' must be a list of " + std::to_string(count) + " numbers");
  }
  std::vector<double> values;
  for (const YAML::Node& item : node) {
    try {
      values.push_back(item.as<double>());
    } catch (const YAML::Exception&) {
      throw InputError(file, "'" + key + "' must hold numbers");
    }
    if (!std::isfinite(values.back())) throw InputError(file, "'" + key + "' must be finite");
  }
  return values;
}

// {translation: [x, y, z], rotation_xyzw: [x, y, z, w]} in metres.
Rigid3d ReadTransform(const YAML::Node& node, const fs::path& file, const std::string& key) {
  if (!node.IsMap() || !node["translation"] || !node["rotation_xyzw"]) {
    throw InputError(file, "'" + key + "' needs translation and rotation_xyzw");
  }
  const std::vector<double> t = Numbers(node["translation"], 3, file, key + ".translation");
  const std::vector<double> q = Numbers(node["rotation_xyzw"], 4, file, key + ".rotation_xyzw");
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1) > 1e-3) {
    throw InputError(file, "'" + key + ".rotation_xyzw' is not a unit quaternion");
  }
  for (double x_m : t) {
    if (std::abs(x_m) > kMaxInputDistanceM) {
      throw InputError(file, "'" + key + ".translation' is beyond 1 km (translations are metres)");
    }
  }
  return Rigid3d::FromQuaternionXyzw(q[0], q[1], q[2], q[3], Eigen::Vector3d(t[0], t[1], t[2]));
}

// A file name's camera or take number; false if it does not fit an int.
bool ParseIndex(const std::string& digits, int* value) {
  const char* end = digits.data() + digits.size();
  const auto parsed = std::from_chars(digits.data(), end, *value);
  return parsed.ec == std::errc() && parsed.ptr == end;
}

// A non-negative integer that fits an int (a JSON double would not convert safely).
int JsonIndex(const nlohmann::json& value, const fs::path& file, const std::string& key) {
  if (!value.is_number_integer() || value.get<int64_t>() < 0 ||
      value.get<int64_t>() > std::numeric_limits<int>::max()) {
    throw InputError(file, "'" + key + "' must be a non-negative integer");
  }
  return static_cast<int>(value.get<int64_t>());
}

// `uncertainty: {robot_accuracy_mm, robot_accuracy_deg, rig_build_mm, rig_build_deg, handeye_mm,
// handeye_deg, color_focal_pct, color_center_px}`: each a sigma above 0 (a zero would make its
// prior a constraint) and at most 100 mm, 10 deg, 10 % or 100 px.
ErrorBudget ParseErrorBudget(const YAML::Node& node, const fs::path& file) {
  static const char* kKeys =
      "robot_accuracy_mm, robot_accuracy_deg, rig_build_mm, rig_build_deg, handeye_mm, "
      "handeye_deg, color_focal_pct, color_center_px";
  if (!node.IsMap()) {
    throw InputError(file, std::string("'uncertainty' must be a mapping (") + kKeys + ")");
  }
  ErrorBudget budget;
  struct Field {
    std::optional<double>* value;
    double factor;  // to the budget's unit
    double limit;   // in the key's unit
    const char* unit;
  };
  const std::map<std::string, Field> fields = {
      {"robot_accuracy_mm", {&budget.robot_accuracy_m, 1e-3, 100, "mm"}},
      {"robot_accuracy_deg", {&budget.robot_accuracy_deg, 1.0, 10, "deg"}},
      {"rig_build_mm", {&budget.rig_build_m, 1e-3, 100, "mm"}},
      {"rig_build_deg", {&budget.rig_build_deg, 1.0, 10, "deg"}},
      {"handeye_mm", {&budget.handeye_m, 1e-3, 100, "mm"}},
      {"handeye_deg", {&budget.handeye_deg, 1.0, 10, "deg"}},
      {"color_focal_pct", {&budget.color_focal, 1e-2, 10, "%"}},
      {"color_center_px", {&budget.color_center_px, 1.0, 100, "px"}}};
  for (const auto& entry : node) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "";
    const auto field = fields.find(key);
    if (field == fields.end()) {
      throw InputError(file, "unknown key 'uncertainty." + key + "' (" + kKeys + ")");
    }
    const Field& f = field->second;
    double value = 0;
    // !(0 < value <= limit) rejects NaN too.
    if (!entry.second.IsScalar() || !YAML::convert<double>::decode(entry.second, value) ||
        !(value > 0 && value <= f.limit)) {
      char limit[48];
      std::snprintf(limit, sizeof(limit), "%g (%s)", f.limit, f.unit);
      throw InputError(file,
                       "'uncertainty." + key + "' must be a number above 0 and at most " + limit);
    }
    *f.value = value * f.factor;
  }
  return budget;
}

// A hand-eye result's own standard deviations (its refined solution's, largest axis), for the
// budget keys `uncertainty:` leaves out; a result without usable ones leaves them unset.
void HandEyeSigmasFromResult(const YAML::Node& hand_eye, ErrorBudget* budget) {
  try {
    const YAML::Node refined = hand_eye["result"]["methods"]["refined"];
    if (!refined || !refined["translation_std_mm"] || !refined["rotation_std_deg"]) return;
    double translation_mm = 0, rotation_deg = 0;
    for (const YAML::Node& v : refined["translation_std_mm"]) {
      translation_mm = std::max(translation_mm, v.as<double>());
    }
    for (const YAML::Node& v : refined["rotation_std_deg"]) {
      rotation_deg = std::max(rotation_deg, v.as<double>());
    }
    if (!(translation_mm > 0 && rotation_deg > 0)) return;
    if (!budget->handeye_m) budget->handeye_m = 1e-3 * translation_mm;
    if (!budget->handeye_deg) budget->handeye_deg = rotation_deg;
  } catch (const YAML::Exception&) {
    // Without usable deviations the defaults stay.
  }
}

// The standard deviations of the colour intrinsics a hand-eye result estimated (its
// result.methods.refined.color_intrinsics_std_px and color_distortion_std), when it states them.
void EstimatedIntrinsicsSigmas(const YAML::Node& hand_eye, DatasetConfig* config) {
  try {
    const YAML::Node refined = hand_eye["result"]["methods"]["refined"];
    if (!refined) return;
    // (Anything but a positive number is no deviation.)
    const auto sigma = [](const YAML::Node& node) {
      const double value = node.as<double>(0.0);
      return std::isfinite(value) && value > 0 ? value : 0.0;
    };
    if (const YAML::Node pinhole = refined["color_intrinsics_std_px"]) {
      const char* keys[4] = {"fx", "fy", "cx", "cy"};
      for (int i = 0; i < 4; ++i) {
        config->tcp_from_cam_color_intrinsics_std[i] = sigma(pinhole[keys[i]]);
      }
    }
    if (const YAML::Node lens = refined["color_distortion_std"]) {
      const char* keys[5] = {"k1", "k2", "p1", "p2", "k3"};
      for (int i = 0; i < 5; ++i) {
        config->tcp_from_cam_color_distortion_std[i] = sigma(lens[keys[i]]);
      }
    }
  } catch (const YAML::Exception&) {
    // Without usable deviations only the size of a difference counts.
  }
}

// A YAML mapping of plain values and lists as JSON (integers, numbers, true/false and strings), for
// the JSON parsers of io/image_folder.h.
nlohmann::json YamlToJson(const YAML::Node& node) {
  if (node.IsMap()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& entry : node) out[entry.first.Scalar()] = YamlToJson(entry.second);
    return out;
  }
  if (node.IsSequence()) {
    nlohmann::json out = nlohmann::json::array();
    for (const YAML::Node& item : node) out.push_back(YamlToJson(item));
    return out;
  }
  if (!node.IsScalar()) return nullptr;
  if (node.Tag() == "!") return node.Scalar();  // quoted: a string
  long long integer = 0;
  double number = 0;
  bool flag = false;
  if (YAML::convert<long long>::decode(node, integer)) return integer;
  if (YAML::convert<double>::decode(node, number)) return number;
  if (YAML::convert<bool>::decode(node, flag)) return flag;
  return node.Scalar();
}

// `color_intrinsics:` -- one camera's {width, height, fx, fy, cx, cy, model, coeffs} inline, or
// the name of a file holding them: the output of `rgbdcal handeye --intrinsics --out FILE.yaml`
// (its top-level color_intrinsics) or a JSON file as `detect --intrinsics` reads.
Intrinsics ParseColorIntrinsicsKey(const YAML::Node& node, const fs::path& file, fs::path* source) {
  if (node.IsMap()) {
    *source = file;
    return IntrinsicsFromJson(YamlToJson(node), file, "color_intrinsics");
  }
  if (!node.IsScalar()) {
    throw InputError(file, "'color_intrinsics' must be intrinsics or the name of a file");
  }
  const fs::path named = file.parent_path() / node.Scalar();
  std::error_code ec;
  if (!fs::is_regular_file(named, ec)) {
    throw InputError(file, "'color_intrinsics' names " + named.string() + ", which is not a file");
  }
  *source = named;
  return ReadColorIntrinsicsFile(named);
}

DatasetConfig ParseConfigRoot(const YAML::Node& root, const fs::path& file) {
  if (!root.IsMap()) throw InputError(file, "must hold a YAML mapping");
  static const std::set<std::string> kKeys = {"prefix",           "rig",
                                              "tcp_from_cam",     "configuration",
                                              "conventions",      "uncertainty",
                                              "color_intrinsics", "robot_poses_from_tf",
                                              "world_camera",     "color_intrinsics_per_camera"};
  for (const auto& entry : root) {
    if (!entry.first.IsScalar()) throw InputError(file, "keys must be plain names");
    const std::string& key = entry.first.Scalar();
    if (!kKeys.count(key)) throw InputError(file, "unknown key '" + key + "'");
  }
  DatasetConfig config;
  if (const YAML::Node prefix = root["prefix"]) {
    if (!prefix.IsScalar() || prefix.Scalar().empty()) {
      throw InputError(file, "'prefix' must be a name (the <prefix> of <prefix>_<cam>_<take>.bag)");
    }
    config.prefix = prefix.Scalar();
  }
  const YAML::Node rig = root["rig"];
  if (!rig) throw InputError(file, "missing key 'rig'");
  if (rig.IsScalar()) {
    // A rig file beside rgbdcal.yaml (or an absolute path).
    config.rig = ReadRigFile(file.parent_path() / rig.Scalar());
  } else if (rig.IsMap()) {
    YAML::Emitter emitter;
    emitter << rig;
    config.rig = ParseRigYaml(emitter.c_str(), file);
  } else {
    throw InputError(file, "'rig' must be a rig (boards, views) or the name of a rig file");
  }
  if (const YAML::Node configuration = root["configuration"]) {
    config.configuration = configuration.IsScalar() ? configuration.Scalar() : "";
    if (config.configuration != "eye_in_hand" && config.configuration != "eye_to_hand") {
      throw InputError(file, "'configuration' must be eye_in_hand or eye_to_hand");
    }
  }
  if (const YAML::Node conventions = root["conventions"]) {
    if (!conventions.IsMap()) {
      throw InputError(file,
                       "'conventions' must be a mapping (robot_position_unit, "
                       "robot_rotation)");
    }
    for (const auto& entry : conventions) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "";
      const std::string value = entry.second.IsScalar() ? entry.second.Scalar() : "";
      if (key == "robot_position_unit") {
        const std::optional<double> unit = ParsePositionUnit(value);
        if (!unit) throw InputError(file, "'conventions.robot_position_unit' must be mm or m");
        config.robot_pose.position_unit_m = *unit;
      } else if (key == "robot_rotation") {
        const std::optional<RobotRotation> rotation = ParseRobotRotation(value);
        if (!rotation) {
          throw InputError(file,
                           "'conventions.robot_rotation' must be quaternion_wxyz, "
                           "quaternion_xyzw or rotation_vector");
        }
        config.robot_pose.rotation = *rotation;
      } else {
        throw InputError(
            file, "unknown key 'conventions." + key + "' (robot_position_unit, robot_rotation)");
      }
    }
  }
  if (const YAML::Node tf = root["robot_poses_from_tf"]) {
    const char* kShape = "'robot_poses_from_tf' must be {base_frame: NAME, tcp_frame: NAME}";
    if (!tf.IsMap()) throw InputError(file, kShape);
    DatasetConfig::TfFrames frames;
    for (const auto& entry : tf) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "";
      const std::string value = entry.second.IsScalar() ? entry.second.Scalar() : "";
      if (key == "base_frame") {
        frames.base_frame = value;
      } else if (key == "tcp_frame") {
        frames.tcp_frame = value;
      } else {
        throw InputError(file,
                         "unknown key 'robot_poses_from_tf." + key + "' (base_frame, tcp_frame)");
      }
    }
    if (frames.base_frame.empty() || frames.tcp_frame.empty()) throw InputError(file, kShape);
    config.robot_poses_from_tf = frames;
  }
  if (const YAML::Node uncertainty = root["uncertainty"]) {
    config.uncertainty = ParseErrorBudget(uncertainty, file);
  }
  if (const YAML::Node tcp = root["tcp_from_cam"]) {
    if (tcp.IsScalar()) {
      // The output of `rgbdcal handeye --out FILE` (its top-level tcp_from_cam), beside
      // rgbdcal.yaml (or an absolute path).
      const fs::path result = file.parent_path() / tcp.Scalar();
      std::error_code ec;
      if (!fs::is_regular_file(result, ec)) {
        throw InputError(file, "'tcp_from_cam' names " + result.string() + ", which is not a file");
      }
      YAML::Node hand_eye;
      try {
        hand_eye = YAML::LoadFile(result.string());
      } catch (const YAML::Exception& e) {
        throw InputError(result, std::string("invalid YAML: ") + e.what());
      }
      if (!hand_eye.IsMap() || !hand_eye["tcp_from_cam"]) {
        throw InputError(result,
                         "has no top-level tcp_from_cam (an eye-in-hand result of "
                         "`rgbdcal handeye --out`)");
      }
      config.tcp_from_cam = ReadTransform(hand_eye["tcp_from_cam"], result, "tcp_from_cam");
      config.tcp_from_cam_file = result;
      HandEyeSigmasFromResult(hand_eye, &config.uncertainty);
      if (const YAML::Node estimated = hand_eye["color_intrinsics"]) {
        if (!estimated.IsMap()) {
          throw InputError(result, "'color_intrinsics' must be intrinsics");
        }
        config.tcp_from_cam_color_intrinsics =
            IntrinsicsFromJson(YamlToJson(estimated), result, "color_intrinsics");
        EstimatedIntrinsicsSigmas(hand_eye, &config);
      }
    } else {
      config.tcp_from_cam = ReadTransform(tcp, file, "tcp_from_cam");
    }
  }
  if (const YAML::Node intrinsics = root["color_intrinsics"]) {
    config.color_intrinsics =
        ParseColorIntrinsicsKey(intrinsics, file, &config.color_intrinsics_file);
  }
  if (const YAML::Node per_camera = root["color_intrinsics_per_camera"]) {
    const char* kShape =
        "'color_intrinsics_per_camera' must map camera positions (0-999) to intrinsics or the "
        "names of files holding them";
    if (!per_camera.IsMap()) throw InputError(file, kShape);
    for (const auto& entry : per_camera) {
      int camera = -1;
      if (!entry.first.IsScalar() || !YAML::convert<int>::decode(entry.first, camera) ||
          camera < 0 || camera > 999) {
        throw InputError(file, kShape);
      }
      DatasetConfig::StatedIntrinsics& stated = config.color_intrinsics_per_camera[camera];
      stated.intrinsics = ParseColorIntrinsicsKey(entry.second, file, &stated.file);
    }
  }
  if (const YAML::Node world = root["world_camera"]) {
    int camera = -1;
    if (!world.IsScalar() || !YAML::convert<int>::decode(world, camera) || camera < 0 ||
        camera > 999) {
      throw InputError(file,
                       "'world_camera' must be a camera position (the <cam> of the file names, "
                       "0-999)");
    }
    // A cell without a robot: nothing the robot's keys say could be used.
    for (const char* key : {"tcp_from_cam", "robot_poses_from_tf", "conventions"}) {
      if (root[key]) {
        throw InputError(file, std::string("'world_camera' (a cell without a robot) and '") + key +
                                   "' exclude each other");
      }
    }
    if (config.uncertainty.robot_accuracy_m || config.uncertainty.robot_accuracy_deg ||
        config.uncertainty.handeye_m || config.uncertainty.handeye_deg) {
      throw InputError(file,
                       "'world_camera' (a cell without a robot) leaves only the rig's and the "
                       "colour cameras' uncertainty (rig_build_mm, rig_build_deg, color_focal_pct, "
                       "color_center_px) to state");
    }
    config.world_camera = camera;
  }
  return config;
}

}  // namespace

DatasetConfig ParseDatasetConfig(std::string_view text, const fs::path& file) {
  try {
    return ParseConfigRoot(YAML::Load(std::string(text)), file);
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("invalid YAML: ") + e.what());
  }
}

Intrinsics ReadColorIntrinsicsFile(const fs::path& file) {
  const std::string extension = file.extension().string();
  if (extension != ".yaml" && extension != ".yml") return ReadColorIntrinsicsJson(file);
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("invalid YAML: ") + e.what());
  }
  if (!root.IsMap() || !root["color_intrinsics"] || !root["color_intrinsics"].IsMap()) {
    throw InputError(file,
                     "has no top-level color_intrinsics (the output of `rgbdcal handeye "
                     "--refine --intrinsics --out`)");
  }
  return IntrinsicsFromJson(YamlToJson(root["color_intrinsics"]), file, "color_intrinsics");
}

Intrinsics ColorIntrinsicsFor(const DatasetConfig& config, const Intrinsics& recorded,
                              const fs::path& recording, int camera) {
  const auto of_camera = config.color_intrinsics_per_camera.find(camera);
  const bool per_camera = of_camera != config.color_intrinsics_per_camera.end();
  if (!per_camera && !config.color_intrinsics) return recorded;
  const Intrinsics& stated = per_camera ? of_camera->second.intrinsics : *config.color_intrinsics;
  const fs::path& source = per_camera ? of_camera->second.file : config.color_intrinsics_file;
  if (stated.width != recorded.width || stated.height != recorded.height) {
    throw InputError(
        recording, "colour stream is " + std::to_string(recorded.width) + "x" +
                       std::to_string(recorded.height) + ", but the " +
                       (per_camera ? "color_intrinsics_per_camera" : "color_intrinsics") + " of " +
                       source.string() + " are for " + std::to_string(stated.width) + "x" +
                       std::to_string(stated.height));
  }
  return stated;
}

DatasetConfig ReadDatasetConfig(const fs::path& dir) {
  const fs::path file = dir / "rgbdcal.yaml";
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw InputError(dir, "is a file; a dataset is a folder (rgbdcal.yaml and the recordings)");
  }
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "dataset folder does not exist");
  if (!fs::exists(file, ec)) throw InputError(dir, "dataset folder has no rgbdcal.yaml");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(file, "cannot be read");
  return ParseDatasetConfig(text.str(), file);
}

std::optional<Rigid3d> ReadRobotPose(const DatasetView& view, const DatasetConfig& config,
                                     const RgbdSource& source, double timestamp_ms) {
  if (const auto& tf = config.robot_poses_from_tf) {
    return source.RecordedTransform(tf->base_frame, tf->tcp_frame, timestamp_ms);
  }
  if (view.robot_pose.empty()) return std::nullopt;
  return ReadRobTargetFile(view.robot_pose, config.robot_pose);
}

DatasetIndex IndexDataset(const fs::path& dir) {
  DatasetIndex index;
  index.config = ReadDatasetConfig(dir);
  // A view is a .bag (an SDK recording or a ROS 1 driver's), a ROS 2 recording (rosbag2's
  // folder, metadata.yaml inside, or its one storage file), or an Azure Kinect .mkv.
  static const std::regex kView(R"((.+)_(\d+)_(\d+)(\.bag|\.mcap|\.db3|\.mkv)?)");
  std::map<int, DatasetSet> sets;
  std::set<std::string> prefixes;
  // By name, so that what is listed or reported does not depend on the folder's order.
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir))
    files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  static const std::regex kExportedView(R"((.+)_(\d+)_(\d+))");
  for (const fs::path& path : files) {
    const std::string name = path.filename().string();
    std::smatch match;
    std::error_code ec;
    const bool is_folder = fs::is_directory(path, ec);
    if (is_folder && !IsRosbag2Path(path) && std::regex_match(name, kExportedView)) {
      // `rgbdcal export`'s image folder of a view: a dataset's views are its recordings.
      index.ignored.push_back(name +
                              "/: an image folder; a dataset's views are recordings (.bag, or "
                              "a ROS 2 recording's folder)");
      continue;
    }
    if (!std::regex_match(name, match, kView)) continue;
    if (!match[4].matched && !is_folder) continue;  // a file without an extension
    if (!index.config.prefix.empty() && match[1] != index.config.prefix) {
      index.ignored.push_back(name + ": prefix is not '" + index.config.prefix + "'");
      continue;
    }
    prefixes.insert(match[1]);
    DatasetView view;
    if (!ParseIndex(match[2].str(), &view.camera) || !ParseIndex(match[3].str(), &view.take)) {
      index.ignored.push_back(name + ": camera or take number out of range");
      continue;
    }
    view.recording = path;
    fs::path pose = path;
    pose.replace_extension(".txt");
    if (fs::exists(pose)) view.robot_pose = pose;
    DatasetSet& set = sets[view.take];
    set.take = view.take;
    const auto [existing, added] = set.views.emplace(view.camera, view);
    if (!added) {
      // Leading zeros: cuboid_00_1.bag and cuboid_0_1.bag. Which one is meant is the user's call.
      throw InputError(dir, existing->second.recording.filename().string() + " and " + name +
                                " are both camera " + std::to_string(view.camera) + " of take " +
                                std::to_string(view.take) + "; remove one");
    }
  }
  if (prefixes.size() > 1) {
    throw InputError(dir,
                     "recordings with several prefixes; name one with 'prefix' in rgbdcal.yaml");
  }
  if (sets.empty()) {
    throw InputError(dir,
                     "no <prefix>_<cam>_<take>.bag recordings (nor ROS 2 recordings "
                     "<prefix>_<cam>_<take>/, .mcap or .db3, nor Azure Kinect .mkv)");
  }
  if (index.config.prefix.empty()) index.config.prefix = *prefixes.begin();
  for (auto& [take, set] : sets) index.sets.push_back(std::move(set));
  return index;
}

DatasetTruth ParseDatasetTruth(std::string_view text, const fs::path& file) {
  try {
    const nlohmann::json root = nlohmann::json::parse(text);
    DatasetTruth truth;
    truth.tcp_from_cam = RigidFromJson(root.at("tcp_from_cam"), file, "tcp_from_cam");
    truth.base_from_rig = RigidFromJson(root.at("base_from_rig"), file, "base_from_rig");
    for (const nlohmann::json& view : root.at("views")) {
      truth.base_from_cam[{JsonIndex(view.at("take"), file, "views[].take"),
                           JsonIndex(view.at("camera"), file, "views[].camera")}] =
          RigidFromJson(view.at("base_from_cam"), file, "views[].base_from_cam");
    }
    if (root.contains("intrinsics") && root["intrinsics"].contains("color")) {
      truth.color_intrinsics =
          IntrinsicsFromJson(root["intrinsics"]["color"], file, "intrinsics.color");
    }
    for (const auto& [name, board] : root.at("boards").items()) {
      if (board.contains("rig_from_board")) {
        truth.rig_from_board[name] =
            RigidFromJson(board.at("rig_from_board"), file, "boards." + name + ".rig_from_board");
      }
      for (const auto& [label, p] : board.at("corners_in_base").items()) {
        // Labels are the object's keys: decimal integers.
        int number = 0;
        const char* end = label.data() + label.size();
        const auto parsed = std::from_chars(label.data(), end, number);
        if (label.empty() || parsed.ec != std::errc() || parsed.ptr != end || number < 0) {
          throw InputError(file, "boards." + name + ".corners_in_base: label '" + label +
                                     "' is not a non-negative integer");
        }
        const Eigen::Vector3d point(p.at(0).get<double>(), p.at(1).get<double>(),
                                    p.at(2).get<double>());
        if (!point.allFinite()) {
          throw InputError(file, "boards." + name + ".corners_in_base." + label + ": not finite");
        }
        truth.corners_in_base[name][number] = point;
      }
    }
    return truth;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, std::string("malformed truth: ") + e.what());
  }
}

std::optional<DatasetTruth> ReadDatasetTruth(const fs::path& dir) {
  const fs::path file = dir / "truth.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(file, "cannot be read");
  return ParseDatasetTruth(text.str(), file);
}

}  // namespace rgbdcal
