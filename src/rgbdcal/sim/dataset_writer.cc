#include "rgbdcal/sim/dataset_writer.h"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "rgbdcal/depth/align.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/k4a_recording.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "rgbdcal/io/rosbag2.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"

namespace rgbdcal::sim {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// With --noise none the recordings carry the exact geometry; else camera position `camera`'s
// unit's factory calibration.
SimCalibration RecordedCalibration(const Scenario& scenario, const SimulateOptions& options,
                                   int camera = 0) {
  if (options.noise) return scenario.CalibrationOf(camera);
  return {scenario.camera.depth_intrinsics, scenario.camera.color_intrinsics,
          scenario.camera.color_from_depth};
}

uint64_t ViewSeed(uint64_t seed, const ScenarioView& view) {
  uint64_t h = seed * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<uint64_t>(view.camera + 1) * 0xBF58476D1CE4E5B9ull;
  h ^= static_cast<uint64_t>(view.take + 1) * 0x94D049BB133111EBull;
  return h ^ (h >> 31);
}

std::string YamlTransform(const Rigid3d& transform) {
  std::ostringstream text;
  text.precision(17);
  const Eigen::Quaterniond& q = transform.rotation;
  text << "{translation: [" << transform.translation.x() << ", " << transform.translation.y()
       << ", " << transform.translation.z() << "], rotation_xyzw: [" << q.x() << ", " << q.y()
       << ", " << q.z() << ", " << q.w() << "]}";
  return text.str();
}

std::string Indent(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) out += (line.empty() ? "" : prefix) + line + "\n";
  return out;
}

// The camera's pixel rays, computed once for all views.
struct CameraRays {
  PixelRays depth, color;
};

// Renders one view's recording and writes it.
void WriteView(const Scenario& scenario, const CameraRays& rays, const ScenarioView& view,
               const SimulateOptions& options, const fs::path& out_dir) {
  const SimCamera& camera = scenario.camera;
  const Rigid3d base_from_depth = view.scene_from_cam_true * camera.color_from_depth;
  const Rigid3d base_from_right =
      base_from_depth *
      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(camera.baseline_m, 0, 0));
  const GeometryBuffer depth_truth = RenderGeometry(scenario.scene, rays.depth, base_from_depth);
  const GeometryBuffer right = RenderGeometry(scenario.scene, rays.depth, base_from_right);
  const cv::Mat1b right_sees =
      RightImagerSees(depth_truth, right, camera.depth_intrinsics, camera.baseline_m);
  cv::Mat1b board_mask(depth_truth.surface.size(), uint8_t{0});
  for (int v = 0; v < board_mask.rows; ++v) {
    for (int u = 0; u < board_mask.cols; ++u) {
      const int surface = depth_truth.surface(v, u);
      board_mask(v, u) =
          surface >= 0 &&
          scenario.scene.rectangles[static_cast<size_t>(surface)].kind == SurfaceKind::kBoard;
    }
  }
  const GeometryBuffer color_geometry =
      RenderGeometry(scenario.scene, rays.color, view.scene_from_cam_true);
  const cv::Mat3f blurred =
      BlurRadiance(RenderRadiance(scenario.scene, rays.color, view.scene_from_cam_true,
                                  color_geometry, options.radiance),
                   options.color);

  D415DepthOptions depth_options = options.depth;
  depth_options.enabled = options.noise;
  depth_options.baseline_m = camera.baseline_m;
  depth_options.depth_scale_bias = options.noise ? scenario.DepthScaleBias(view.camera) : 0.0;
  if (!options.noise) depth_options.depth_units_m = 0.0001;

  const std::string stem = ViewStem(scenario, view);
  // The recording carries the unit's factory calibration, not the renderer's exact geometry.
  const SimCalibration recorded = RecordedCalibration(scenario, options, view.camera);
  FastRandom rng(ViewSeed(options.scenario.seed, view));
  constexpr uint64_t kFramePeriodNs = 33333333;  // 30 fps
  auto frame_time_ns = [](int k) { return 1000 + static_cast<uint64_t>(k) * kFramePeriodNs; };
  auto depth_stamp = [&](int k) {
    return FrameStamp{static_cast<uint64_t>(k + 1), 1.0e6 + frame_time_ns(k) * 1e-6};
  };
  auto color_stamp = [&](int k) {
    return FrameStamp{static_cast<uint64_t>(k + 1), 1.0e6 + frame_time_ns(k) * 1e-6 + 0.5};
  };
  const bool ros2 = IsRos2(options.recording);
  const fs::path bag_path = out_dir / (stem + RecordingExtension(options.recording));

  if (options.recording == RecordingFormat::kK4a) {
    // As k4arecorder writes: millimetres, the unit's calibration as calibration.json.
    depth_options.depth_units_m = 0.001;
    RgbdGeometry geometry;
    geometry.depth_intrinsics = recorded.depth_intrinsics;
    geometry.color_intrinsics = recorded.color_intrinsics;
    geometry.color_from_depth = recorded.color_from_depth;
    std::vector<RgbdFrame> frames;
    for (int k = 0; k < options.frames; ++k) {
      RgbdFrame frame;
      frame.depth = SimulateDepth(depth_truth, right_sees, board_mask, camera.depth_intrinsics,
                                  depth_options, rng);
      frame.color.data = ExposeColor(blurred, options.color, rng);
      frames.push_back(std::move(frame));
    }
    K4aWriterOptions k4a;
    k4a.depth_mode =
        K4aDepthModeOfSize(geometry.depth_intrinsics.width, geometry.depth_intrinsics.height);
    k4a.device_serial = "SIM" + std::to_string(options.scenario.seed);
    WriteK4aRecording(bag_path, geometry, frames, k4a);
  } else if (options.recording == RecordingFormat::kRealSense) {
    BagWriterOptions bag_options;
    bag_options.device_name = "Intel RealSense D415 (rgbdcal simulator)";
    bag_options.serial_number = "SIM" + std::to_string(options.scenario.seed);
    bag_options.stereo_baseline_mm = camera.baseline_m * 1e3;
    bag_options.depth_units_m = depth_options.depth_units_m;
    RealSenseBagWriter writer(bag_path, bag_options);
    const int depth_stream = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                              recorded.depth_intrinsics, Rigid3d::Identity());
    const int color_stream = writer.AddStream(StreamType::kColor, 0, PixelFormat::kRgb8,
                                              recorded.color_intrinsics, recorded.color_from_depth);
    for (int k = 0; k < options.frames; ++k) {
      const DepthImage depth = SimulateDepth(depth_truth, right_sees, board_mask,
                                             camera.depth_intrinsics, depth_options, rng);
      const cv::Mat color = ExposeColor(blurred, options.color, rng);
      writer.WriteFrame(depth_stream, depth.data, depth_stamp(k), frame_time_ns(k));
      writer.WriteFrame(color_stream, color, color_stamp(k), frame_time_ns(k) + 500000);
    }
    writer.Close();
  } else {
    // As realsense-ros publishes: millimetres, and (align_depth) the SDK's alignment with the
    // unit's calibration.
    depth_options.depth_units_m = 0.001;
    RgbdGeometry geometry;
    geometry.depth_intrinsics = recorded.depth_intrinsics;
    geometry.color_intrinsics = recorded.color_intrinsics;
    geometry.color_from_depth = recorded.color_from_depth;
    geometry.stereo_baseline_m = camera.baseline_m;
    RosCameraBagOptions ros_options;
    ros_options.aligned_depth = options.recording == RecordingFormat::kRosAligned;
    if (ros2) {
      ros_options.storage = options.recording == RecordingFormat::kRos2Sqlite ? "sqlite3" : "mcap";
      ros_options.camera_namespace = "/camera/camera";  // realsense-ros 4's default
    }
    ros_options.stereo_baseline_m = camera.baseline_m;
    ros_options.color_transport = options.color_transport;
    ros_options.depth_transport = options.depth_transport;
    ros_options.jpeg_quality = options.jpeg_quality;
    ros_options.depth_encoding = options.depth_encoding;
    RosCameraBagWriter writer(bag_path, geometry, ros_options);
    DepthAligner aligner;
    for (int k = 0; k < options.frames; ++k) {
      DepthImage depth = SimulateDepth(depth_truth, right_sees, board_mask, camera.depth_intrinsics,
                                       depth_options, rng);
      depth.stamp = depth_stamp(k);
      ColorImage color;
      color.data = ExposeColor(blurred, options.color, rng);
      color.stamp = color_stamp(k);
      if (ros_options.aligned_depth) {
        DepthImage aligned;
        aligner.AlignDepthToColor(depth, geometry, &aligned);
        aligned.stamp = depth.stamp;
        depth = std::move(aligned);
      }
      // The arm's pose as robot_state_publisher broadcasts it, around each frame's stamps.
      const uint64_t t = frame_time_ns(k);
      const bool robot = !options.scenario.fixed_cameras;
      if (robot) {
        writer.WriteTransform("base_link", "tool0", view.base_from_tcp_reported,
                              depth.stamp.timestamp_ms - 10, t);
      }
      writer.WriteDepth(depth, t);
      writer.WriteColor(color, t + 500000);
      if (robot) {
        writer.WriteTransform("base_link", "tool0", view.base_from_tcp_reported,
                              color.stamp.timestamp_ms + 10, t + 600000);
      }
    }
    writer.Close();
  }
  if (!options.robot_poses_from_tf && !options.scenario.fixed_cameras) {
    WriteFileAtomically(out_dir / (stem + ".txt"), FormatRobTarget(view.base_from_tcp_reported));
  }
}

std::string ConfigYaml(const Scenario& scenario, const SimulateOptions& options) {
  std::ostringstream yaml;
  yaml << "# rgbdcal dataset configuration (simulated: scenario " << scenario.name << ", seed "
       << options.scenario.seed << ")\n"
       << "# Frames: transforms are target_from_source (x_in_target = R x_in_source + t), metres;\n"
       << "# cam = the colour camera's optical frame; robtargets are mm with quaternions w,x,y,z.\n"
       << "prefix: " << scenario.prefix << "\n"
       << (options.scenario.fixed_cameras
               ? "# Fixed cameras, no robot: every pose is in camera 0's colour frame.\n"
                 "world_camera: 0\n"
           : options.robot_poses_from_tf
               ? "# The robot poses: each recording's /tf, at its colour frame.\n"
                 "robot_poses_from_tf: {base_frame: base_link, tcp_frame: tool0}\n"
               : "# The robot pose files: ABB robtargets (the defaults, written out).\n"
                 "conventions: {robot_position_unit: mm, robot_rotation: quaternion_wxyz}\n")
       << "rig:\n"
       << Indent(RigToYaml(scenario.rig_nominal), "  ")
       << (scenario.eye_to_hand ? "configuration: eye_to_hand  # the camera fixed, the board on "
                                  "the flange\n"
           : options.scenario.fixed_cameras
               ? ""
               : "# The hand-eye estimate (not the truth: see truth.json).\n");
  if (scenario.eye_to_hand || options.scenario.fixed_cameras) {
    // No tcp_from_cam: the camera is not on the flange.
  } else if (options.tcp_from_cam_file.empty()) {
    yaml << "tcp_from_cam: " << YamlTransform(scenario.tcp_from_cam_estimate) << "\n";
  } else {
    yaml << "tcp_from_cam: " << options.tcp_from_cam_file << "  # a hand-eye result\n";
  }
  {
    // What a careful user states: the arm's datasheet accuracy, the rig's build tolerance (of a
    // rig of several boards) and the hand-eye's error (of a tcp_from_cam written above, not of a
    // hand-eye result, which carries its own standard deviations): here the sigmas the simulation
    // drew from. A sigma of 0 (a perfect rig, say) is left out: a prior cannot be exact, and the
    // default stands in.
    const ScenarioOptions& s = options.scenario;
    std::vector<std::pair<const char*, double>> budget;
    if (!s.fixed_cameras) {
      budget.push_back({"robot_accuracy_mm", 1e3 * s.robot.accuracy_sigma_m});
      budget.push_back({"robot_accuracy_deg", s.robot.accuracy_sigma_deg});
    }
    if (scenario.rig_nominal.boards.size() > 1) {
      budget.push_back({"rig_build_mm", 1e3 * s.rig_build_sigma_m});
      budget.push_back({"rig_build_deg", s.rig_build_sigma_deg});
    }
    if (!scenario.eye_to_hand && !s.fixed_cameras && options.tcp_from_cam_file.empty()) {
      budget.push_back({"handeye_mm", 1e3 * s.handeye_error_sigma_m});
      budget.push_back({"handeye_deg", s.handeye_error_sigma_deg});
    }
    std::string entries;
    for (const auto& [key, value] : budget) {
      if (value <= 0) continue;
      std::ostringstream entry;
      entry << (entries.empty() ? "" : ", ") << key << ": " << value;
      entries += entry.str();
    }
    if (!entries.empty()) {
      yaml << "# The error budget the bundle and the hand-eye refinement weigh their priors by "
              "(1-sigma per axis).\n"
           << "uncertainty: {" << entries << "}\n";
    }
  }
  return yaml.str();
}

std::string TruthJson(const Scenario& scenario, const SimulateOptions& options) {
  const SimCalibration recorded = RecordedCalibration(scenario, options);
  json views = json::array();
  for (const ScenarioView& view : scenario.views) {
    views.push_back({{"file", ViewStem(scenario, view)},
                     {"camera", view.camera},
                     {"take", view.take},
                     {"board", scenario.rig_true.boards[static_cast<size_t>(view.board)].name},
                     {"base_from_tcp", RigidToJson(view.base_from_tcp_true)},
                     {"base_from_tcp_reported", RigidToJson(view.base_from_tcp_reported)},
                     {"base_from_cam", RigidToJson(view.base_from_cam_true)}});
  }
  json boards = json::object();
  for (size_t b = 0; b < scenario.rig_true.boards.size(); ++b) {
    const BoardSpec& board = scenario.rig_true.boards[b];
    json corners = json::object();
    for (int label = board.first_marker_id * 4; label < board.EndMarkerId() * 4; ++label) {
      const Eigen::Vector3d x_in_base =
          scenario.base_from_rig * scenario.rig_true.MarkerCornerInRig(static_cast<int>(b), label);
      corners[std::to_string(label)] = {x_in_base.x(), x_in_base.y(), x_in_base.z()};
    }
    boards[board.name] = {
        {"rig_from_board", RigidToJson(board.rig_from_board)},
        {"rig_from_board_nominal", RigidToJson(scenario.rig_nominal.boards[b].rig_from_board)},
        {"corners_in_base", corners}};
  }
  if (scenario.eye_to_hand) {
    // The board moves with the flange: no fixed board corners in the base frame.
    return json({{"scenario", scenario.name},
                 {"seed", options.scenario.seed},
                 {"configuration", "eye_to_hand"},
                 {"base_from_cam", RigidToJson(scenario.base_from_cam_fixed)},
                 {"tcp_from_board", RigidToJson(scenario.tcp_from_board_true)},
                 {"depth_scale_bias", options.noise ? scenario.camera.depth_scale_bias : 0.0},
                 {"views", views}})
               .dump(1) +
           "\n";
  }
  // Fixed cameras: each position's unit's bias and recorded colour intrinsics (null otherwise:
  // one unit).
  json per_camera_bias, per_camera_color;
  if (options.scenario.fixed_cameras) {
    for (const ScenarioView& view : scenario.views) {
      const std::string camera = std::to_string(view.camera);
      per_camera_bias[camera] = options.noise ? scenario.DepthScaleBias(view.camera) : 0.0;
      per_camera_color[camera] =
          IntrinsicsToJson(RecordedCalibration(scenario, options, view.camera).color_intrinsics);
    }
  }
  const json truth = {{"scenario", scenario.name},
                      {"cell", options.scenario.cell},
                      {"fixed_cameras", options.scenario.fixed_cameras},
                      {"seed", options.scenario.seed},
                      {"noise", options.noise ? "d415" : "none"},
                      {"frames", options.frames},
                      {"tcp_from_cam", RigidToJson(scenario.tcp_from_cam_true)},
                      {"tcp_from_cam_estimate", RigidToJson(scenario.tcp_from_cam_estimate)},
                      {"base_from_rig", RigidToJson(scenario.base_from_rig)},
                      {"color_from_depth", RigidToJson(scenario.camera.color_from_depth)},
                      {"recorded_color_from_depth", RigidToJson(recorded.color_from_depth)},
                      {"intrinsics",
                       {{"color", IntrinsicsToJson(scenario.camera.color_intrinsics)},
                        {"depth", IntrinsicsToJson(scenario.camera.depth_intrinsics)},
                        {"recorded_color", IntrinsicsToJson(recorded.color_intrinsics)},
                        {"recorded_depth", IntrinsicsToJson(recorded.depth_intrinsics)}}},
                      {"depth_scale_bias", options.noise ? scenario.camera.depth_scale_bias : 0.0},
                      {"depth_scale_bias_per_camera", per_camera_bias},
                      {"recorded_color_intrinsics_per_camera", per_camera_color},
                      {"boards", boards},
                      {"views", views}};
  return truth.dump(1) + "\n";
}

// See the header: refuses a recorded dataset, removes an earlier simulation's rgbdcal.yaml and
// truth.json and the views this one will not write. Returns the number of views' files removed.
size_t ClearEarlierSimulation(const Scenario& scenario, const fs::path& out_dir,
                              const std::string& extension) {
  std::error_code ec;
  if (fs::exists(out_dir / "rgbdcal.yaml", ec) && !fs::exists(out_dir / "truth.json", ec)) {
    throw InputError(out_dir,
                     "holds a recorded dataset (rgbdcal.yaml, no truth.json); simulate into "
                     "another folder");
  }
  EnsureWritableDirectory(out_dir);
  RemoveEarlierOutput(out_dir / "rgbdcal.yaml");
  RemoveEarlierOutput(out_dir / "truth.json");
  std::set<std::string> written;
  for (const ScenarioView& view : scenario.views) written.insert(ViewStem(scenario, view));
  static const std::regex kSimulatedView(R"((cuboid|double|handeye)_\d+_\d+(\.(bag|mkv|txt))?)");
  size_t removed = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(out_dir)) {
    const std::string name = entry.path().filename().string();
    if (!std::regex_match(name, kSimulatedView)) continue;
    // A ROS 2 recording's folder, or a file; a view this simulation writes in the other kind
    // (a .bag where it writes a folder) goes too, or the dataset would hold the view twice.
    const bool is_folder = entry.is_directory(ec);
    if (is_folder ? !IsRosbag2Path(entry.path()) : !entry.is_regular_file(ec)) continue;
    const bool is_recording =
        is_folder || entry.path().extension() == ".bag" || entry.path().extension() == ".mkv";
    if (written.count(entry.path().stem().string()) &&
        (!is_recording ||
         (is_folder == extension.empty() && entry.path().extension() == extension))) {
      continue;
    }
    if (is_folder) {
      fs::remove_all(entry.path(), ec);
      if (ec)
        throw InputError(entry.path(),
                         "cannot remove an earlier simulation's view: " + ec.message());
    } else {
      RemoveEarlierOutput(entry.path());
    }
    ++removed;
  }
  return removed;
}

}  // namespace

std::string SimulateSummary::StaleNote() const {
  if (stale_files_removed == 0) return "";
  return ", removed " + std::to_string(stale_files_removed) +
         " files of views an earlier simulation left";
}

std::string RecordingExtension(RecordingFormat format) {
  if (IsRos2(format)) return "";
  return format == RecordingFormat::kK4a ? ".mkv" : ".bag";
}

std::optional<RecordingFormat> ParseRecordingFormat(const std::string& name) {
  if (name == "realsense") return RecordingFormat::kRealSense;
  if (name == "ros") return RecordingFormat::kRos;
  if (name == "ros-aligned") return RecordingFormat::kRosAligned;
  if (name == "ros2") return RecordingFormat::kRos2;
  if (name == "ros2-sqlite") return RecordingFormat::kRos2Sqlite;
  if (name == "k4a") return RecordingFormat::kK4a;
  return std::nullopt;
}

void SimulateOptions::Check() const {
  scenario.Check();
  if (frames < 1 || frames > 300) throw InputError("--frames must be between 1 and 300");
  const bool ros = recording != RecordingFormat::kRealSense && recording != RecordingFormat::kK4a;
  if (scenario.fixed_cameras && (robot_poses_from_tf || !tcp_from_cam_file.empty())) {
    throw InputError("--fixed-cameras has no robot: no --robot-poses tf, no --tcp-from-cam");
  }
  if (robot_poses_from_tf && !ros) {
    throw InputError(
        "--robot-poses tf needs a ROS --recording (ros, ros-aligned, ros2 or ros2-sqlite; an SDK "
        "or Azure Kinect recording holds no tf)");
  }
  if (recording == RecordingFormat::kK4a) {
    const int dw = scenario.DepthWidth(), dh = scenario.DepthHeight();
    if (K4aDepthModeOfSize(dw, dh).empty()) {
      throw InputError(
          "--recording k4a needs an Azure Kinect depth mode's --depth-size (640x576, "
          "320x288, 512x512 or 1024x1024), not " +
          std::to_string(dw) + "x" + std::to_string(dh));
    }
    if (!IsK4aColorSize(scenario.width, scenario.height)) {
      throw InputError(
          "--recording k4a needs an Azure Kinect colour --size (1280x720, 1920x1080, "
          "2560x1440, 2048x1536, 3840x2160 or 4096x3072)");
    }
  }
  if (threads < 0) throw InputError("--threads must be >= 0");
  // What each recording can state: an SDK recording has no rational lens; a ROS camera_info and an
  // Azure Kinect's calibration have no inverse Brown-Conrady.
  for (const auto& [flag, lens] : {std::pair{"--color-lens", &scenario.color_lens},
                                   std::pair{"--depth-lens", &scenario.depth_lens}}) {
    if (!lens->recorded || !lens->HasDistortion()) continue;
    const std::string f = flag;
    if (lens->model == DistortionModel::kRationalPolynomial &&
        recording == RecordingFormat::kRealSense) {
      throw InputError(f + "-model rational_polynomial " + f +
                       "-recorded needs a ROS --recording (the RealSense SDK's format has no "
                       "rational lens model)");
    }
    if (lens->model == DistortionModel::kInverseBrownConrady &&
        recording != RecordingFormat::kRealSense) {
      throw InputError(f + "-recorded with a ROS or k4a --recording needs " + f +
                       "-model brown_conrady or rational_polynomial (camera_info and the Azure "
                       "Kinect's calibration state OpenCV's lens models, not the SDK's inverse "
                       "Brown-Conrady)");
    }
  }
  if (color_transport != "raw" && color_transport != "jpeg" && color_transport != "png") {
    throw InputError("--color-transport must be raw, jpeg or png, not '" + color_transport + "'");
  }
  if (depth_transport != "raw" && depth_transport != "png" && depth_transport != "rvl") {
    throw InputError("--depth-transport must be raw, png or rvl, not '" + depth_transport + "'");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw InputError("--jpeg-quality must be between 1 and 100");
  }
  if (depth_encoding != "16UC1" && depth_encoding != "32FC1") {
    throw InputError("--depth-encoding must be 16UC1 or 32FC1, not '" + depth_encoding + "'");
  }
  if (depth_encoding == "32FC1" && depth_transport != "raw") {
    throw InputError(
        "--depth-encoding 32FC1 takes --depth-transport raw (compressedDepth quantises 32FC1, "
        "lossily)");
  }
  if (!ros && depth_encoding != "16UC1") {
    throw InputError(
        "--depth-encoding needs a ROS --recording (an SDK or Azure Kinect recording holds "
        "16-bit millimetres)");
  }
  if (!ros && (color_transport != "raw" || depth_transport != "raw")) {
    throw InputError(
        "--color-transport and --depth-transport need a ROS --recording (an SDK recording "
        "holds raw images, an Azure Kinect's MJPG colour)");
  }
}

std::string ViewStem(const Scenario& scenario, const ScenarioView& view) {
  return scenario.prefix + "_" + std::to_string(view.camera) + "_" + std::to_string(view.take);
}

SimulateSummary SimulateDataset(const SimulateOptions& options, const fs::path& out_dir) {
  options.Check();
  if (!options.tcp_from_cam_file.empty()) {
    // The dataset names the file (relative to its folder); evaluate would refuse it, so the
    // simulation does first.
    const fs::path file = fs::path(options.tcp_from_cam_file).is_absolute()
                              ? fs::path(options.tcp_from_cam_file)
                              : out_dir / options.tcp_from_cam_file;
    // The folder may not exist yet, so ".." is also taken lexically.
    std::error_code ec;
    if (!fs::is_regular_file(file, ec) && !fs::is_regular_file(file.lexically_normal(), ec)) {
      throw InputError(
          options.tcp_from_cam_file,
          "--tcp-from-cam: no such file (relative to the dataset folder " + out_dir.string() + ")");
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const Scenario scenario = BuildScenario(options.scenario);
  const size_t stale =
      ClearEarlierSimulation(scenario, out_dir, RecordingExtension(options.recording));
  Progress progress("simulate " + scenario.name, scenario.views.size(), options.progress);
  ParallelOptions parallel;
  parallel.num_threads = options.threads;
  const CameraRays rays{PixelRays(scenario.camera.depth_intrinsics),
                        PixelRays(scenario.camera.color_intrinsics)};
  ParallelFor(
      scenario.views.size(),
      [&](size_t i) {
        WriteView(scenario, rays, scenario.views[i], options, out_dir);
        progress.Advance();
      },
      parallel);
  progress.Finish();
  WriteFileAtomically(out_dir / "truth.json", TruthJson(scenario, options));
  // Last: a folder with rgbdcal.yaml is a complete dataset.
  WriteFileAtomically(out_dir / "rgbdcal.yaml", ConfigYaml(scenario, options));

  SimulateSummary summary;
  summary.views = scenario.views.size();
  // Recursively: a ROS 2 view is a folder.
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(out_dir)) {
    if (!entry.is_regular_file()) continue;
    ++summary.files;
    summary.bytes += entry.file_size();
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.stale_files_removed = stale;
  return summary;
}

}  // namespace rgbdcal::sim
