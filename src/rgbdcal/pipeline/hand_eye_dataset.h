// Hand-eye calibration of a dataset: reading the pose pairs and running every method.
//
// Inputs:
//  - A hand-eye dataset folder (DESIGN.md layout, io/dataset.h): rgbdcal.yaml with a rig of one
//    board and optionally `configuration: eye_to_hand` (default eye_in_hand: the camera on the
//    flange; eye_to_hand: the camera fixed, the board on the flange), and per pose k = 1.. the
//    recording <prefix>_0_<k>.bag and the robtarget <prefix>_0_<k>.txt (base_from_tcp). The last
//    frame of each recording is detected (BoardDetector) and PnP gives cam_from_target
//    (= cam_from_board, the board frame of target/board.h). Views where the board is not found are
//    skipped with the reason.
//  - A pairs file (JSON, metres):
//      {"configuration": "eye_in_hand" | "eye_to_hand",
//       "pairs": [{"base_from_tcp": 4x4, "cam_from_target": 4x4}, ...]}
//    each 4x4 a list of four rows, or the same with two parallel lists at the top level,
//    "base_from_tcp": [4x4, ...] and "cam_from_target": [4x4, ...]. Converting from other tools:
//    OpenCV calibrateHandEye's (R, t)_gripper2base is base_from_tcp and (R, t)_target2cam is
//    cam_from_target; ROS tf's lookupTransform(base, tool) is base_from_tcp and (camera, target)
//    cam_from_target; ABB robtargets are mm with quaternions w,x,y,z (io/robtarget.h).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rgbdcal/calib/hand_eye.h"
#include "rgbdcal/calib/hand_eye_refine.h"
#include "rgbdcal/calib/model_fit.h"
#include "rgbdcal/target/board_pose.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/util/parallel.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal {

// The method's key in outputs and on the command line: "horaud" (ours), "tsai", "park",
// "andreff", "daniilidis" (OpenCV's), "opencv_horaud" (OpenCV's Horaud, kept apart from ours).
const char* HandEyeMethodKey(HandEyeMethod method);
std::optional<HandEyeMethod> ParseHandEyeMethodKey(const std::string& key);

struct HandEyeView {
  std::string name;                             // file stem or "pairs[i]"
  bool used = false;                            // false: skipped, see reason
  std::string reason;                           // why skipped
  HandEyePose pose;                             // when used
  HandEyeCorners corners;                       // ChArUco corners (datasets only)
  double reprojection_rms_px = 0;               // of the PnP pose (datasets only)
  std::vector<std::string> recording_warnings;  // its recording's reader's (datasets only)
};

struct HandEyeData {
  HandEyeConfiguration configuration = HandEyeConfiguration::kEyeInHand;
  std::filesystem::path source;
  std::vector<HandEyeView> views;  // every view found, used or not
  bool has_corners = false;
  bool has_depth = false;  // the corners carry their depths (HandEyeDatasetOptions::depth)
  // The arm's accuracy the folder's rgbdcal.yaml states (`uncertainty:`), per-axis sigmas; the
  // refinement's robot-error priors take them in place of their defaults.
  std::optional<double> robot_accuracy_m, robot_accuracy_deg;

  std::vector<HandEyePose> Poses() const;       // of the used views
  std::vector<HandEyeCorners> Corners() const;  // of the used views
};

struct HandEyeDatasetOptions {
  DetectionOptions detection;
  PnpPoseOptions pnp;
  // Also each corner's depth (HandEyeCorners::depth_m, for the refinement's depth residuals): the
  // last frame's depth aligned to colour (colour-camera z), the median of the valid pixels within
  // 2 px of the corner.
  bool depth = false;
  ParallelOptions parallel;  // over views
  ProgressOptions progress;
  bool Check() const { return detection.Check() && pnp.Check() && parallel.Check(); }
};

// Throws InputError naming the file for: a missing folder or rgbdcal.yaml, a bad configuration or
// rig, a rig of more than one board, no recordings, a recording without its .txt, unreadable
// files.
HandEyeData ReadHandEyeDataset(const std::filesystem::path& dir,
                               const HandEyeDatasetOptions& options = {});

// Throws InputError naming `file` (and the pair) for: invalid JSON, a missing or unknown
// configuration, fewer than 3 pairs, a missing matrix, lists of different lengths, a matrix that
// is not 4x4 numbers, a NaN or Inf, a matrix that is not rigid (rotation orthonormal with
// det +1 within 1e-4, last row 0 0 0 1).
HandEyeData ReadHandEyePairsFile(const std::filesystem::path& file);
HandEyeData ParseHandEyePairsJson(std::string_view text, const std::filesystem::path& file = {});

struct HandEyeCalibrationOptions {
  std::vector<HandEyeMethod> methods = AllHandEyeMethods();
  bool refine = false;  // reprojection refinement with corners, else the pose refinement
  HandEyeOptions hand_eye;
  HandEyeRefineOptions refine_options;  // its configuration is taken from the data
};

struct HandEyeCalibration {
  HandEyeConfiguration configuration = HandEyeConfiguration::kEyeInHand;
  int poses = 0;
  std::vector<HandEyeResult> methods;  // one per requested method, in order
  // The successful closed form with the smallest AX = XB residual score
  // (translation_rms_mm + 10 * rotation_rms_deg); -1 if none succeeded.
  int best = -1;
  std::optional<HandEyeRefineResult> refined;
  // The reprojection refinement's model fit (calib/model_fit.h): its corners against each pose's
  // own board pose, its robot corrections against the arm's stated accuracy. A refuted one is
  // warned of.
  std::optional<ModelFit> model_fit;
  std::string refined_objective;      // "reprojection" or "poses"
  bool distortion_estimated = false;  // the refinement estimated the colour camera's lens too
  // The robot-error prior the reprojection refinement weighed each pose by (per-axis sigmas: the
  // data's stated accuracy, else the options'); 0 when it estimated no robot errors.
  double robot_prior_mm = 0, robot_prior_deg = 0;
  // Largest distance of any successful closed form from the best one (methods more than 10 mm
  // or 1 deg away are also named in the warnings).
  double spread_rotation_deg = 0;
  double spread_translation_mm = 0;
  std::vector<std::string> warnings;  // skipped views, degenerate motion, disagreeing poses, ...
};

HandEyeCalibration CalibrateHandEye(const HandEyeData& data,
                                    const HandEyeCalibrationOptions& options = {});

// {configuration, poses, methods: {horaud: {tcp_from_cam: 4x4, residuals...}, ..., refined:
// {...}}, best, spread, views, warnings}. Method keys are HandEyeMethodKey's.
nlohmann::json HandEyeCalibrationToJson(const HandEyeCalibration& calibration,
                                        const HandEyeData& data);
// The same content as YAML, with the chosen result (refined, else the best closed form) at the
// top level under tcp_from_cam / base_from_cam ({translation: [..], rotation_xyzw: [..]}).
std::string HandEyeCalibrationToYaml(const HandEyeCalibration& calibration,
                                     const HandEyeData& data);

}  // namespace rgbdcal
