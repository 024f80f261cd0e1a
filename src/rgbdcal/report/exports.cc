#include "rgbdcal/report/exports.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "rgbdcal/geometry/rotation_averaging.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Shortest round-trip text of a double (17 significant digits), always with an exponent so YAML
// and OpenCV read it as a real.
std::string Real(double value) {
  char text[40];
  std::snprintf(text, sizeof(text), "%.17e", value);
  return text;
}

std::string Fixed(double value, int digits) {
  char text[48];
  std::snprintf(text, sizeof(text), "%.*f", digits, value);
  return text;
}

std::string FileStem(const ExtrinsicsExport& extrinsics) {
  std::string stem = extrinsics.dataset + "_" + extrinsics.method;
  for (char& c : stem) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '-' || c == '_' || c == '.';
    if (!plain) c = '_';
  }
  return stem;
}

std::string FrameName(int camera) { return "cam_" + std::to_string(camera); }

}  // namespace

std::vector<ExtrinsicsExport> ExtrinsicsFromResults(const json& results) {
  std::map<std::pair<std::string, std::string>, std::map<int, std::vector<Rigid3d>>> grouped;
  if (!results.contains("poses")) return {};
  for (const json& pose : results.at("poses")) {
    try {
      const auto t = pose.at("translation_m").get<std::vector<double>>();
      const auto q = pose.at("rotation_xyzw").get<std::vector<double>>();
      if (t.size() != 3 || q.size() != 4) throw InputError("poses: bad translation or rotation");
      grouped[{pose.at("dataset").get<std::string>(), pose.at("method").get<std::string>()}]
             [pose.at("camera").get<int>()]
                 .push_back(Rigid3d::FromQuaternionXyzw(q[0], q[1], q[2], q[3],
                                                        Eigen::Vector3d(t[0], t[1], t[2])));
    } catch (const json::exception& e) {
      throw InputError(std::string("results.json: malformed pose entry: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("results.json: malformed pose entry: ") + e.what());
    }
  }
  // Datasets without a robot: their world camera (datasets[].config.world_camera).
  std::map<std::string, int> world_camera;
  for (const json& dataset : results.value("datasets", json::array())) {
    const json config = dataset.value("config", json::object());
    const auto world = config.find("world_camera");
    if (world != config.end() && world->is_number_integer() && dataset.contains("dataset") &&
        dataset.at("dataset").is_string()) {
      world_camera[dataset.at("dataset").get<std::string>()] = world->get<int>();
    }
  }
  std::vector<ExtrinsicsExport> exports;
  for (const auto& [key, cameras] : grouped) {
    ExtrinsicsExport& out = exports.emplace_back();
    out.dataset = key.first;
    out.method = key.second;
    const auto world = world_camera.find(out.dataset);
    if (world != world_camera.end()) {
      out.parent_frame = "world";
      out.parent_description =
          "camera " + std::to_string(world->second) + "'s colour optical frame (no robot)";
    }
    for (const auto& [camera, poses] : cameras) {
      CameraExtrinsics& entry = out.cameras.emplace_back();
      entry.camera = camera;
      entry.base_from_cam = AverageRigid3d(poses);
      entry.sets = static_cast<int>(poses.size());
      for (const Rigid3d& pose : poses) {
        entry.spread_mm =
            std::max(entry.spread_mm, 1e3 * TranslationDistance(pose, entry.base_from_cam));
        entry.spread_deg =
            std::max(entry.spread_deg, RadToDeg(RotationDistanceRad(pose, entry.base_from_cam)));
      }
    }
  }
  return exports;
}

std::string ExtrinsicsJson(const ExtrinsicsExport& extrinsics) {
  json cameras = json::array();
  for (const CameraExtrinsics& camera : extrinsics.cameras) {
    const Eigen::Quaterniond& q = camera.base_from_cam.rotation;
    const Eigen::Vector3d& t = camera.base_from_cam.translation;
    const Eigen::Matrix4d m = camera.base_from_cam.ToMatrix();
    json matrix = json::array();
    for (int r = 0; r < 4; ++r) matrix.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    cameras.push_back({{"camera", camera.camera},
                       {"frame", FrameName(camera.camera)},
                       {extrinsics.parent_frame + "_from_cam",
                        {{"translation_m", {t.x(), t.y(), t.z()}},
                         {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}},
                         {"matrix", matrix}}},
                       {"sets", camera.sets},
                       {"spread_mm", camera.spread_mm},
                       {"spread_deg", camera.spread_deg}});
  }
  const json out = {
      {"dataset", extrinsics.dataset},
      {"method", extrinsics.method},
      {"parent_frame", extrinsics.parent_frame},
      {"convention", "x_in_" + extrinsics.parent_frame +
                         " = R * x_in_cam + t; cam_K is the colour camera's optical frame (x "
                         "right, y down, z forward); " +
                         extrinsics.parent_frame + " is " + extrinsics.parent_description +
                         "; metres; mean over the evaluated sets"},
      {"cameras", cameras}};
  return out.dump(2) + "\n";
}

std::string ExtrinsicsOpenCvYaml(const ExtrinsicsExport& extrinsics) {
  std::ostringstream out;
  out << "%YAML:1.0\n---\n";
  const std::string& parent = extrinsics.parent_frame;
  out << "# " << parent << "_from_cam_<K>: 4x4, metres, x_in_" << parent
      << " = R * x_in_cam + t; the colour camera's\n# optical frame in " << parent << ", "
      << extrinsics.parent_description << "; the mean over the evaluated sets.\n";
  out << "dataset: \"" << extrinsics.dataset << "\"\n";
  out << "method: \"" << extrinsics.method << "\"\n";
  out << "cameras: [";
  for (size_t i = 0; i < extrinsics.cameras.size(); ++i) {
    out << (i ? ", " : " ") << extrinsics.cameras[i].camera;
  }
  out << (extrinsics.cameras.empty() ? "]\n" : " ]\n");
  for (const CameraExtrinsics& camera : extrinsics.cameras) {
    const Eigen::Matrix4d m = camera.base_from_cam.ToMatrix();
    out << parent << "_from_cam_" << camera.camera << ": !!opencv-matrix\n"
        << "   rows: 4\n   cols: 4\n   dt: d\n   data: [";
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out << ((r || c) ? ", " : " ") << Real(m(r, c));
    }
    out << " ]\n";
    out << "sets_" << camera.camera << ": " << camera.sets << "\n";
  }
  return out.str();
}

std::string StaticTransformArgs(const ExtrinsicsExport& extrinsics) {
  std::ostringstream out;
  out << "# " << extrinsics.dataset << ", method " << extrinsics.method
      << ": static_transform_publisher arguments, one camera per line:\n"
         "#   x y z qx qy qz qw parent child   (metres; ROS 1 appends a period in ms)\n";
  for (const CameraExtrinsics& camera : extrinsics.cameras) {
    const Eigen::Quaterniond& q = camera.base_from_cam.rotation;
    const Eigen::Vector3d& t = camera.base_from_cam.translation;
    out << Fixed(t.x(), 9) << " " << Fixed(t.y(), 9) << " " << Fixed(t.z(), 9) << " "
        << Fixed(q.x(), 12) << " " << Fixed(q.y(), 12) << " " << Fixed(q.z(), 12) << " "
        << Fixed(q.w(), 12) << " " << extrinsics.parent_frame << " " << FrameName(camera.camera)
        << "\n";
  }
  return out.str();
}

Eigen::Vector3d RollPitchYaw(const Eigen::Matrix3d& r) {
  // atan2 rather than asin(-r20): asin loses half the digits near pitch = +-90 deg.
  const double cos_pitch = std::hypot(r(0, 0), r(1, 0));
  const double pitch = std::atan2(-r(2, 0), cos_pitch);
  double roll, yaw;
  if (cos_pitch > 1e-9) {
    roll = std::atan2(r(2, 1), r(2, 2));
    yaw = std::atan2(r(1, 0), r(0, 0));
  } else {
    // Gimbal lock (pitch = +-90 deg): only roll -+ yaw is defined; put it all in yaw.
    roll = 0;
    yaw = std::atan2(-r(0, 1), r(1, 1));
  }
  return {roll, pitch, yaw};
}

std::string UrdfSnippet(const ExtrinsicsExport& extrinsics) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
      << "<!-- " << extrinsics.dataset << ", method " << extrinsics.method
      << ": the cameras' colour optical frames (x right, y down, z forward) in "
      << extrinsics.parent_frame << ",\n     " << extrinsics.parent_description
      << "; metres, radians (URDF's fixed-axis roll, pitch, yaw). -->\n"
      << "<robot name=\"rgbdcal_cameras\">\n  <link name=\"" << extrinsics.parent_frame << "\"/>\n";
  for (const CameraExtrinsics& camera : extrinsics.cameras) {
    const Eigen::Vector3d& t = camera.base_from_cam.translation;
    const Eigen::Vector3d rpy = RollPitchYaw(camera.base_from_cam.RotationMatrix());
    const std::string frame = FrameName(camera.camera);
    out << "  <link name=\"" << frame << "\"/>\n"
        << "  <joint name=\"" << extrinsics.parent_frame << "_to_" << frame
        << "\" type=\"fixed\">\n"
        << "    <parent link=\"" << extrinsics.parent_frame << "\"/>\n    <child link=\"" << frame
        << "\"/>\n"
        << "    <origin xyz=\"" << Fixed(t.x(), 9) << " " << Fixed(t.y(), 9) << " "
        << Fixed(t.z(), 9) << "\" rpy=\"" << Fixed(rpy.x(), 12) << " " << Fixed(rpy.y(), 12) << " "
        << Fixed(rpy.z(), 12) << "\"/>\n  </joint>\n";
  }
  out << "</robot>\n";
  return out.str();
}

namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The exports in `dir` that `exports` will not rewrite: an earlier run's, of methods or datasets
// these results do not have (a stale file would pass for a current one).
void RemoveEarlierExports(const fs::path& dir, const std::vector<ExtrinsicsExport>& exports) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::set<std::string> stems;
  for (const ExtrinsicsExport& extrinsics : exports) stems.insert(FileStem(extrinsics));
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    std::string stem;
    for (const char* suffix : {"_static_transforms.txt", ".json", ".yaml", ".urdf"}) {
      if (EndsWith(name, suffix)) {
        stem = name.substr(0, name.size() - std::string(suffix).size());
        break;
      }
    }
    if (stem.empty() || stems.count(stem) || !entry.is_regular_file(ec)) continue;
    RemoveEarlierOutput(entry.path());
  }
}

}  // namespace

std::vector<fs::path> WriteExports(const json& results, const fs::path& results_dir) {
  const std::vector<ExtrinsicsExport> exports = ExtrinsicsFromResults(results);
  std::vector<fs::path> files;
  const fs::path dir = results_dir / "extrinsics";
  RemoveEarlierExports(dir, exports);
  if (exports.empty()) return files;
  EnsureWritableDirectory(dir);
  for (const ExtrinsicsExport& extrinsics : exports) {
    const std::string stem = FileStem(extrinsics);
    const std::pair<std::string, std::string> outputs[] = {
        {stem + ".json", ExtrinsicsJson(extrinsics)},
        {stem + ".yaml", ExtrinsicsOpenCvYaml(extrinsics)},
        {stem + "_static_transforms.txt", StaticTransformArgs(extrinsics)},
        {stem + ".urdf", UrdfSnippet(extrinsics)},
    };
    for (const auto& [name, contents] : outputs) {
      WriteFileAtomically(dir / name, contents);
      files.push_back(dir / name);
    }
  }
  return files;
}

}  // namespace rgbdcal
