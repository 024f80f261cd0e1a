// Standard exports of the camera poses an evaluation found (results.json's `poses`), written next
// to results.json so other tools can use them without reading our schema:
//  - extrinsics/<dataset>_<method>.json   base_from_cam per camera (translation_m, rotation_xyzw,
//                                          4x4 matrix), the mean over the evaluated sets
//  - extrinsics/<dataset>_<method>.yaml   the same as OpenCV FileStorage YAML (cv::FileStorage
//  reads
//                                          `base_from_cam_<K>` as a 4x4 CV_64F matrix)
//  - extrinsics/<dataset>_<method>_static_transforms.txt
//                                          one ROS `static_transform_publisher` argument line per
//                                          camera: x y z qx qy qz qw base cam_<K>
//  - extrinsics/<dataset>_<method>.urdf   a URDF snippet: link `base`, one fixed joint per camera
//                                          to link `cam_<K>` (origin xyz in m, rpy in rad)
// Frames: `base` is the robot base; `cam_<K>` is camera position K's colour camera in the optical
// convention (x right, y down, z forward), x_in_base = R * x_in_cam + t. Metres and radians. In a
// cell without a robot (rgbdcal.yaml's world_camera: N) the parent is `world`, camera N's colour
// frame, and the keys say world_from_cam.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

struct CameraExtrinsics {
  int camera = 0;
  Rigid3d base_from_cam;  // mean over the sets (rotation average, mean translation)
  int sets = 0;           // how many sets the mean is over
  double spread_mm = 0;   // largest translation of one set's pose from the mean
  double spread_deg = 0;  // largest rotation of one set's pose from the mean
};

struct ExtrinsicsExport {
  std::string dataset;
  std::string method;
  std::vector<CameraExtrinsics> cameras;  // by camera position
  // The frame the poses are in: "base" (the robot base) or, without a robot, "world".
  std::string parent_frame = "base";
  std::string parent_description = "the robot base";
};

// One export per (dataset, method) of results.json's `poses` (empty if it has none). Throws
// InputError if a pose entry is malformed.
std::vector<ExtrinsicsExport> ExtrinsicsFromResults(const nlohmann::json& results);

std::string ExtrinsicsJson(const ExtrinsicsExport& extrinsics);
std::string ExtrinsicsOpenCvYaml(const ExtrinsicsExport& extrinsics);
std::string StaticTransformArgs(const ExtrinsicsExport& extrinsics);
std::string UrdfSnippet(const ExtrinsicsExport& extrinsics);

// URDF's fixed-axis roll, pitch, yaw (R = Rz(yaw) * Ry(pitch) * Rx(roll)), radians; pitch in
// [-pi/2, pi/2].
Eigen::Vector3d RollPitchYaw(const Eigen::Matrix3d& rotation);

// Writes every export into results_dir/extrinsics/ (atomically) and returns the files written.
// The folder then holds the exports of these results only: files of the four kinds (.json, .yaml,
// .urdf, _static_transforms.txt) that earlier results left there, of a method or dataset these do
// not have, are removed; other files stay.
std::vector<std::filesystem::path> WriteExports(const nlohmann::json& results,
                                                const std::filesystem::path& results_dir);

}  // namespace rgbdcal
