// EvaluateDataset: the paper's evaluation (Esper et al. 2022, §2.4-2.7) of a dataset folder.
//
// For every view (in parallel): read the recording; run the depth filter chain over its frames (the
// temporal filter needs them) and keep the chosen frame raw and filtered; align depth to colour;
// detect the rig's boards on the (sharpened) colour image; label the marker corners and lift them
// to 3-D from the aligned depth; estimate the board's pose by PnP; read the robot pose. Then per
// set: place every view in the base frame by each method (tcp, the rig chain: cuboid or
// double-sided, and truth on simulated data), build each reference (paper, model, truth) and
// measure every view's labelled points against the reference of the face it sees, pairing by (face,
// label). A view that cannot be read marks its set incomplete; the rest is still evaluated and the
// reason is listed.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rgbdcal/depth/filter_chain.h"
#include "rgbdcal/eval/error_stats.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/target/labelled_corners.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal {

struct EvaluateOptions {
  // Methods: tcp, cuboid | double-sided (the rig chain; the name follows the rig), bundle,
  // bundle-depth, truth, the ICP baselines (icp-...). Empty: every method that applies to the
  // dataset, the ICP baselines only `with_icp` (they take seconds per set).
  std::vector<std::string> methods;
  bool with_icp = false;
  // References: paper, model, truth. Empty: every one that applies.
  std::vector<std::string> references;
  std::string filters = "both";  // on | off | both
  DepthFilterChainOptions filter_chain = DepthFilterChainOptions::Paper();
  CornerDepthMode labels = CornerDepthMode::kPaper;  // how corners get their 3-D point
  int frame = -1;                                    // frame used; -1 = the last
  double min_z_m = 0.4;  // the paper's pass-through on z (0.4 < z < 1.5 m)
  double max_z_m = 1.5;
  int threads = 0;
  ProgressOptions progress;

  void Check() const;  // throws InputError
};

// Errors of one labelled corner of one board, pooled over sets and cameras (mm).
struct CornerErrorSums {
  size_t pairs = 0;
  double sum_mm = 0;
  double sum_sq_mm2 = 0;
};

struct MethodReferenceStats {
  std::string method, reference, filters;  // filters: "on" / "off"
  std::vector<ErrorStats> per_set;         // same order as EvaluationResult::takes
  std::map<int, ErrorStats> per_camera;    // pooled over sets
  ErrorStats pooled;
  ErrorStats mean_of_sets;
  ErrorDistribution distribution;                             // pooled, for plots
  std::map<std::pair<int, int>, CornerErrorSums> per_corner;  // (board index, label) -> sums
};

// A method's pose of one view.
struct SetPose {
  int take = 0;
  int camera = 0;
  std::string method;
  Rigid3d base_from_cam;
};

struct PoseError {
  int take = 0;
  int camera = 0;
  std::string method;
  std::string filters;
  double rotation_deg = 0;
  double translation_mm = 0;
  // The pose error where it matters: RMS of how far the estimate moves the true corners of the
  // board this view sees (estimate * truth^-1 applied to them), mm; 0 without them. Unlike the
  // errors against the truth reference it holds no depth error, so it orders the methods even
  // when a unit's depth bias dominates those (see the README's evaluation section).
  double board_rms_mm = 0;
};

struct EvaluationResult {
  std::string dataset;     // the folder's name
  std::string rig_method;  // "cuboid" or "double-sided"
  std::vector<int> takes;  // evaluated sets
  std::vector<MethodReferenceStats> stats;
  std::vector<PoseError> pose_errors;
  std::vector<SetPose> poses;  // every method's base_from_cam of every view of every evaluated set
  std::vector<std::pair<std::string, std::string>> skipped;  // (file or set, reason)
  // What was evaluated but deserves a look: a camera the rig names that no set recorded, a
  // camera the rig does not name, two views with identical recordings.
  std::vector<std::string> warnings;
  std::map<std::string, double> timings_ms;  // per stage, summed over views; and "wall"
  nlohmann::json views;                      // per-view diagnostics
  nlohmann::json inputs;                     // files with sizes and hashes
  nlohmann::json config;                     // the effective options
  // Per set and camera, what the methods that estimate more than a pose report (bundle): pose
  // standard deviations and depth corrections.
  nlohmann::json estimates = nlohmann::json::array();
  // Which method to trust, without the truth: per set, camera and method the pose error predicted
  // at the corners of the view's board from the error budget (calib/pose_uncertainty.h),
  // {set, camera, method, board_rms_mm}; and per method over the views, `accuracy`:
  // {method, views, predicted_board_rms_mm (RMS), ranked, and with the truth actual_board_rms_mm
  // (RMS of pose_errors' board_rms_mm over the same views)}, ranked first, lowest predicted first.
  // A method is not ranked (ranked false, why_not_ranked) when it holds the recorded colour
  // intrinsics and a method that estimated them (color_intrinsics) found some camera's off
  // (recorded_intrinsics_off_cameras [...]): its expectation leaves that error out; or when the
  // model fits refute its expectation (model_fits).
  nlohmann::json predictions = nlohmann::json::array();
  nlohmann::json accuracy = nlohmann::json::array();
  // icp-multiway's pairwise registrations, per set (see IcpPair).
  nlohmann::json icp_pairs = nlohmann::json::array();
  // Views a method could not place, per set: {set, camera, method, file, reason}. Their corners
  // are missing from that method's statistics.
  nlohmann::json pose_failures = nlohmann::json::array();
  nlohmann::json boards;  // the rig's boards: size and every marker corner in the board frame
  // The rig as the bundle measured it (beyond the paper: a rig calibrated once with the robot
  // can then place cameras without one): each board's rig_from_board refined per set by the
  // bundle method (bundle-depth's when bundle did not run), averaged over the sets. The rig file
  // it would be (the dataset's rig with those poses), and per board {board, translation_m,
  // rotation_xyzw, moved_mm / moved_deg from the rig file, spread_mm / spread_deg over the sets
  // (RMS about the mean), and, when truth.json states the faces as built, error_mm / error_deg of
  // the estimate and nominal_error_mm / nominal_error_deg of the rig file}; `file`: where evaluate
  // and demo write the rig file, relative to their output folder. Empty when no method refined
  // the rig.
  std::optional<RigSpec> rig_as_built;
  nlohmann::json rig_as_built_json;
  // The colour intrinsics a method estimated (bundle-sets-intrinsics), per camera: {method,
  // camera, recorded, estimated (each {width, height, fx, fy, cx, cy, model, coeffs}), std_px
  // {fx, fy, cx, cy}, mahalanobis (the recorded fx, fy, cx, cy's distance from the estimate in its
  // covariance) and p_value (the chance of one as far or farther, were the recorded right),
  // recorded_off (that chance below 1e-6 and the difference material: a warning says so), file
  // (where evaluate writes the estimate, relative to its output folder), and, when truth.json
  // states them, truth_error_px and recorded_truth_error_px {fx, fy, cx, cy}}.
  nlohmann::json color_intrinsics = nlohmann::json::array();
  // Whether each bundle's model fits the data and its stated errors (calib/model_fit.h), per set
  // and method (set null: one bundle over the sets): {set, method, tested (else untested_why),
  // views, corners, reprojection_rms_px (the bundle's) and views_rms_px (each view's own board
  // pose's, over the same corners), chi2, dof, p_value, priors {robot, hand_eye, rig, intrinsics:
  // {chi2, components}}, misfit, pulled [kinds], refuted, hand_eye_moved_mm / _deg}. A method
  // refuted in at least half of its sets is warned of and not ranked in `accuracy`, nor are tcp
  // and the rig chain when it pulled the robot, hand-eye or rig errors their expectations use.
  nlohmann::json model_fits = nlohmann::json::array();
};

// Where evaluate writes camera `camera`'s colour intrinsics as `method` estimated them, relative to
// its output folder: EstimatedIntrinsicsPrefix(dataset, method) + "<camera>.json", i.e.
// intrinsics/<dataset>_<method>_cam<camera>.json.
std::string EstimatedIntrinsicsPrefix(const std::string& dataset, const std::string& method);
std::string EstimatedIntrinsicsFile(const std::string& dataset, const std::string& method,
                                    int camera);

// Throws InputError for a missing or malformed dataset (no rgbdcal.yaml, no recordings).
EvaluationResult EvaluateDataset(const std::filesystem::path& dataset_dir,
                                 const EvaluateOptions& options);

// results.json content for one or several datasets (schema in the README).
nlohmann::json ResultsJson(const std::vector<EvaluationResult>& results);

// The comparison with the paper's Tables 1-3 as text.
std::string FormatTables(const std::vector<EvaluationResult>& results);

}  // namespace rgbdcal
