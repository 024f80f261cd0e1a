// The paper's robot cell (paper §2; spec/paper.md), built as a simulated scene with exact truth.
//
// Frames: base = the robot base (z up, floor at z = 0); rig = the rig file's frame (the front
// board's); cam = the colour camera's optical frame (x right, y down, z forward), the frame in
// which aligned depth is deprojected and which tcp_from_cam refers to; depth = the depth (left IR)
// camera.
//
// Scenarios:
//  - paper-cuboid: the three-board cuboid (data/rigs/paper-cuboid.yaml) at a CHU-like pose; its
//    front face looks to the robot's left (-y), the back face to the right (+y), the top face up.
//    Six TCP poses, named and ordered as the paper's cameras: 0 Left/Front, 1 Left/Back, 2 Up/Back,
//    3 Up/Front, 4 Right/Front, 5 Right/Back ("Front" = +x); two per face, ~1 m from it, 15-35 deg
//    off its normal.
//  - paper-double-sided: the double-sided board tilted 35 deg up towards the left, so cameras 0-3
//    (left and up) see its front side and cameras 4-5 (right) its back side (the paper's Fig. 11).
//  - handeye: one board on a stand and N poses (default 30) looking at it from 0.55-0.9 m, up to 40
//    deg off its normal, with rolls of up to +-70 deg, at least 20 deg apart pairwise: well-spread
//    rotation axes for AX = XB.
// Every set re-visits the same taught poses (robot.h's error model); the rig stays where it is.
// With fixed cameras there is no robot, and nothing moves between sets.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/sim/camera_model.h"
#include "rgbdcal/sim/robot.h"
#include "rgbdcal/sim/scene.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal::sim {

// A stream's true lens: `coeffs` k1, k2, p1, p2, k3 (and k4, k5, k6 for kRationalPolynomial) of
// `model` (zero: none), and whether the recordings state it (otherwise they state zero
// coefficients of the stream's default model).
struct SimLens {
  DistortionModel model = DistortionModel::kBrownConrady;
  std::array<double, kLensCoefficients> coeffs{};
  bool recorded = false;

  bool HasDistortion() const;
  // Throws InputError naming `flag` (e.g. "--color-lens") for a model a simulated stream cannot
  // have, coefficients out of range (within [-1, 1]; [-10, 10] for a rational lens, whose
  // coefficients cancel), k4..k6 without the rational model, or a lens `camera` (the stream's
  // pinhole part) cannot invert over its image.
  void Check(const std::string& flag, const Intrinsics& camera) const;
};

struct ScenarioOptions {
  std::string scenario = "paper-cuboid";  // paper-cuboid | paper-double-sided | handeye
  int sets = 20;                          // takes per camera position
  int handeye_poses = 30;                 // poses of the handeye scenario
  // Of the handeye scenario: eye_in_hand (the camera on the flange) or eye_to_hand (the camera
  // fixed, the board on the flange).
  std::string configuration = "eye_in_hand";
  // The paper scenarios' camera positions: per-rig (taught to face each rig's boards, 20-32 deg off
  // their normals) or shared (one set of six for both rigs, as a cell whose job fixes them: the
  // cuboid's, and the double-sided pair tilted 45 deg where the cuboid stood, 36-45 deg off it).
  std::string cell = "per-rig";
  // A cell of fixed cameras without a robot (paper scenarios): one camera stands at each position,
  // off its taught pose by the arm's accuracy error (its mounting), and stays there in every set;
  // the dataset names camera 0 as its world (DatasetConfig::world_camera).
  bool fixed_cameras = false;
  // With fixed cameras, how far the rig is moved between sets (the cameras cannot move): from set 2
  // on it is turned uniformly within +-rig_move_deg about the vertical through its centre (a third
  // of that about the horizontal axes) and shifted within +-rig_move_m (a third of it vertically);
  // set 1 is where it stands. Zero: it stays. The simulator keeps the room and the rig where they
  // are and moves the cameras together by the inverse: the same views of the rig, with the room
  // moving along with it.
  double rig_move_deg = 10;
  double rig_move_m = 0.03;
  uint64_t seed = 1;
  int width = 1280;  // the colour stream's, and the depth stream's unless depth_width is set
  int height = 720;
  // The depth stream's size when it differs from the colour's (0: the same), e.g. 848x480 depth
  // with 1280x720 colour, as many recordings are made; the pipeline aligns one to the other.
  int depth_width = 0;
  int depth_height = 0;
  int DepthWidth() const { return depth_width > 0 ? depth_width : width; }
  int DepthHeight() const { return depth_height > 0 ? depth_height : height; }
  // A careful hand assembly puts each face within about 1 mm and 0.2 deg of its CAD pose: per-axis
  // sigmas of the true faces around the nominal geometry the rig file states (the front face
  // defines the rig frame and is exact).
  double rig_build_sigma_m = 0.0006;
  double rig_build_sigma_deg = 0.12;
  // The hand-eye estimate written to rgbdcal.yaml: the truth perturbed by a realistic calibration
  // error (per-axis sigmas).
  double handeye_error_sigma_m = 0.0004;
  double handeye_error_sigma_deg = 0.03;
  // Per-camera depth-scale bias: drawn once per scenario, N(0, sigma).
  double depth_scale_bias_sigma = 0.002;
  // The factory calibration the recordings carry need not be the camera's exact geometry:
  // per-stream focal lengths (relative sigma), principal points (px, at 1280 px width) and the
  // depth-to-colour extrinsics may deviate from the truth the renderer uses, so that pose
  // estimation from colour (PnP) disagrees with the depth as on a real unit. Drawn once per
  // scenario from a stream of its own; only with --noise d415. Off by default: a Monte Carlo with
  // 0.2 %, 1 px, 0.2 mm, 0.03 deg raised the cuboid chain's camera-centre error from 2.7 to 5.2 mm
  // but left its corner RMSE against the truth level with the TCP method's (see the README's
  // simulator section).
  double calibration_focal_sigma = 0;
  double calibration_center_sigma_px = 0;
  double calibration_extrinsics_sigma_m = 0;
  double calibration_extrinsics_sigma_deg = 0;
  // Which streams' intrinsics carry the focal and principal point errors: "both", "color" or
  // "depth" (the draws are the same whichever: a seed's colour error is the same alone or not).
  std::string calibration_streams = "both";
  // The colour lens: a D415's colour stream states zero coefficients of its inverse Brown-Conrady
  // model, though its lens has some (about 1 px at the image's extremes, by the SDK's
  // maintainers). Azure Kinect and Orbbec Femto state rational_polynomial lenses (only a ROS
  // recording can).
  SimLens color_lens{DistortionModel::kInverseBrownConrady};
  // The depth camera's lens: a D415's depth is rectified (Brown-Conrady, zero); a time-of-flight
  // camera's (Azure Kinect, Femto) is not, and its driver states a rational_polynomial lens.
  SimLens depth_lens{DistortionModel::kBrownConrady};
  RobotErrorOptions robot;

  // Throws InputError for an unknown scenario or out-of-range values.
  void Check() const;
};

// The simulated D415 unit (one camera on the flange, as in the paper).
struct SimCamera {
  Intrinsics depth_intrinsics;  // left IR imager: Brown-Conrady with zero coefficients, or the lens
  Intrinsics color_intrinsics;  // Inverse Brown-Conrady with zero coefficients, or the lens
  Rigid3d color_from_depth;
  double baseline_m = 0.055;
  double depth_scale_bias = 0;
  Rigid3d cam_from_depth() const { return color_from_depth; }
};

// What the recordings say about the unit (its factory calibration): SimCamera's geometry with the
// calibration error of ScenarioOptions.
struct SimCalibration {
  Intrinsics depth_intrinsics;
  Intrinsics color_intrinsics;
  Rigid3d color_from_depth;
};

struct ScenarioView {
  int camera = 0;  // position index (the <cam> of the file name)
  int take = 1;    // set number, from 1 (the <take>)
  int board = 0;   // index into the rig's boards of the face this position sees by design
  Rigid3d base_from_tcp_true;
  Rigid3d base_from_tcp_reported;  // what the robtarget file says
  Rigid3d base_from_cam_true;      // colour camera
  // Where the renderer puts the camera in the scene: base_from_cam_true, but for eye-to-hand,
  // where the board moves with the flange and the scene holds it still, its pose relative to it.
  Rigid3d scene_from_cam_true;
};

struct Scenario {
  std::string name;
  std::string prefix;   // file name prefix: <prefix>_<cam>_<take>
  RigSpec rig_nominal;  // what the rig file (and so every method) uses
  RigSpec rig_true;     // as built
  Rigid3d base_from_rig;
  Rigid3d tcp_from_cam_true;      // the paper's hand-eye result
  Rigid3d tcp_from_cam_estimate;  // the truth with a calibration error, for rgbdcal.yaml
  bool eye_to_hand = false;  // handeye scenario only: then the two below hold, not tcp_from_cam
  Rigid3d base_from_cam_fixed;
  Rigid3d tcp_from_board_true;
  SimCamera camera;            // the truth: what the renderer uses
  SimCalibration calibration;  // what the recordings carry (with --noise d415)
  // Fixed cameras: each position is a unit of its own, with its own depth-scale bias and factory
  // calibration (camera 0's are camera.depth_scale_bias and calibration); their true geometry is
  // camera's.
  std::map<int, double> depth_scale_bias_of_camera;
  std::map<int, SimCalibration> calibration_of_camera;
  double DepthScaleBias(int camera_position) const {
    const auto own = depth_scale_bias_of_camera.find(camera_position);
    return own != depth_scale_bias_of_camera.end() ? own->second : camera.depth_scale_bias;
  }
  const SimCalibration& CalibrationOf(int camera_position) const {
    const auto own = calibration_of_camera.find(camera_position);
    return own != calibration_of_camera.end() ? own->second : calibration;
  }
  Scene scene;
  std::vector<ScenarioView> views;  // camera-major within each take: take 1 cams 0..5, take 2, ...
};

// Builds the cell, the poses and the truth. Deterministic in options.seed.
Scenario BuildScenario(const ScenarioOptions& options);

// The paper's tcp_from_cam (§2.7): Translation(-0.050, -0.04418, 0.078) * RotX(90.918 deg) *
// RotY(1.1774 deg) * RotZ(0.4859 deg).
Rigid3d PaperTcpFromCam();

}  // namespace rgbdcal::sim
