// Writes a simulated scenario as a dataset folder (DESIGN.md "Dataset folder"):
//
//   OUT/rgbdcal.yaml               prefix, the rig as the rig file states it (nominal geometry),
//                                  tcp_from_cam (the hand-eye estimate: truth + calibration error)
//   OUT/<prefix>_<cam>_<take>.bag  RealSense recording (depth raw, not aligned, as the SDK
//                                  records), or a ROS camera driver's (SimulateOptions::recording;
//                                  ROS 2: the rosbag2 folder <prefix>_<cam>_<take>/)
//   OUT/<prefix>_<cam>_<take>.txt  ABB robtarget the controller reports for the view
//   OUT/truth.json                 the exact truth: true base_from_tcp, base_from_cam per view,
//                                  tcp_from_cam, base_from_rig, rig_from_board of every face as
//                                  built, and every labelled marker corner in the base frame
//
// Views render in parallel; every view's randomness is seeded from (seed, camera, take), so the
// files are byte-identical for the same options whatever the thread count.
//
// Into a folder that holds an earlier simulation: its rgbdcal.yaml and truth.json are removed
// first (the folder is a dataset again only when this one is complete), and so are its views that
// this simulation does not write (the simulator's prefixes: cuboid_, double_, handeye_), so that
// fewer sets after more do not leave the old ones to be evaluated with the new. A folder holding a
// recorded dataset (rgbdcal.yaml without truth.json) is refused.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "rgbdcal/sim/camera_model.h"
#include "rgbdcal/sim/renderer.h"
#include "rgbdcal/sim/scenario.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal::sim {

// How the views are recorded: as the RealSense SDK records (realsense-viewer, rs2::recorder), or as
// `rosbag record` of realsense-ros's topics (io/ros_camera_bag.h): raw depth with /tf_static, or
// depth the driver aligned to colour; or as `ros2 bag record` of realsense-ros 4's topics (raw
// depth, /camera/camera/...), a rosbag2 folder <prefix>_<cam>_<take>/ in MCAP (Iron and later)
// or SQLite (Humble). A driver's 16-bit depth is millimetres, so the ROS formats record 1 mm depth
// units even with --noise none.
enum class RecordingFormat { kRealSense, kRos, kRosAligned, kRos2, kRos2Sqlite, kK4a };
// "realsense", "ros", "ros-aligned", "ros2", "ros2-sqlite", "k4a" (an Azure Kinect's .mkv, as
// k4arecorder writes it); nullopt for anything else.
std::optional<RecordingFormat> ParseRecordingFormat(const std::string& name);
// The view's recording beside its stem: "" for a ROS 2 folder, ".mkv", or ".bag".
std::string RecordingExtension(RecordingFormat format);
inline bool IsRos2(RecordingFormat format) {
  return format == RecordingFormat::kRos2 || format == RecordingFormat::kRos2Sqlite;
}

struct SimulateOptions {
  ScenarioOptions scenario;
  int frames = 5;          // frames per recording (the paper's program used the 5th)
  bool noise = true;       // false: exact depth (--noise none), 0.1 mm depth units
  D415DepthOptions depth;  // baseline, bias and units are set from the scenario's camera
  ColorCameraOptions color;
  RadianceOptions radiance;
  int threads = 0;  // 0 = all cores
  ProgressOptions progress;
  // Non-empty: rgbdcal.yaml names this hand-eye result (`rgbdcal handeye --out`, a path relative
  // to the dataset folder) as its tcp_from_cam instead of the scenario's perturbed truth.
  std::string tcp_from_cam_file;
  RecordingFormat recording = RecordingFormat::kRealSense;
  // With a ROS format, the reported robot poses go into each recording's /tf (base_link -> tool0,
  // around every frame) as well. True: only there; rgbdcal.yaml then says robot_poses_from_tf and
  // no robot pose files are written.
  bool robot_poses_from_tf = false;
  // With a ROS format, the images as image_transport's plugins record them (RosCameraBagOptions):
  // colour "raw", "jpeg" or "png"; depth "raw", "png" or "rvl".
  std::string color_transport = "raw";
  std::string depth_transport = "raw";
  int jpeg_quality = 95;
  // With a ROS format: depth as "16UC1" millimetres (realsense-ros) or "32FC1" metres (Gazebo's
  // and ZED's drivers).
  std::string depth_encoding = "16UC1";

  void Check() const;  // throws InputError
};

struct SimulateSummary {
  size_t views = 0;
  size_t files = 0;
  uint64_t bytes = 0;
  double seconds = 0;
  size_t stale_files_removed = 0;  // views of an earlier simulation this one does not write
  // ", removed 34 files of views an earlier simulation left" or "".
  std::string StaleNote() const;
};

// Throws InputError if `out_dir` cannot be written or holds a recorded dataset.
SimulateSummary SimulateDataset(const SimulateOptions& options,
                                const std::filesystem::path& out_dir);

// "<prefix>_<cam>_<take>"
std::string ViewStem(const Scenario& scenario, const ScenarioView& view);

}  // namespace rgbdcal::sim
