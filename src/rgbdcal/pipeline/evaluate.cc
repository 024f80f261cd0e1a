#include "rgbdcal/pipeline/evaluate.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <opencv2/core/version.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "rgbdcal/calib/pose_methods.h"
#include "rgbdcal/calib/pose_uncertainty.h"
#include "rgbdcal/depth/align.h"
#include "rgbdcal/eval/published.h"
#include "rgbdcal/eval/references.h"
#include "rgbdcal/geometry/rotation_averaging.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/pipeline/view_processing.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/board_pose.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"
#include "rgbdcal/util/progress.h"
#include "rgbdcal/util/statistics.h"
#include "rgbdcal/util/version.h"

namespace rgbdcal {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using internal::Clock;
using internal::MsSince;
using internal::ViewData;

double Distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm(); }

// PoseError::board_rms_mm: the pose error at the true corners of the view's board.
double BoardRmsMm(const Rigid3d& estimate, const Rigid3d& exact, int board, const RigSpec& rig,
                  const DatasetTruth& truth) {
  if (board < 0) return 0;
  const auto corners = truth.corners_in_base.find(rig.boards[static_cast<size_t>(board)].name);
  return corners == truth.corners_in_base.end()
             ? 0
             : PoseErrorAtPointsMm(estimate, exact, corners->second);
}

// printf into a string, for the messages' numbers.
template <typename... Args>
std::string Format(const char* format, Args... args) {
  char text[256];
  std::snprintf(text, sizeof(text), format, args...);
  return text;
}

// A bundle's model fit (calib/model_fit.h) as results.json's datasets[].model_fits[] entry.
json ModelFitJson(const ModelFit& fit, const std::string& method, const json& set) {
  json entry = {{"set", set}, {"method", method}};
  entry.update(internal::ModelFitToJson(fit));
  return entry;
}

// Per method, from its model fits (datasets[].model_fits): refuted when at least half of its
// tested fits are. Says so in a warning with what the data show, and returns the methods whose
// expected error that refutes, with why: the method itself, and where it pulled the stated
// robot, hand-eye or rig errors, tcp and the rig chain, whose expectations rest on them too.
std::map<std::string, std::string> ModelFitVerdicts(const DatasetConfig& config,
                                                    EvaluationResult* result) {
  struct Tally {
    int tested = 0, refuted = 0;
    std::vector<double> ratios, bundle_px, own_px, hand_eye_mm, hand_eye_deg;
    std::map<std::string, std::vector<double>> pulls;  // kind -> RMS pull in sigmas
    int misfits = 0;
  };
  std::map<std::string, Tally> tallies;
  std::vector<std::string> order;
  for (const json& fit : result->model_fits) {
    if (!fit["tested"].get<bool>()) continue;
    const std::string method = fit["method"];
    if (!tallies.count(method)) order.push_back(method);
    Tally& tally = tallies[method];
    ++tally.tested;
    if (!fit["refuted"].get<bool>()) continue;
    ++tally.refuted;
    tally.bundle_px.push_back(fit["reprojection_rms_px"]);
    tally.own_px.push_back(fit["views_rms_px"]);
    tally.ratios.push_back(tally.bundle_px.back() / tally.own_px.back());
    if (fit["misfit"].get<bool>()) ++tally.misfits;
    for (const json& kind : fit["pulled"]) {
      const json& prior = fit["priors"][kind.get<std::string>()];
      tally.pulls[kind].push_back(
          std::sqrt(prior["chi2"].get<double>() / prior["components"].get<double>()));
    }
    if (fit.contains("hand_eye_moved_mm")) {
      tally.hand_eye_mm.push_back(fit["hand_eye_moved_mm"]);
      tally.hand_eye_deg.push_back(fit["hand_eye_moved_deg"]);
    }
  }
  BundleOptions stated;
  internal::ApplyErrorBudget(config, &stated);
  const std::map<std::string, std::string> names = {{"robot", "the robot poses"},
                                                    {"hand_eye", "the hand-eye"},
                                                    {"rig", "the rig's faces"},
                                                    {"intrinsics", "the colour intrinsics"}};
  // What each kind of prior states, and its sigmas.
  const std::map<std::string, std::string> short_budgets = {
      {"robot", "the arm's stated accuracy"},
      {"hand_eye", "the hand-eye's stated accuracy"},
      {"rig", "the rig's stated build tolerance"},
      {"intrinsics", "the factory calibration's stated accuracy"}};
  std::map<std::string, std::string> budgets = short_budgets;
  budgets["robot"] += Format(" (%.3g mm, %.3g deg)", 1e3 * stated.robot_translation_sigma_m,
                             stated.robot_rotation_sigma_deg);
  budgets["hand_eye"] += Format(" (%.3g mm, %.3g deg)", 1e3 * stated.handeye_translation_sigma_m,
                                stated.handeye_rotation_sigma_deg);
  budgets["rig"] += Format(" (%.3g mm, %.3g deg)", 1e3 * stated.rig_translation_sigma_m,
                           stated.rig_rotation_sigma_deg);
  std::map<std::string, std::string> why;
  for (const std::string& method : order) {
    const Tally& tally = tallies[method];
    if (tally.refuted == 0 || 2 * tally.refuted < tally.tested) continue;
    std::string shows;
    if (tally.misfits > 0) {
      shows = Format(
          "its corners reproject %.3gx worse than each view alone fits them (%.3g against %.3g px "
          "RMS)",
          Median(tally.ratios), Median(tally.bundle_px), Median(tally.own_px));
    }
    for (const auto& [kind, pulls] : tally.pulls) {
      shows += (shows.empty() ? "it pulled " : "; it pulled ") + names.at(kind) +
               Format(" %.2g sigma (RMS) beyond ", Median(pulls)) + budgets.at(kind);
      if (kind == "hand_eye" && !tally.hand_eye_mm.empty()) {
        shows += Format(", moving it %.3g mm, %.3g deg", Median(tally.hand_eye_mm),
                        Median(tally.hand_eye_deg));
      }
    }
    const std::string sets = internal::NeedsFixedCameras(method)
                                 ? std::string("over the sets")
                                 : Format("in %d of %d sets", tally.refuted, tally.tested);
    result->warnings.push_back(
        method + ": its model does not fit the data " + sets + " (chance below 1e-6): " + shows +
        ". The colour intrinsics or the stated errors (uncertainty: in rgbdcal.yaml) are off" +
        (config.world_camera ? ""
                             : " (rgbdcal handeye --refine --intrinsics measures the intrinsics)") +
        "; its expected error assumes they are not, and it is not ranked");
    why[method] = "their model does not fit the data";
    for (const auto& [kind, pulls] : tally.pulls) {
      if (kind == "intrinsics") continue;
      std::vector<std::string> resting;
      if (kind != "rig") resting.push_back("tcp");
      resting.push_back("cuboid");
      resting.push_back("double-sided");
      for (const std::string& other : resting) {
        std::string& text = why[other];
        const std::string reason =
            "they rest on " + short_budgets.at(kind) + ", which the bundle's fit refutes";
        if (text.find(reason) == std::string::npos) text += (text.empty() ? "" : "; ") + reason;
      }
    }
  }
  return why;
}

// EvaluationResult::accuracy from its predictions and, when there is truth, its pose errors.
// `why_not_ranked`: methods whose expectation the model fits refute (ModelFitVerdicts).
json AccuracySummary(const EvaluationResult& result,
                     const std::map<std::string, std::string>& why_not_ranked) {
  std::map<std::tuple<std::string, int, int>, double> actual_mm;
  for (const PoseError& error : result.pose_errors) {
    actual_mm[{error.method, error.take, error.camera}] = error.board_rms_mm;
  }
  struct Sums {
    double predicted_sq = 0, actual_sq = 0;
    int views = 0, actual_views = 0;
  };
  std::map<std::string, Sums> sums;
  for (const json& prediction : result.predictions) {
    const std::string method = prediction["method"];
    Sums& s = sums[method];
    s.predicted_sq += std::pow(prediction["board_rms_mm"].get<double>(), 2);
    ++s.views;
    const auto actual = actual_mm.find({method, prediction["set"], prediction["camera"]});
    if (actual != actual_mm.end()) {
      s.actual_sq += actual->second * actual->second;
      ++s.actual_views;
    }
  }
  // A method's expectation assumes the colour intrinsics it lifts and places the corners with.
  // Where a method that estimated them found a camera's recorded ones off, the expectations of
  // the methods that hold the recorded ones are not to be ranked: their budget leaves out an
  // error the corners show (on a 6-set cell 0.2 % / 1 px off: bundle-sets expected 0.15 mm at the
  // corners, actual 2.76; bundle-sets-intrinsics 1.48 and 0.97).
  std::set<std::string> estimating;
  std::vector<int> refuted_cameras;
  for (const json& entry : result.color_intrinsics) {
    estimating.insert(entry["method"].get<std::string>());
    if (entry["recorded_off"].get<bool>()) refuted_cameras.push_back(entry["camera"]);
  }
  std::sort(refuted_cameras.begin(), refuted_cameras.end());
  refuted_cameras.erase(std::unique(refuted_cameras.begin(), refuted_cameras.end()),
                        refuted_cameras.end());
  std::string cameras;
  for (int camera : refuted_cameras)
    cameras += (cameras.empty() ? " " : ", ") + std::to_string(camera);
  const std::string intrinsics_why = "they hold the recorded colour intrinsics of camera" +
                                     std::string(refuted_cameras.size() == 1 ? "" : "s") + cameras +
                                     ", which " + (refuted_cameras.size() == 1 ? "its" : "their") +
                                     " corners refute";
  const auto why = [&](const std::string& method) {
    std::string text;
    if (!refuted_cameras.empty() && estimating.count(method) == 0) text = intrinsics_why;
    const auto fit = why_not_ranked.find(method);
    if (fit != why_not_ranked.end()) text += (text.empty() ? "" : "; ") + fit->second;
    return text;
  };
  const auto ranked = [&](const std::string& method) { return why(method).empty(); };
  // Ranked first, each part lowest predicted first.
  std::vector<std::tuple<bool, double, std::string>> order;
  for (const auto& [method, s] : sums)
    order.push_back({!ranked(method), std::sqrt(s.predicted_sq / s.views), method});
  std::sort(order.begin(), order.end());
  json out = json::array();
  for (const auto& [unranked, predicted_mm, method] : order) {
    const Sums& s = sums.at(method);
    json entry = {{"method", method},
                  {"views", s.views},
                  {"predicted_board_rms_mm", predicted_mm},
                  {"ranked", !unranked}};
    if (unranked) {
      entry["why_not_ranked"] = why(method);
      if (!refuted_cameras.empty() && estimating.count(method) == 0) {
        entry["recorded_intrinsics_off_cameras"] = refuted_cameras;
      }
    }
    if (s.actual_views == s.views) entry["actual_board_rms_mm"] = std::sqrt(s.actual_sq / s.views);
    out.push_back(entry);
  }
  return out;
}

// The rig's boards for per-corner plots: extent and every marker corner in the board frame (mm).
json BoardsJson(const RigSpec& rig) {
  json boards = json::array();
  for (const BoardSpec& board : rig.boards) {
    json labels = json::array(), x_mm = json::array(), y_mm = json::array();
    for (int label = board.first_marker_id * 4; label < board.EndMarkerId() * 4; ++label) {
      const Eigen::Vector3d corner = MarkerCornerInBoard(board, label);
      labels.push_back(label);
      x_mm.push_back(1e3 * corner.x());
      y_mm.push_back(1e3 * corner.y());
    }
    boards.push_back({{"name", board.name},
                      {"width_mm", 1e3 * board.width()},
                      {"height_mm", 1e3 * board.height()},
                      {"squares", {board.squares_x, board.squares_y}},
                      {"square_mm", 1e3 * board.square_length},
                      {"labels", labels},
                      {"x_mm", x_mm},
                      {"y_mm", y_mm}});
  }
  return boards;
}

// The rig as the bundle measured it, averaged over the sets (see EvaluationResult::rig_as_built).
void EstimateRigAsBuilt(const std::vector<std::string>& methods,
                        const std::vector<std::map<std::string, PoseMethodResult>>& set_poses,
                        const RigSpec& rig, const std::optional<DatasetTruth>& truth,
                        EvaluationResult* result) {
  std::string method;
  // bundle-sets sees the faces' build errors where the rig was moved; the others, by the robot.
  for (const char* candidate : {"bundle-sets", "bundle", "bundle-depth"}) {
    if (std::find(methods.begin(), methods.end(), candidate) != methods.end()) {
      method = candidate;
      break;
    }
  }
  if (method.empty()) return;
  std::vector<std::vector<Rigid3d>> per_board(rig.boards.size());
  for (const std::map<std::string, PoseMethodResult>& poses : set_poses) {
    const auto found = poses.find(method);
    if (found == poses.end() || found->second.rig_from_board.size() != rig.boards.size()) continue;
    for (size_t b = 0; b < rig.boards.size(); ++b) {
      per_board[b].push_back(found->second.rig_from_board[b]);
    }
  }
  if (per_board.empty() || per_board.front().empty()) return;
  RigSpec as_built = rig;
  json boards = json::array();
  for (size_t b = 0; b < rig.boards.size(); ++b) {
    const Rigid3d& nominal = rig.boards[b].rig_from_board;
    const Rigid3d mean = AverageRigid3d(per_board[b]);
    double spread_sq_m = 0, spread_sq_rad = 0;
    for (const Rigid3d& estimate : per_board[b]) {
      spread_sq_m += std::pow(TranslationDistance(estimate, mean), 2);
      spread_sq_rad += std::pow(RotationDistanceRad(estimate, mean), 2);
    }
    const double n = static_cast<double>(per_board[b].size());
    as_built.boards[b].rig_from_board = mean;
    const Eigen::Quaterniond q = mean.rotation;
    json entry = {
        {"board", rig.boards[b].name},
        {"translation_m", {mean.translation.x(), mean.translation.y(), mean.translation.z()}},
        {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}},
        {"moved_mm", 1e3 * TranslationDistance(mean, nominal)},
        {"moved_deg", RadToDeg(RotationDistanceRad(mean, nominal))},
        {"spread_mm", 1e3 * std::sqrt(spread_sq_m / n)},
        {"spread_deg", RadToDeg(std::sqrt(spread_sq_rad / n))}};
    if (truth) {
      const auto exact = truth->rig_from_board.find(rig.boards[b].name);
      if (exact != truth->rig_from_board.end()) {
        entry["error_mm"] = 1e3 * TranslationDistance(mean, exact->second);
        entry["error_deg"] = RadToDeg(RotationDistanceRad(mean, exact->second));
        entry["nominal_error_mm"] = 1e3 * TranslationDistance(nominal, exact->second);
        entry["nominal_error_deg"] = RadToDeg(RotationDistanceRad(nominal, exact->second));
      }
    }
    boards.push_back(entry);
  }
  result->rig_as_built = as_built;
  result->rig_as_built_json = {{"method", method},
                               {"sets", per_board.front().size()},
                               {"file", "rigs/" + result->dataset + ".yaml"},
                               {"boards", boards}};
}

// Below this chance the recorded colour intrinsics are taken to be off (about 5.9 standard
// deviations of one normal variable).
constexpr double kUnlikelyIntrinsics = 1e-6;

// What a method estimated of the cameras' colour intrinsics (EvaluationResult::color_intrinsics),
// and a warning for each camera whose recorded ones it finds off.
void AddColorIntrinsicsEstimates(const std::string& method,
                                 const std::map<int, EstimatedColorIntrinsics>& estimates,
                                 const std::optional<DatasetTruth>& truth,
                                 EvaluationResult* result) {
  const auto pinhole = [](const Intrinsics& k) { return Eigen::Vector4d(k.fx, k.fy, k.cx, k.cy); };
  const auto named = [](const Eigen::Vector4d& v) {
    return json{{"fx", v[0]}, {"fy", v[1]}, {"cx", v[2]}, {"cy", v[3]}};
  };
  for (const auto& [camera, estimate] : estimates) {
    // How far the recorded ones are from the estimate in its covariance (fx and fy move together:
    // a distance and a focal length trade), and how likely so far or farther by chance: the
    // chi-square distribution's tail with 4 degrees of freedom, exp(-d2/2) (1 + d2/2).
    const Eigen::Vector4d change = pinhole(estimate.recorded) - pinhole(estimate.estimated);
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(estimate.covariance);
    json distance = nullptr, p_value = nullptr;
    if (estimate.covariance.allFinite() && ldlt.info() == Eigen::Success && ldlt.isPositive() &&
        estimate.std_px.minCoeff() > 0) {
      const double d2 = change.dot(ldlt.solve(change));
      if (std::isfinite(d2) && d2 >= 0) {
        distance = std::sqrt(d2);
        p_value = std::exp(-d2 / 2) * (1 + d2 / 2);
      }
    }
    json entry = {{"method", method},
                  {"camera", camera},
                  {"recorded", IntrinsicsToJson(estimate.recorded)},
                  {"estimated", IntrinsicsToJson(estimate.estimated)},
                  {"std_px", named(estimate.std_px)},
                  {"mahalanobis", distance},
                  {"p_value", p_value},
                  {"file", EstimatedIntrinsicsFile(result->dataset, method, camera)}};
    // Worth a warning when the recorded ones are both unlikely (on simulated cells with exact
    // intrinsics, 20 sets: Mahalanobis 2.4-4.1; with a 0.2 % / 1 px factory error: 24-240) and
    // off by a material amount. (Not each by 4 of its deviations: fx and fy are correlated, and a
    // difference between them is far better determined than either.)
    const std::string material = MaterialPinholeDifferences(estimate.estimated, estimate.recorded);
    entry["recorded_off"] =
        p_value.is_number() && p_value.get<double>() < kUnlikelyIntrinsics && !material.empty();
    if (entry["recorded_off"].get<bool>()) {
      char text[64];
      std::snprintf(text, sizeof(text), "Mahalanobis %.1f, p %.1e", distance.get<double>(),
                    p_value.get<double>());
      result->warnings.push_back(
          "camera " + std::to_string(camera) +
          "'s colour intrinsics are not what its corners over the sets show (" + text + "; " +
          material + "): " + method +
          " estimated them; to lift and place every method's corners "
          "with them, name " +
          entry["file"].get<std::string>() +
          " (in the output folder) under color_intrinsics_per_camera in rgbdcal.yaml and "
          "evaluate again");
    }
    if (truth && truth->color_intrinsics &&
        truth->color_intrinsics->width == estimate.estimated.width) {
      const Eigen::Vector4d exact = pinhole(*truth->color_intrinsics);
      entry["truth_error_px"] = named(pinhole(estimate.estimated) - exact);
      entry["recorded_truth_error_px"] = named(pinhole(estimate.recorded) - exact);
    }
    result->color_intrinsics.push_back(entry);
  }
}

}  // namespace

std::string EstimatedIntrinsicsPrefix(const std::string& dataset, const std::string& method) {
  return "intrinsics/" + dataset + "_" + method + "_cam";
}

std::string EstimatedIntrinsicsFile(const std::string& dataset, const std::string& method,
                                    int camera) {
  return EstimatedIntrinsicsPrefix(dataset, method) + std::to_string(camera) + ".json";
}

void EvaluateOptions::Check() const {
  for (const std::string& method : methods) {
    if (!internal::IsKnownMethod(method)) {
      throw InputError("unknown method '" + method + "' (" + internal::KnownMethodList() + ")");
    }
  }
  for (const std::string& reference : references) {
    if (reference != "paper" && reference != "model" && reference != "truth") {
      throw InputError("unknown reference '" + reference + "' (paper, model, truth)");
    }
  }
  if (filters != "on" && filters != "off" && filters != "both") {
    throw InputError("--filters must be on, off or both, not '" + filters + "'");
  }
  std::string why;
  if (!filter_chain.Check(&why)) throw InputError("filter settings: " + why);
  if (!(min_z_m >= 0 && max_z_m > min_z_m)) throw InputError("z range must satisfy 0 <= min < max");
  if (threads < 0) throw InputError("--threads must be >= 0");
}

EvaluationResult EvaluateDataset(const fs::path& dir, const EvaluateOptions& options) {
  options.Check();
  const auto wall_start = Clock::now();
  const DatasetIndex index = IndexDataset(dir);
  const DatasetConfig& config = index.config;
  const std::optional<DatasetTruth> truth = ReadDatasetTruth(dir);
  EvaluationResult result;
  result.dataset =
      dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
  result.rig_method = internal::RigMethodName(config.rig);
  for (const std::string& ignored : index.ignored) result.skipped.push_back({ignored, "ignored"});

  const std::vector<std::string> methods =
      internal::ResolveMethods(dir, options.methods, config, truth.has_value(), options.with_icp);
  std::vector<std::string> references = options.references;
  if (references.empty()) {
    references = {"paper", "model"};
    if (truth) references.push_back("truth");
  }
  for (const std::string& reference : references) {
    if (reference == "truth" && !truth) throw InputError(dir, "reference 'truth' needs truth.json");
  }
  std::vector<std::string> variants;
  if (options.filters != "on") variants.push_back("off");
  if (options.filters != "off") variants.push_back("on");

  // Views in parallel.
  std::vector<const DatasetView*> views;
  for (const DatasetSet& set : index.sets) {
    for (const auto& [camera, view] : set.views) views.push_back(&view);
  }
  const BoardDetector detector(config.rig);
  internal::ViewProcessing processing;
  processing.options = &options;
  processing.variants = variants;
  for (const std::string& method : methods) {
    if (internal::IsIcpMethod(method)) processing.icp_voxel_m = internal::kIcpVoxelM;
  }
  const std::vector<ViewData> data =
      internal::ProcessViews(views, config, detector, processing, "evaluate " + result.dataset,
                             options.threads, options.progress);

  const auto evaluate_start = Clock::now();
  std::map<int, std::map<int, const ViewData*>> by_set;
  for (const ViewData& view : data) {
    for (const auto& [stage, ms] : view.timings_ms) result.timings_ms[stage] += ms;
    result.inputs.push_back(
        {{"file", view.file.filename().string()}, {"bytes", view.bytes}, {"hash", view.hash}});
    if (!view.ok) {
      result.skipped.push_back({view.file.filename().string(), view.error});
      continue;
    }
    by_set[view.take][view.camera] = &view;
    json entry = {
        {"take", view.take},
        {"camera", view.camera},
        {"file", view.file.filename().string()},
        {"board", view.board >= 0 ? config.rig.boards[static_cast<size_t>(view.board)].name : ""},
        {"markers_found", view.markers_found},
        {"markers_inconsistent", view.markers_inconsistent},
        {"pnp_found", view.cam_from_board.has_value()},
        {"pnp_rms_px", view.pnp_rms_px}};
    for (const auto& [variant, points] : view.variants) {
      entry["corners_with_depth_filters_" + variant] = points.points.size();
      entry["corners_without_depth_filters_" + variant] = points.no_depth;
    }
    if (view.robot_moved_mm) {
      entry["robot_moved_mm"] = *view.robot_moved_mm;
      entry["robot_moved_deg"] = *view.robot_moved_deg;
      // Twice an industrial arm's repeatability, or a twentieth of a degree.
      if (*view.robot_moved_mm > 0.1 || *view.robot_moved_deg > 0.05) {
        char text[256];
        std::snprintf(text, sizeof(text),
                      "%s: the robot moved %.2f mm, %.3f deg (its tf) over the frames the "
                      "temporal filter used; the filtered depth mixes those poses",
                      view.file.filename().string().c_str(), *view.robot_moved_mm,
                      *view.robot_moved_deg);
        result.warnings.push_back(text);
      }
    }
    result.views.push_back(entry);
  }
  // The camera positions every complete set must have: those that appear in any set.
  std::set<int> cameras;
  for (const DatasetSet& set : index.sets) {
    for (const auto& [camera, view] : set.views) cameras.insert(camera);
  }
  for (const auto& [camera, board] : config.rig.views) {
    if (!cameras.count(camera)) {
      result.warnings.push_back("camera " + std::to_string(camera) + " (the rig's view of " +
                                board + ") has no recording in any set; evaluated without it");
    }
  }
  if (!config.rig.views.empty()) {
    for (int camera : cameras) {
      if (!config.rig.views.count(camera)) {
        result.warnings.push_back("camera " + std::to_string(camera) +
                                  " is not one of the rig's views; its board is the one it sees "
                                  "most of");
      }
    }
  }
  // The same bytes twice is a copy, not a second view.
  std::map<std::string, std::string> first_with_hash;
  for (const ViewData& view : data) {
    if (view.hash.empty()) continue;
    const auto [first, inserted] =
        first_with_hash.emplace(view.hash, view.file.filename().string());
    if (!inserted) {
      result.warnings.push_back(view.file.filename().string() + " has the same contents as " +
                                first->second + " (a copied file?)");
    }
  }

  for (const std::string& warning : internal::GroupRecordingWarnings(data)) {
    result.warnings.push_back(warning);
  }
  const std::string intrinsics_warning = internal::UnusedHandEyeIntrinsicsWarning(config, data);
  if (!intrinsics_warning.empty()) result.warnings.push_back(intrinsics_warning);

  std::map<std::tuple<std::string, std::string, std::string>, MethodReferenceStats> stats;
  std::map<std::tuple<std::string, std::string, std::string>, std::vector<double>> pooled_errors;
  std::map<std::tuple<std::string, std::string, std::string, int>, std::vector<double>>
      camera_errors;
  std::map<std::tuple<std::string, std::string, std::string>,
           std::map<std::pair<int, int>, CornerErrorSums>>
      corner_errors;
  std::vector<const std::map<int, const ViewData*>*> complete_sets;
  for (const DatasetSet& set : index.sets) {
    const auto found = by_set.find(set.take);
    std::string incomplete;
    if (found == by_set.end()) {
      incomplete = "no readable view";
    } else {
      for (int camera : cameras) {
        if (!found->second.count(camera))
          incomplete += " camera " + std::to_string(camera) + " missing";
      }
    }
    if (!incomplete.empty()) {
      result.skipped.push_back({"set " + std::to_string(set.take), "incomplete:" + incomplete});
      continue;
    }
    result.takes.push_back(set.take);
    complete_sets.push_back(&found->second);
  }
  // Every method for every set, the sets in parallel: the bundle methods cost ~0.2 s a set, which
  // run serially would be a fifth of the whole evaluation on two threads.
  // Camera 0 in the paper's layout; without a robot, the world camera.
  const int anchor =
      config.world_camera ? *config.world_camera : (cameras.empty() ? 0 : *cameras.begin());
  if (config.world_camera && !cameras.count(anchor)) {
    throw InputError(dir / "rgbdcal.yaml",
                     "world_camera " + std::to_string(anchor) + " has no recording in any set");
  }
  std::vector<std::map<std::string, PoseMethodResult>> set_poses(complete_sets.size());
  {
    Progress progress("estimate " + result.dataset, complete_sets.size(), options.progress);
    ParallelOptions parallel;
    parallel.num_threads = options.threads;
    ParallelFor(
        complete_sets.size(),
        [&](size_t k) {
          set_poses[k] = internal::EstimateSetPoses(
              methods, *complete_sets[k], config,
              internal::TruthInWorld(truth, config, result.takes[k]), result.takes[k], anchor);
          progress.Advance();
        },
        parallel);
  }
  {
    // The bundles over every set, one problem each: side by side.
    std::vector<std::string> over_sets;
    for (const std::string& method : methods) {
      if (internal::NeedsFixedCameras(method)) over_sets.push_back(method);
    }
    std::vector<std::vector<PoseMethodResult>> all_sets(over_sets.size());
    ParallelOptions parallel;
    parallel.num_threads = options.threads;
    ParallelFor(
        over_sets.size(),
        [&](size_t m) {
          all_sets[m] = internal::EstimateFixedCameraPoses(over_sets[m], complete_sets, config);
        },
        parallel);
    for (size_t m = 0; m < over_sets.size(); ++m) {
      for (size_t k = 0; k < complete_sets.size(); ++k) set_poses[k][over_sets[m]] = all_sets[m][k];
      if (!all_sets[m].empty()) {
        AddColorIntrinsicsEstimates(over_sets[m], all_sets[m].front().color_intrinsics, truth,
                                    &result);
      }
    }
  }
  for (size_t k = 0; k < complete_sets.size(); ++k) {
    const int take = result.takes[k];
    const std::map<int, const ViewData*>& set_views = *complete_sets[k];
    std::map<std::string, PoseMethodResult>& poses = set_poses[k];
    const std::optional<DatasetTruth> set_truth = internal::TruthInWorld(truth, config, take);
    for (const std::string& method : methods) {
      result.timings_ms["method_" + method] += poses[method].time_ms;
      if (poses[method].model_fit) {
        // One fit per set, or for the bundles over the sets one for them all (set null).
        result.model_fits.push_back(
            ModelFitJson(*poses[method].model_fit, method,
                         internal::NeedsFixedCameras(method) ? json() : json(take)));
      }
      for (const auto& [camera, pose_std] : poses[method].pose_std) {
        json estimate = {{"set", take},
                         {"camera", camera},
                         {"method", method},
                         {"rotation_std_deg", pose_std.rotation_deg},
                         {"translation_std_mm", pose_std.translation_mm}};
        const auto depth = poses[method].depth_correction.find(camera);
        if (depth != poses[method].depth_correction.end()) {
          estimate["depth_scale"] = depth->second.scale;
          estimate["depth_scale_std"] = depth->second.scale_std;
          estimate["depth_offset_mm"] = 1e3 * depth->second.offset_m;
        }
        result.estimates.push_back(estimate);
      }
      // The world camera (a cell without a robot) is the origin by definition, exactly: its zero
      // error, predicted or measured, would flatter every method.
      const auto is_world = [&](int camera) {
        return config.world_camera && camera == *config.world_camera;
      };
      for (const auto& [camera, rms_m] : poses[method].predicted_board_rms_m) {
        if (is_world(camera)) continue;
        result.predictions.push_back(
            {{"set", take}, {"camera", camera}, {"method", method}, {"board_rms_mm", 1e3 * rms_m}});
      }
      for (const IcpPair& pair : poses[method].icp_pairs) {
        result.icp_pairs.push_back({{"set", take},
                                    {"method", method},
                                    {"cameras", {pair.camera_a, pair.camera_b}},
                                    {"start_fitness", pair.start_fitness},
                                    {"fitness", pair.fitness},
                                    {"inlier_rmse_mm", 1e3 * pair.inlier_rmse_m},
                                    {"moved_mm", 1e3 * pair.moved_m},
                                    {"moved_deg", pair.moved_deg},
                                    {"edge", pair.edge},
                                    {"kept", pair.kept}});
      }
      for (const auto& [camera, pose] : poses[method].base_from_cam) {
        result.poses.push_back({take, camera, method, pose});
      }
      for (const auto& [camera, why] : poses[method].failures) {
        const auto view = set_views.find(camera);
        result.pose_failures.push_back(
            {{"set", take},
             {"camera", camera},
             {"method", method},
             {"file", view != set_views.end() ? view->second->file.filename().string() : ""},
             {"reason", why}});
      }
      if (set_truth) {
        for (const auto& [camera, pose] : poses[method].base_from_cam) {
          const auto exact_pose = set_truth->base_from_cam.find({take, camera});
          if (exact_pose == set_truth->base_from_cam.end() || is_world(camera)) continue;
          const Rigid3d& exact = exact_pose->second;
          const double board_rms_mm =
              BoardRmsMm(pose, exact, set_views.at(camera)->board, config.rig, *set_truth);
          for (const std::string& variant : variants) {
            result.pose_errors.push_back({take, camera, method, variant,
                                          RadToDeg(RotationDistanceRad(pose, exact)),
                                          1e3 * TranslationDistance(pose, exact), board_rms_mm});
          }
        }
      }
    }
    const ViewData& anchor_view = *set_views.at(anchor);
    for (const std::string& variant : variants) {
      std::map<std::string, ReferencePoints> reference_points;
      const std::optional<Rigid3d> base_from_anchor =
          anchor_view.base_from_tcp && (config.tcp_from_cam || config.world_camera)
              ? std::optional<Rigid3d>(*anchor_view.base_from_tcp *
                                       internal::ChainTcpFromCam(config))
              : std::nullopt;
      for (const std::string& reference : references) {
        if (reference == "truth") {
          if (!set_truth) continue;  // truth.json has no pose of this set's world camera
          ReferencePoints points;
          for (int b = 0; b < static_cast<int>(config.rig.boards.size()); ++b) {
            const auto board =
                set_truth->corners_in_base.find(config.rig.boards[static_cast<size_t>(b)].name);
            if (board == set_truth->corners_in_base.end()) continue;
            for (const auto& [label, point] : board->second) points[{b, label}] = point;
          }
          reference_points[reference] = points;
        } else if (base_from_anchor && anchor_view.cam_from_board && anchor_view.board >= 0) {
          if (reference == "paper") {
            reference_points[reference] = PaperReference(
                config.rig, anchor_view.board, anchor_view.variants.at(variant).points,
                *base_from_anchor, *anchor_view.cam_from_board);
          } else {
            const Rigid3d base_from_rig =
                *base_from_anchor * *anchor_view.cam_from_board *
                config.rig.boards[static_cast<size_t>(anchor_view.board)].rig_from_board.Inverse();
            reference_points[reference] = ModelReference(config.rig, base_from_rig);
          }
        }
      }
      for (const std::string& method : methods) {
        for (const std::string& reference : references) {
          const auto key = std::make_tuple(method, reference, variant);
          std::vector<double> set_errors;
          const auto ref = reference_points.find(reference);
          if (ref != reference_points.end()) {
            for (const auto& [camera, pose] : poses[method].base_from_cam) {
              const ViewData& view = *set_views.at(camera);
              if (view.board < 0) continue;
              const auto correction = poses[method].depth_correction.find(camera);
              const DepthCorrection depth = correction != poses[method].depth_correction.end()
                                                ? correction->second
                                                : DepthCorrection();
              for (const auto& [label, point_in_cam] : view.variants.at(variant).points) {
                const auto target = ref->second.find({view.board, label});
                if (target == ref->second.end()) continue;
                const double e = Distance(pose * depth.Apply(point_in_cam), target->second);
                // The anchor against its own points, which the paper's program skips as the
                // errors that are exactly 0. Its chain through its own face is the identity only
                // to rounding (errors of ~1e-16 m), so they are found by what they are: counted,
                // they were zeros that lowered tcp's and the rig chain's RMSE by ~9 %.
                if (reference == "paper" && camera == anchor && e < 1e-9) continue;
                set_errors.push_back(e);
                camera_errors[{method, reference, variant, camera}].push_back(e);
                CornerErrorSums& corner = corner_errors[key][{view.board, label}];
                ++corner.pairs;
                corner.sum_mm += 1e3 * e;
                corner.sum_sq_mm2 += 1e6 * e * e;
              }
            }
          }
          MethodReferenceStats& entry = stats[key];
          entry.method = method;
          entry.reference = reference;
          entry.filters = variant;
          entry.per_set.push_back(ComputeErrorStats(set_errors));
          auto& pooled = pooled_errors[key];
          pooled.insert(pooled.end(), set_errors.begin(), set_errors.end());
        }
      }
    }
  }
  EstimateRigAsBuilt(methods, set_poses, config.rig, truth, &result);
  for (auto& [key, entry] : stats) {
    entry.pooled = ComputeErrorStats(pooled_errors[key]);
    entry.mean_of_sets = MeanOfSets(entry.per_set);
    entry.distribution = ComputeErrorDistribution(pooled_errors[key]);
    entry.per_corner = corner_errors[key];
    for (const auto& [camera_key, errors] : camera_errors) {
      if (std::get<0>(camera_key) == entry.method && std::get<1>(camera_key) == entry.reference &&
          std::get<2>(camera_key) == entry.filters) {
        entry.per_camera[std::get<3>(camera_key)] = ComputeErrorStats(errors);
      }
    }
    result.stats.push_back(entry);
  }
  result.accuracy = AccuracySummary(result, ModelFitVerdicts(config, &result));
  result.timings_ms["evaluate"] = MsSince(evaluate_start);
  result.timings_ms["wall"] = MsSince(wall_start);
  result.config = {{"methods", methods},
                   {"references", references},
                   {"filters", options.filters},
                   {"filter_chain", options.filter_chain.ToString()},
                   {"labels", CornerDepthModeName(options.labels)},
                   {"frame", options.frame},
                   {"z_range_m", {options.min_z_m, options.max_z_m}},
                   {"threads", EffectiveNumThreads({options.threads})},
                   // Without a robot, the camera whose colour frame the poses are in.
                   {"world_camera", config.world_camera ? json(*config.world_camera) : json()}};
  {
    // The priors the bundle methods and the predictions weighed (rgbdcal.yaml's uncertainty, the
    // hand-eye file's standard deviations, or the defaults), per-axis sigmas.
    BundleOptions bundle;
    internal::ApplyErrorBudget(config, &bundle);
    const PoseErrorBudget budget = BudgetOf(bundle);
    result.config["bundle_priors"] = {{"robot_accuracy_mm", 1e3 * budget.robot_translation_m},
                                      {"robot_accuracy_deg", budget.robot_rotation_deg},
                                      {"rig_build_mm", 1e3 * budget.rig_translation_m},
                                      {"rig_build_deg", budget.rig_rotation_deg},
                                      {"handeye_mm", 1e3 * budget.handeye_translation_m},
                                      {"handeye_deg", budget.handeye_rotation_deg}};
  }
  result.boards = BoardsJson(config.rig);
  return result;
}

namespace {

// Without pairs there is no statistic: null, not a 0 that reads as a perfect method.
json StatsJson(const ErrorStats& stats) {
  if (stats.pairs == 0) {
    return {{"mae_mm", nullptr}, {"mse_mm2", nullptr}, {"rmse_mm", nullptr}, {"median_mm", nullptr},
            {"p95_mm", nullptr}, {"max_mm", nullptr},  {"pairs", 0}};
  }
  return {{"mae_mm", stats.mae_mm},       {"mse_mm2", stats.mse_mm2}, {"rmse_mm", stats.rmse_mm},
          {"median_mm", stats.median_mm}, {"p95_mm", stats.p95_mm},   {"max_mm", stats.max_mm},
          {"pairs", stats.pairs}};
}

}  // namespace

json ResultsJson(const std::vector<EvaluationResult>& results) {
  json summary = json::array(), pose_errors = json::array(), datasets = json::array(),
       skipped = json::array(), poses = json::array();
  for (const EvaluationResult& result : results) {
    json per_set = json::array(), corner_errors = json::array(), distributions = json::array();
    for (const MethodReferenceStats& entry : result.stats) {
      const json key = {
          {"method", entry.method}, {"reference", entry.reference}, {"filters", entry.filters}};
      json distribution = key;
      distribution["quantiles_mm"] = entry.distribution.quantiles_mm;
      distribution["histogram"] = {{"bin_mm", entry.distribution.bin_mm},
                                   {"counts", entry.distribution.counts},
                                   {"overflow", entry.distribution.overflow}};
      distributions.push_back(distribution);
      std::map<int, json> per_board;  // board index -> {labels, pairs, mean_mm, rmse_mm}
      for (const auto& [corner, sums] : entry.per_corner) {
        json& board = per_board[corner.first];
        board["labels"].push_back(corner.second);
        board["pairs"].push_back(sums.pairs);
        const double n = static_cast<double>(sums.pairs);
        board["mean_mm"].push_back(sums.sum_mm / n);
        board["rmse_mm"].push_back(std::sqrt(sums.sum_sq_mm2 / n));
      }
      for (auto& [board, values] : per_board) {
        json row = key;
        row["board"] = result.boards.at(static_cast<size_t>(board)).at("name");
        row.update(values);
        corner_errors.push_back(row);
      }
      for (const auto& [aggregation, stats] :
           {std::pair<std::string, ErrorStats>{"pooled", entry.pooled},
            {"mean_of_sets", entry.mean_of_sets}}) {
        json row = {{"dataset", result.dataset},
                    {"method", entry.method},
                    {"reference", entry.reference},
                    {"filters", entry.filters},
                    {"aggregation", aggregation}};
        row.update(StatsJson(stats));
        summary.push_back(row);
      }
      for (size_t s = 0; s < entry.per_set.size(); ++s) {
        json row = {{"set", result.takes[s]},
                    {"method", entry.method},
                    {"reference", entry.reference},
                    {"filters", entry.filters}};
        row.update(StatsJson(entry.per_set[s]));
        per_set.push_back(row);
      }
      for (const auto& [camera, stats] : entry.per_camera) {
        json row = {{"camera", camera},
                    {"method", entry.method},
                    {"reference", entry.reference},
                    {"filters", entry.filters},
                    {"aggregation", "pooled"}};
        row.update(StatsJson(stats));
        per_set.push_back(row);
      }
    }
    for (const PoseError& error : result.pose_errors) {
      pose_errors.push_back({{"dataset", result.dataset},
                             {"set", error.take},
                             {"camera", error.camera},
                             {"method", error.method},
                             {"filters", error.filters},
                             {"rotation_deg", error.rotation_deg},
                             {"translation_mm", error.translation_mm},
                             {"board_rms_mm", error.board_rms_mm}});
    }
    for (const SetPose& pose : result.poses) {
      const Eigen::Quaterniond& q = pose.base_from_cam.rotation;
      const Eigen::Vector3d& t = pose.base_from_cam.translation;
      poses.push_back({{"dataset", result.dataset},
                       {"set", pose.take},
                       {"camera", pose.camera},
                       {"method", pose.method},
                       {"translation_m", {t.x(), t.y(), t.z()}},
                       {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}}});
    }
    for (const auto& [what, reason] : result.skipped) {
      skipped.push_back({{"dataset", result.dataset}, {"input", what}, {"reason", reason}});
    }
    datasets.push_back({{"dataset", result.dataset},
                        {"rig_method", result.rig_method},
                        {"sets", result.takes},
                        {"config", result.config},
                        {"timings_ms", result.timings_ms},
                        {"estimates", result.estimates},
                        {"predictions", result.predictions},
                        {"accuracy", result.accuracy},
                        {"icp_pairs", result.icp_pairs},
                        {"pose_failures", result.pose_failures},
                        {"rig_as_built", result.rig_as_built_json},
                        {"color_intrinsics", result.color_intrinsics},
                        {"model_fits", result.model_fits},
                        {"warnings", result.warnings},
                        {"inputs", result.inputs},
                        {"views", result.views},
                        {"statistics", per_set},
                        {"boards", result.boards},
                        {"corner_errors", corner_errors},
                        {"distributions", distributions}});
  }
  const std::string eigen = std::to_string(EIGEN_WORLD_VERSION) + "." +
                            std::to_string(EIGEN_MAJOR_VERSION) + "." +
                            std::to_string(EIGEN_MINOR_VERSION);
  return {{"tool",
           {{"name", "rgbdcal"},
            {"version", kVersion},
            {"libraries", {{"opencv", CV_VERSION}, {"eigen", eigen}}}}},
          {"summary", summary},
          {"pose_errors", pose_errors},
          {"poses", poses},
          {"skipped", skipped},
          {"datasets", datasets}};
}

std::string FormatTables(const std::vector<EvaluationResult>& results) {
  std::ostringstream out;
  char line[256];
  for (const EvaluationResult& result : results) {
    out << "\n" << result.dataset << ": " << result.takes.size() << " sets\n";
    // Markers the detector dropped as contradicting their board's layout: worth a look at those
    // views (an annotated `rgbdcal detect`), so say which.
    int dropped = 0;
    std::string dropped_in;
    for (const nlohmann::json& view : result.views) {
      const int markers = view.value("markers_inconsistent", 0);
      if (markers <= 0) continue;
      dropped += markers;
      dropped_in += (dropped_in.empty() ? "" : ", ") + view.value("file", std::string());
    }
    if (dropped > 0) {
      out << "  " << dropped << " marker(s) dropped, their board's layout puts them elsewhere (a "
          << "wrong id or corner order): " << dropped_in << "\n";
    }
    for (const std::string& warning : result.warnings) out << "  warning: " << warning << "\n";
    // Views a method could not place: their corners are missing from its rows, so say why.
    std::map<std::pair<std::string, std::string>, std::vector<std::string>> unplaced;
    for (const nlohmann::json& failure : result.pose_failures) {
      unplaced[{failure.value("method", std::string()), failure.value("reason", std::string())}]
          .push_back(failure.value("file", std::string()));
    }
    for (const auto& [method_reason, files] : unplaced) {
      std::string list;
      for (size_t i = 0; i < files.size() && i < 6; ++i) list += (i ? ", " : "") + files[i];
      if (files.size() > 6) list += ", and " + std::to_string(files.size() - 6) + " more";
      out << "  " << method_reason.first << " placed no pose for " << files.size() << " view(s) ("
          << method_reason.second << "): " << list << "\n";
    }
    for (const char* filters : {"off", "on"}) {
      bool header = false;
      for (const MethodReferenceStats& entry : result.stats) {
        if (entry.filters != filters) continue;
        if (!header) {
          out << "  filters " << (std::string(filters) == "on" ? "on (paper preset)" : "off")
              << "\n";
          std::snprintf(line, sizeof(line), "    %-22s %-6s %-13s %9s %9s %9s %9s %8s\n", "method",
                        "ref", "aggregation", "MAE mm", "MSE mm2", "RMSE mm", "P95 mm", "points");
          out << line;
          header = true;
        }
        for (const auto& [aggregation, stats] :
             {std::pair<const char*, ErrorStats>{"pooled", entry.pooled},
              {"mean-of-sets", entry.mean_of_sets}}) {
          if (stats.pairs == 0) {
            std::snprintf(line, sizeof(line), "    %-22s %-6s %-13s %9s %9s %9s %9s %8d\n",
                          entry.method.c_str(), entry.reference.c_str(), aggregation, "-", "-", "-",
                          "-", 0);
          } else {
            std::snprintf(line, sizeof(line), "    %-22s %-6s %-13s %9.3f %9.3f %9.3f %9.3f %8zu\n",
                          entry.method.c_str(), entry.reference.c_str(), aggregation, stats.mae_mm,
                          stats.mse_mm2, stats.rmse_mm, stats.p95_mm, stats.pairs);
          }
          out << line;
        }
      }
    }
    // Pose error vs truth, mean over views per method.
    std::map<std::string, std::pair<double, double>> pose_sum;
    std::map<std::string, double> board_sum_sq;
    std::map<std::string, int> pose_count;
    for (const PoseError& error : result.pose_errors) {
      if (error.filters != result.pose_errors.front().filters) continue;
      pose_sum[error.method].first += error.rotation_deg;
      pose_sum[error.method].second += error.translation_mm;
      board_sum_sq[error.method] += error.board_rms_mm * error.board_rms_mm;
      ++pose_count[error.method];
    }
    for (const auto& [method, sums] : pose_sum) {
      const auto time = result.timings_ms.find("method_" + method);
      const double ms_per_set = time != result.timings_ms.end() && !result.takes.empty()
                                    ? time->second / static_cast<double>(result.takes.size())
                                    : 0;
      std::snprintf(line, sizeof(line),
                    "  pose error vs truth, %-22s mean %.4f deg, %.3f mm; at the corners %.3f mm "
                    "RMS; %8.1f ms per set\n",
                    method.c_str(), sums.first / pose_count[method],
                    sums.second / pose_count[method],
                    std::sqrt(board_sum_sq[method] / pose_count[method]), ms_per_set);
      out << line;
    }
    // Estimated depth corrections (bundle-depth), mean over sets: of the one camera carried to
    // every position (its estimate for the first position), or, without a robot, of each camera.
    const bool per_camera = result.config.is_object() && result.config.contains("world_camera") &&
                            result.config["world_camera"].is_number();
    std::map<std::string, std::map<int, std::pair<double, int>>> scales;
    for (const json& estimate : result.estimates) {
      if (!estimate.contains("depth_scale")) continue;
      const int camera = estimate["camera"];
      if (!per_camera && camera != result.estimates[0]["camera"]) continue;
      auto& entry = scales[estimate["method"].get<std::string>()][camera];
      entry.first += estimate["depth_scale"].get<double>();
      ++entry.second;
    }
    for (const auto& [method, cameras] : scales) {
      std::snprintf(line, sizeof(line), "  depth scale estimated by %-22s", method.c_str());
      out << line;
      int sets = 0;
      for (const auto& [camera, entry] : cameras) {
        if (per_camera) {
          std::snprintf(line, sizeof(line), " camera %d %.5f", camera, entry.first / entry.second);
        } else {
          std::snprintf(line, sizeof(line), " mean %.6f", entry.first / entry.second);
        }
        out << line;
        sets = std::max(sets, entry.second);
      }
      out << (per_camera ? " (means over " : " over ") << sets
          << (per_camera ? " sets)\n" : " sets\n");
    }
    // Estimated colour intrinsics (bundle-sets-intrinsics), per camera.
    std::string intrinsics_method;
    for (const json& entry : result.color_intrinsics) {
      const std::string method = entry["method"];
      if (method != intrinsics_method) {
        out << "  colour intrinsics estimated by " << method
            << " (px; recorded -> estimated +- std)\n";
        intrinsics_method = method;
      }
      std::snprintf(line, sizeof(line), "    camera %d", entry["camera"].get<int>());
      out << line;
      for (const char* key : {"fx", "fy", "cx", "cy"}) {
        std::snprintf(line, sizeof(line), "  %s %.2f -> %.2f +- %.2f", key,
                      entry["recorded"][key].get<double>(), entry["estimated"][key].get<double>(),
                      entry["std_px"][key].get<double>());
        out << line;
      }
      if (entry["mahalanobis"].is_number()) {
        std::snprintf(line, sizeof(line), "; the recorded at Mahalanobis %.1f (p %.2g)",
                      entry["mahalanobis"].get<double>(), entry["p_value"].get<double>());
        out << line;
      }
      if (entry.contains("truth_error_px")) {
        double recorded_px = 0, estimated_px = 0;
        for (const char* key : {"fx", "fy", "cx", "cy"}) {
          recorded_px =
              std::max(recorded_px, std::abs(entry["recorded_truth_error_px"][key].get<double>()));
          estimated_px =
              std::max(estimated_px, std::abs(entry["truth_error_px"][key].get<double>()));
        }
        std::snprintf(line, sizeof(line), "; off the truth by up to %.2f (recorded %.2f)",
                      estimated_px, recorded_px);
        out << line;
      }
      out << "\n";
    }
  }
  out << "\nPublished (Esper et al. 2022, paper reference, mean of sets; its MSE column as "
         "printed):\n";
  for (const PublishedResult& row : PaperPublishedResults()) {
    std::snprintf(line, sizeof(line),
                  "    %-30s %-13s MAE %8.4f MSE %10.4g RMSE %8.4f points %6d\n", row.caption,
                  row.method, row.mae_mm, row.mse_as_printed, row.rmse_mm, row.points);
    out << line;
  }
  return out.str();
}

}  // namespace rgbdcal
