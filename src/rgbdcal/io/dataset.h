// Dataset folders (DESIGN.md "Dataset folder"; the layout `rgbdcal simulate` writes and the paper's
// program reads):
//
//   DATASET/rgbdcal.yaml               prefix, rig (the rig file's keys under `rig:`), tcp_from_cam
//   DATASET/<prefix>_<cam>_<take>.bag  recording of camera position <cam> in take (set) <take>
//   DATASET/<prefix>_<cam>_<take>.txt  ABB robtarget of the TCP for it
//   DATASET/truth.json                 simulator only: the exact truth
//
// rgbdcal.yaml:
//   prefix: cuboid                     # optional; default: the prefix the .bag files share
//   rig: {boards: [...], views: {...}} # as a rig file (target/rig_io.h); or `rig: FILE.yaml`
//   tcp_from_cam: {translation: [x, y, z], rotation_xyzw: [x, y, z, w]}   # metres; cam = colour
//   tcp_from_cam: handeye.yaml         # or: the output of `rgbdcal handeye --out`, relative path
//   configuration: eye_in_hand         # hand-eye datasets: eye_in_hand (default) or eye_to_hand
//   uncertainty: {robot_accuracy_mm: 0.15, robot_accuracy_deg: 0.015, rig_build_mm: 0.6,
//                 rig_build_deg: 0.12, handeye_mm: 0.4, handeye_deg: 0.03,
//                 color_focal_pct: 0.5, color_center_px: 2}   # optional, each key
//   color_intrinsics: handeye.yaml     # optional: the colour camera's intrinsics in place of the
//                                      # recordings' (`rgbdcal handeye --refine --intrinsics`), a
//                                      # JSON file as `detect --intrinsics` reads, or inline
//                                      # {width, height, fx, fy, cx, cy, model, coeffs}
//   color_intrinsics_per_camera: {0: cam0.yaml}  # optional: per camera position, first
//   world_camera: 0                    # a cell without a robot (fixed cameras): no tcp_from_cam
//                                      # and no robot poses; every pose is in this camera's
//                                      # colour frame
// Unknown keys are an error.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {

// The error budget the bundle weighs its priors by (`uncertainty:`; 1-sigma per axis): what the
// robot's absolute accuracy, the rig's build and the hand-eye calibration are good for. A key left
// out keeps the bundle's default (an ABB-class arm, a hand-built rig), except the hand-eye's: when
// tcp_from_cam names a hand-eye result, the parser fills them from its own standard deviations.
struct ErrorBudget {
  std::optional<double> robot_accuracy_m, robot_accuracy_deg;
  std::optional<double> rig_build_m, rig_build_deg;
  std::optional<double> handeye_m, handeye_deg;
  // The colour cameras' factory calibration (bundle-sets-intrinsics' prior): focal length,
  // relative (color_focal_pct / 100); principal point, px at 1280 px width.
  std::optional<double> color_focal, color_center_px;
};

struct DatasetConfig {
  std::string prefix;
  RigSpec rig;
  std::optional<Rigid3d> tcp_from_cam;
  std::filesystem::path tcp_from_cam_file;  // the hand-eye result it came from, if one
  // The colour intrinsics that hand-eye result estimated with tcp_from_cam (`handeye --refine
  // --intrinsics`), if it did. Not used unless color_intrinsics names them; evaluate warns when
  // they differ materially from the recordings'.
  std::optional<Intrinsics> tcp_from_cam_color_intrinsics;
  // Their standard deviations, when the result states them (fx, fy, cx, cy, px; k1, k2, p1, p2,
  // k3; zero: not stated, or held).
  Eigen::Vector4d tcp_from_cam_color_intrinsics_std = Eigen::Vector4d::Zero();
  std::array<double, 5> tcp_from_cam_color_distortion_std{};
  std::string configuration = "eye_in_hand";  // of a hand-eye dataset
  // How the robot pose files are written (`conventions: {robot_position_unit: mm | m,
  // robot_rotation: quaternion_wxyz | quaternion_xyzw | rotation_vector}`; default ABB's
  // robtarget: mm and w,x,y,z).
  RobTargetOptions robot_pose;
  // `robot_poses_from_tf: {base_frame: base_link, tcp_frame: tool0}`: each view's base_from_tcp
  // is read from its recording's own /tf (a ROS camera driver's bag recorded with the arm's tf), at
  // the stamp of the colour frame used, instead of from a robot pose file.
  struct TfFrames {
    std::string base_frame, tcp_frame;
  };
  std::optional<TfFrames> robot_poses_from_tf;
  ErrorBudget uncertainty;
  // The colour camera's intrinsics, when rgbdcal.yaml states them (a factory calibration can be
  // off), and where they came from (the file named, or rgbdcal.yaml itself).
  std::optional<Intrinsics> color_intrinsics;
  std::filesystem::path color_intrinsics_file;
  // `color_intrinsics_per_camera: {0: FILE, 3: {...}}`: one camera position's colour intrinsics
  // (each as color_intrinsics is given), before color_intrinsics and the recordings': in a cell of
  // fixed cameras each position is its own camera.
  struct StatedIntrinsics {
    Intrinsics intrinsics;
    std::filesystem::path file;  // where they came from
  };
  std::map<int, StatedIntrinsics> color_intrinsics_per_camera;
  // `world_camera: N`: a cell of fixed cameras without a robot. The world frame is camera N's
  // colour frame (the same in every set: the cameras stand still), the rig chain is anchored
  // there, and each position is its own camera unit.
  std::optional<int> world_camera;
};

// Throws InputError naming the file and key for a missing or malformed rgbdcal.yaml.
DatasetConfig ReadDatasetConfig(const std::filesystem::path& dataset_dir);
// The same from the text of `file` (which names the source in errors; `rig: FILE.yaml` is read
// relative to its folder).
DatasetConfig ParseDatasetConfig(std::string_view text, const std::filesystem::path& file);

// Colour intrinsics from a file: a YAML file's top-level color_intrinsics (`rgbdcal handeye
// --refine --intrinsics --out FILE.yaml`), else JSON as ReadColorIntrinsicsJson reads it
// (io/image_folder.h). Throws InputError naming the file.
Intrinsics ReadColorIntrinsicsFile(const std::filesystem::path& file);

// The colour intrinsics to use for `recording` of camera position `camera`, whose stream states
// `recorded`: the config's color_intrinsics_per_camera of that camera, else its color_intrinsics,
// else `recorded`. Throws InputError naming the recording when the stated ones are for another
// image size.
Intrinsics ColorIntrinsicsFor(const DatasetConfig& config, const Intrinsics& recorded,
                              const std::filesystem::path& recording, int camera);

struct DatasetView {
  int camera = 0;
  int take = 0;
  std::filesystem::path recording;   // the .bag
  std::filesystem::path robot_pose;  // the .txt; empty if missing
};

class RgbdSource;

// A view's base_from_tcp: from its recording's own tf at `timestamp_ms` (the stamp of the colour
// frame used) when the config has robot_poses_from_tf, else from its robot pose file; nullopt
// when it has neither. Throws InputError naming the file that cannot give it.
std::optional<Rigid3d> ReadRobotPose(const DatasetView& view, const DatasetConfig& config,
                                     const RgbdSource& source, double timestamp_ms);

struct DatasetSet {
  int take = 0;
  std::map<int, DatasetView> views;  // camera -> view
};

struct DatasetIndex {
  DatasetConfig config;
  std::vector<DatasetSet> sets;      // by take
  std::vector<std::string> ignored;  // files that look like views but do not fit the layout
};

// Lists the views of `dataset_dir` (files <prefix>_<cam>_<take>.bag, sorted by take and camera).
// Throws InputError if the folder or rgbdcal.yaml is missing or no view is found.
DatasetIndex IndexDataset(const std::filesystem::path& dataset_dir);

// truth.json of a simulated dataset, or nullopt if there is none.
struct DatasetTruth {
  Rigid3d tcp_from_cam;
  Rigid3d base_from_rig;
  // Per (take, camera): the true base_from_cam.
  std::map<std::pair<int, int>, Rigid3d> base_from_cam;
  // Per board name: label -> corner in the base frame.
  std::map<std::string, std::map<int, Eigen::Vector3d>> corners_in_base;
  // Per board name: the board's pose in the rig as built (when truth.json states it).
  std::map<std::string, Rigid3d> rig_from_board;
  // The colour camera's true intrinsics (truth.json's intrinsics.color, when it states them).
  std::optional<Intrinsics> color_intrinsics;
};
// Throws InputError naming truth.json if it is malformed.
std::optional<DatasetTruth> ReadDatasetTruth(const std::filesystem::path& dataset_dir);
DatasetTruth ParseDatasetTruth(std::string_view text, const std::filesystem::path& file);

}  // namespace rgbdcal
