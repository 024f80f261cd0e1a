#include "rgbdcal/io/dataset.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "rgbdcal/io/image_folder.h"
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

}  // namespace

DatasetConfig ReadDatasetConfig(const fs::path& dir) {
  const fs::path file = dir / "rgbdcal.yaml";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "dataset folder does not exist");
  if (!fs::exists(file, ec)) throw InputError(dir, "dataset folder has no rgbdcal.yaml");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("invalid YAML: ") + e.what());
  }
  if (!root.IsMap()) throw InputError(file, "must hold a YAML mapping");
  static const std::set<std::string> kKeys = {"prefix", "rig", "tcp_from_cam"};
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    if (!kKeys.count(key)) throw InputError(file, "unknown key '" + key + "'");
  }
  DatasetConfig config;
  if (root["prefix"]) config.prefix = root["prefix"].as<std::string>();
  const YAML::Node rig = root["rig"];
  if (!rig) throw InputError(file, "missing key 'rig'");
  if (rig.IsScalar()) {
    config.rig = ReadRigFile(dir / rig.as<std::string>());
  } else {
    YAML::Emitter emitter;
    emitter << rig;
    config.rig = ParseRigYaml(emitter.c_str(), file);
  }
  if (const YAML::Node tcp = root["tcp_from_cam"]) {
    if (!tcp.IsMap() || !tcp["translation"] || !tcp["rotation_xyzw"]) {
      throw InputError(file, "'tcp_from_cam' needs translation and rotation_xyzw");
    }
    const std::vector<double> t = Numbers(tcp["translation"], 3, file, "tcp_from_cam.translation");
    const std::vector<double> q =
        Numbers(tcp["rotation_xyzw"], 4, file, "tcp_from_cam.rotation_xyzw");
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(norm - 1) > 1e-3) {
      throw InputError(file, "'tcp_from_cam.rotation_xyzw' is not a unit quaternion");
    }
    config.tcp_from_cam =
        Rigid3d::FromQuaternionXyzw(q[0], q[1], q[2], q[3], Eigen::Vector3d(t[0], t[1], t[2]));
  }
  return config;
}

DatasetIndex IndexDataset(const fs::path& dir) {
  DatasetIndex index;
  index.config = ReadDatasetConfig(dir);
  static const std::regex kView(R"((.+)_(\d+)_(\d+)\.bag)");
  std::map<int, DatasetSet> sets;
  std::set<std::string> prefixes;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    std::smatch match;
    if (!std::regex_match(name, match, kView)) continue;
    if (!index.config.prefix.empty() && match[1] != index.config.prefix) {
      index.ignored.push_back(name + ": prefix is not '" + index.config.prefix + "'");
      continue;
    }
    prefixes.insert(match[1]);
    DatasetView view;
    view.camera = std::stoi(match[2]);
    view.take = std::stoi(match[3]);
    view.recording = entry.path();
    fs::path pose = entry.path();
    pose.replace_extension(".txt");
    if (fs::exists(pose)) view.robot_pose = pose;
    DatasetSet& set = sets[view.take];
    set.take = view.take;
    set.views[view.camera] = view;
  }
  if (prefixes.size() > 1) {
    throw InputError(dir,
                     "recordings with several prefixes; name one with 'prefix' in rgbdcal.yaml");
  }
  if (sets.empty()) throw InputError(dir, "no <prefix>_<cam>_<take>.bag recordings");
  if (index.config.prefix.empty()) index.config.prefix = *prefixes.begin();
  for (auto& [take, set] : sets) index.sets.push_back(std::move(set));
  return index;
}

std::optional<DatasetTruth> ReadDatasetTruth(const fs::path& dir) {
  const fs::path file = dir / "truth.json";
  if (!fs::exists(file)) return std::nullopt;
  std::ifstream in(file);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(in);
    DatasetTruth truth;
    truth.tcp_from_cam = RigidFromJson(root.at("tcp_from_cam"), file, "tcp_from_cam");
    truth.base_from_rig = RigidFromJson(root.at("base_from_rig"), file, "base_from_rig");
    for (const nlohmann::json& view : root.at("views")) {
      truth.base_from_cam[{view.at("take").get<int>(), view.at("camera").get<int>()}] =
          RigidFromJson(view.at("base_from_cam"), file, "views[].base_from_cam");
    }
    for (const auto& [name, board] : root.at("boards").items()) {
      for (const auto& [label, p] : board.at("corners_in_base").items()) {
        truth.corners_in_base[name][std::stoi(label)] =
            Eigen::Vector3d(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>());
      }
    }
    return truth;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, std::string("malformed truth: ") + e.what());
  }
}

}  // namespace rgbdcal
