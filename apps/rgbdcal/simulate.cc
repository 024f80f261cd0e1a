// rgbdcal simulate --scenario S --out DIR: the paper's cell as RealSense recordings with exact
// truth.
#include <algorithm>
#include <cstdio>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {

CommandAction SetupSimulate(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    sim::SimulateOptions options;
    std::string out;
    std::string size = "1280x720";
    std::string depth_size;
    std::string noise = "d415";
    std::string recording = "realsense";
    std::string robot_poses = "file";
    std::string color_lens;
    std::string color_lens_model = "inverse_brown_conrady";
    std::string depth_lens;
    std::string depth_lens_model = "brown_conrady";
    double rig_build_mm = 0, handeye_error_mm = 0, robot_accuracy_mm = 0, rig_move_mm = 0;
  };
  auto state = std::make_shared<State>();
  app.add_option("--scenario", state->options.scenario.scenario,
                 "paper-cuboid | paper-double-sided | handeye")
      ->required();
  app.add_option("-o,--out", state->out, "Dataset folder to write (created if needed)")->required();
  app.add_option("--sets", state->options.scenario.sets, "Takes per camera position (default 20)");
  app.add_option("--frames", state->options.frames, "Frames per recording (default 5)");
  app.add_option("--seed", state->options.scenario.seed, "Random seed; same seed, same files")
      ->check(NonNegative());
  app.add_option("--size", state->size, "Colour and depth resolution WxH (default 1280x720)");
  app.add_option("--depth-size", state->depth_size,
                 "Depth resolution WxH when it differs from --size (e.g. 848x480 with 1280x720 "
                 "colour)");
  app.add_option("--noise", state->noise, "d415 (default) or none (exact depth)");
  app.add_option("--recording", state->recording,
                 "realsense (default: as the SDK records), ros (rosbag record of realsense-ros's "
                 "colour, raw depth and /tf_static), ros-aligned (its depth aligned to colour), "
                 "ros2 (ros2 bag record of realsense-ros 4's topics: a rosbag2 folder per view, "
                 "MCAP), ros2-sqlite (the same in Humble's SQLite storage) or k4a (as an Azure "
                 "Kinect's k4arecorder writes: a .mkv per view; --depth-size 640x576 unless set); "
                 "the ros and k4a formats record depth in millimetres");
  app.add_option("--color-transport", state->options.color_transport,
                 "ros formats: raw (default: sensor_msgs/Image), jpeg or png (as image_transport's "
                 "compressed plugin records it, on .../image_raw/compressed)");
  app.add_option("--depth-transport", state->options.depth_transport,
                 "ros formats: raw (default), png or rvl (as the compressedDepth plugin records "
                 "it, on .../compressedDepth; both lossless)");
  app.add_option("--jpeg-quality", state->options.jpeg_quality,
                 "--color-transport jpeg: quality 1-100 (default 95, ROS 2's; ROS 1's is 80)");
  app.add_option("--depth-encoding", state->options.depth_encoding,
                 "ros formats: 16UC1 (default: millimetres, as realsense-ros) or 32FC1 (metres, "
                 "NaN where there is none, as Gazebo's and ZED's drivers)");
  app.add_option("--robot-poses", state->robot_poses,
                 "file (default: a robot pose file beside each recording) or tf (ros formats: "
                 "only in each recording's /tf, base_link -> tool0)");
  app.add_flag("--fixed-cameras", state->options.scenario.fixed_cameras,
               "Paper scenarios: no robot, a fixed camera at each position (off its taught pose "
               "by a mounting error, the same in every set); no robot pose files, and "
               "rgbdcal.yaml says world_camera: 0 (every pose in camera 0's frame)");
  app.add_option(
      "--cell", state->options.scenario.cell,
      "Paper scenarios' camera positions: per-rig (default; taught to face each rig) or "
      "shared (the cuboid's six for both rigs, the double-sided pair tilted 45 deg where "
      "the cuboid stood)");
  app.add_option("--configuration", state->options.scenario.configuration,
                 "handeye scenario: eye_in_hand (default; the camera on the flange) or "
                 "eye_to_hand (the camera fixed, the board on the flange)");
  app.add_option("--poses", state->options.scenario.handeye_poses,
                 "Robot poses of the handeye scenario (default 30)");
  // The error budget (per-axis sigmas), for Monte Carlo studies; defaults as documented in
  // sim/scenario.h and sim/robot.h.
  sim::ScenarioOptions& scenario = state->options.scenario;
  state->rig_build_mm = scenario.rig_build_sigma_m * 1e3;
  state->handeye_error_mm = scenario.handeye_error_sigma_m * 1e3;
  state->robot_accuracy_mm = scenario.robot.accuracy_sigma_m * 1e3;
  state->rig_move_mm = scenario.rig_move_m * 1e3;
  app.add_option("--rig-move-deg", scenario.rig_move_deg,
                 "--fixed-cameras: the rig is turned between sets within +-this about the "
                 "vertical through its centre (a third of it about the horizontal axes)")
      ->capture_default_str();
  app.add_option("--rig-move-mm", state->rig_move_mm,
                 "--fixed-cameras: ... and shifted within +-this (a third of it vertically)")
      ->capture_default_str();
  app.add_option("--rig-build-mm", state->rig_build_mm,
                 "Rig build error: per-axis sigma of each face's offset from the rig file, mm")
      ->capture_default_str();
  app.add_option("--rig-build-deg", scenario.rig_build_sigma_deg,
                 "Rig build error: per-axis sigma of each face's rotation, degrees")
      ->capture_default_str();
  app.add_option("--handeye-error-mm", state->handeye_error_mm,
                 "Error of the tcp_from_cam written to rgbdcal.yaml: per-axis sigma, mm")
      ->capture_default_str();
  app.add_option("--handeye-error-deg", scenario.handeye_error_sigma_deg,
                 "Error of the tcp_from_cam written to rgbdcal.yaml: per-axis sigma, degrees")
      ->capture_default_str();
  app.add_option("--tcp-from-cam", state->options.tcp_from_cam_file,
                 "Name this hand-eye result (rgbdcal handeye --out; relative to the dataset "
                 "folder) as rgbdcal.yaml's tcp_from_cam instead of the perturbed truth");
  app.add_option("--robot-accuracy-mm", state->robot_accuracy_mm,
                 "Robot absolute accuracy: per-axis sigma of the reported TCP position, mm")
      ->capture_default_str();
  app.add_option("--robot-accuracy-deg", scenario.robot.accuracy_sigma_deg,
                 "Robot absolute accuracy: per-axis sigma of the reported TCP rotation, degrees")
      ->capture_default_str();
  app.add_option("--depth-bias", scenario.depth_scale_bias_sigma,
                 "Sigma of the camera's depth-scale bias (fraction: 0.002 = 0.2 %)")
      ->capture_default_str();
  app.add_option("--calibration-focal", scenario.calibration_focal_sigma,
                 "Factory calibration error the recordings carry: relative sigma of each focal "
                 "length (e.g. 0.002 = 0.2 %)")
      ->capture_default_str();
  app.add_option("--calibration-center-px", scenario.calibration_center_sigma_px,
                 "Factory calibration error: sigma of each principal point coordinate, px")
      ->capture_default_str();
  app.add_option("--calibration-streams", scenario.calibration_streams,
                 "Streams whose intrinsics carry those errors: both, color or depth")
      ->capture_default_str();
  app.add_option("--color-lens", state->color_lens,
                 "The colour lens's true distortion K1,K2[,P1,P2[,K3[,K4,K5,K6]]] "
                 "(--color-lens-model's coefficients); the recordings state zero coefficients, "
                 "as a D415's do, unless --color-lens-recorded");
  app.add_option("--color-lens-model", state->color_lens_model,
                 "The colour lens's model: inverse_brown_conrady (a D415's), brown_conrady "
                 "(OpenCV's plumb_bob) or rational_polynomial (an Azure Kinect's or Orbbec "
                 "Femto's; K4..K6 too)")
      ->capture_default_str();
  app.add_flag("--color-lens-recorded", scenario.color_lens.recorded,
               "The recordings state the --color-lens coefficients");
  app.add_option("--depth-lens", state->depth_lens,
                 "The depth camera's true distortion K1,K2[,P1,P2[,K3[,K4,K5,K6]]] (a D415's depth "
                 "is rectified: none); the recordings state it only with --depth-lens-recorded");
  app.add_option("--depth-lens-model", state->depth_lens_model,
                 "The depth lens's model: brown_conrady or rational_polynomial (a time-of-flight "
                 "camera's, whose depth is not rectified)")
      ->capture_default_str();
  app.add_flag("--depth-lens-recorded", scenario.depth_lens.recorded,
               "The recordings state the --depth-lens coefficients");
  return [state, &globals] {
    state->options.scenario.rig_build_sigma_m = state->rig_build_mm * 1e-3;
    state->options.scenario.handeye_error_sigma_m = state->handeye_error_mm * 1e-3;
    state->options.scenario.robot.accuracy_sigma_m = state->robot_accuracy_mm * 1e-3;
    state->options.scenario.rig_move_m = state->rig_move_mm * 1e-3;
    const auto parse_size = [](const std::string& flag, const std::string& text, int* width,
                               int* height) {
      static const std::regex kSize(R"((\d{1,5})x(\d{1,5}))");
      std::smatch match;
      if (!std::regex_match(text, match, kSize)) {
        throw InputError(flag + " must be WxH, e.g. 1280x720, not '" + text + "'");
      }
      *width = std::stoi(match[1]);
      *height = std::stoi(match[2]);
    };
    parse_size("--size", state->size, &state->options.scenario.width,
               &state->options.scenario.height);
    if (!state->depth_size.empty()) {
      parse_size("--depth-size", state->depth_size, &state->options.scenario.depth_width,
                 &state->options.scenario.depth_height);
    }
    // K1,K2[,P1,P2[,K3[,K4,K5,K6]]]: 2 to 8 numbers, the rest zero; the model in our spelling.
    const auto parse_lens = [](const std::string& flag, const std::string& model,
                               const std::string& text, const std::string& models,
                               sim::SimLens* lens) {
      const std::optional<DistortionModel> parsed = ParseDistortionModel(model);
      if (!parsed || model != DistortionModelName(*parsed)) {
        throw InputError(flag + "-model must be " + models + ", not '" + model + "'");
      }
      lens->model = *parsed;
      if (text.empty()) return;
      static const std::regex kNumber(R"(\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*)");
      std::vector<std::string> fields;
      std::string field;
      std::istringstream in(text + ",");
      while (std::getline(in, field, ',')) fields.push_back(field);
      const bool numbers = std::all_of(fields.begin(), fields.end(), [](const std::string& f) {
        return std::regex_match(f, kNumber);
      });
      if (fields.size() < 2 || fields.size() > 8 || !numbers) {
        throw InputError(flag + " must be K1,K2[,P1,P2[,K3[,K4,K5,K6]]] (2 to 8 numbers), not '" +
                         text + "'");
      }
      for (size_t i = 0; i < fields.size(); ++i) lens->coeffs[i] = std::stod(fields[i]);
    };
    parse_lens("--color-lens", state->color_lens_model, state->color_lens,
               "inverse_brown_conrady, brown_conrady or rational_polynomial",
               &state->options.scenario.color_lens);
    parse_lens("--depth-lens", state->depth_lens_model, state->depth_lens,
               "brown_conrady or rational_polynomial", &state->options.scenario.depth_lens);
    if (state->noise != "d415" && state->noise != "none") {
      throw InputError("--noise must be d415 or none, not '" + state->noise + "'");
    }
    state->options.noise = state->noise == "d415";
    const std::optional<sim::RecordingFormat> recording =
        sim::ParseRecordingFormat(state->recording);
    if (!recording) {
      throw InputError(
          "--recording must be realsense, ros, ros-aligned, ros2, ros2-sqlite or k4a, not '" +
          state->recording + "'");
    }
    state->options.recording = *recording;
    if (*recording == sim::RecordingFormat::kK4a && state->depth_size.empty()) {
      // The Azure Kinect's narrow field of view, unbinned: its default depth mode.
      state->options.scenario.depth_width = 640;
      state->options.scenario.depth_height = 576;
    }
    if (state->robot_poses != "file" && state->robot_poses != "tf") {
      throw InputError("--robot-poses must be file or tf, not '" + state->robot_poses + "'");
    }
    state->options.robot_poses_from_tf = state->robot_poses == "tf";
    state->options.threads = globals.threads;
    state->options.progress.enabled = !globals.quiet;
    const sim::SimulateSummary summary = sim::SimulateDataset(state->options, state->out);
    if (!globals.quiet) {
      std::fprintf(stderr, "simulate: %zu views, %zu files, %.1f MB in %s, %.1f s%s\n",
                   summary.views, summary.files, summary.bytes / 1e6, state->out.c_str(),
                   summary.seconds, summary.StaleNote().c_str());
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
