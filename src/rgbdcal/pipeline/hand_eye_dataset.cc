#include "rgbdcal/pipeline/hand_eye_dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "rgbdcal/depth/align.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/pipeline/view_processing.h"
#include "rgbdcal/target/board.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReadText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Rigid3d MatrixFromJson(const json& value, const fs::path& file, const std::string& key) {
  if (!value.is_array() || value.size() != 4) {
    throw InputError(file, key + ": expected a 4x4 matrix (a list of 4 rows of 4 numbers)");
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const json& row = value[static_cast<size_t>(r)];
    if (!row.is_array() || row.size() != 4) {
      throw InputError(file, key + ": row " + std::to_string(r) + " is not 4 numbers");
    }
    for (int c = 0; c < 4; ++c) {
      const json& v = row[static_cast<size_t>(c)];
      if (!v.is_number()) {
        throw InputError(file, key + ": element (" + std::to_string(r) + "," + std::to_string(c) +
                                   ") is not a number (NaN and Inf are "
                                   "not allowed)");
      }
      m(r, c) = v.get<double>();
      if (!std::isfinite(m(r, c))) {
        throw InputError(file, key + ": element (" + std::to_string(r) + "," + std::to_string(c) +
                                   ") is not finite");
      }
    }
  }
  if (m.topRightCorner<3, 1>().lpNorm<Eigen::Infinity>() > kMaxInputDistanceM) {
    throw InputError(file, key + ": the translation is beyond 1 km (the pairs are in metres)");
  }
  try {
    return Rigid3d::FromMatrix(m, 1e-4);
  } catch (const std::invalid_argument&) {
    throw InputError(file, key +
                               ": not a rigid transform (the rotation must be orthonormal with "
                               "determinant +1 within 1e-4, the last row 0 0 0 1; metres)");
  }
}

json Matrix4Json(const Rigid3d& t) {
  const Eigen::Matrix4d m = t.ToMatrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

json ResidualsJson(const HandEyeResiduals& r) {
  return {{"pairs", r.pairs},
          {"rotation_rms_deg", r.rotation_rms_deg},
          {"rotation_max_deg", r.rotation_max_deg},
          {"translation_rms_mm", r.translation_rms_mm},
          {"translation_max_mm", r.translation_max_mm}};
}

double Score(const HandEyeResiduals& r) { return r.translation_rms_mm + 10 * r.rotation_rms_deg; }

// Mean reprojection RMS (px) of X over the views with corners: the target pose per view is
// X^-1 A_i^-1 Y.
double ReprojectionRms(const HandEyeData& data, const Rigid3d& x, const Rigid3d& y) {
  double sum = 0;
  int n = 0;
  for (const HandEyeView& view : data.views) {
    if (!view.used) continue;
    const Rigid3d cam_from_target =
        x.Inverse() * HandEyeA(view.pose, data.configuration).Inverse() * y;
    for (size_t k = 0; k < view.corners.pixels.size(); ++k) {
      const Eigen::Vector2d p =
          view.corners.intrinsics.Project(cam_from_target * view.corners.points_in_target[k]);
      sum += (p - view.corners.pixels[k]).squaredNorm();
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sum / n) : 0;
}

// Median of the valid depths (m) within `radius` px of `pixel`; NaN if there are none.
double MedianDepthNear(const DepthImage& depth, const Eigen::Vector2d& pixel, int radius) {
  std::vector<double> values;
  const int u0 = static_cast<int>(std::lround(pixel.x())),
            v0 = static_cast<int>(std::lround(pixel.y()));
  for (int v = v0 - radius; v <= v0 + radius; ++v) {
    for (int u = u0 - radius; u <= u0 + radius; ++u) {
      if (u < 0 || v < 0 || u >= depth.width() || v >= depth.height()) continue;
      if (const uint16_t value = depth.at(u, v)) values.push_back(value * depth.depth_units_m);
    }
  }
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

}  // namespace

const char* HandEyeMethodKey(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kHoraud:
      return "horaud";
    case HandEyeMethod::kOpenCvTsai:
      return "tsai";
    case HandEyeMethod::kOpenCvPark:
      return "park";
    case HandEyeMethod::kOpenCvHoraud:
      return "opencv_horaud";
    case HandEyeMethod::kOpenCvAndreff:
      return "andreff";
    case HandEyeMethod::kOpenCvDaniilidis:
      return "daniilidis";
  }
  return "?";
}

std::optional<HandEyeMethod> ParseHandEyeMethodKey(const std::string& key) {
  for (HandEyeMethod method : AllHandEyeMethods()) {
    if (key == HandEyeMethodKey(method)) return method;
  }
  return std::nullopt;
}

std::vector<HandEyePose> HandEyeData::Poses() const {
  std::vector<HandEyePose> poses;
  for (const HandEyeView& view : views) {
    if (view.used) poses.push_back(view.pose);
  }
  return poses;
}

std::vector<HandEyeCorners> HandEyeData::Corners() const {
  std::vector<HandEyeCorners> corners;
  for (const HandEyeView& view : views) {
    if (view.used) corners.push_back(view.corners);
  }
  return corners;
}

HandEyeData ParseHandEyePairsJson(std::string_view text, const fs::path& file) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(file, std::string("invalid JSON: ") + e.what());
  }
  if (!root.is_object()) throw InputError(file, "expected a JSON object");
  HandEyeData data;
  data.source = file;
  if (!root.contains("configuration") || !root["configuration"].is_string()) {
    throw InputError(file, "missing \"configuration\" (\"eye_in_hand\" or \"eye_to_hand\")");
  }
  const auto configuration = ParseHandEyeConfiguration(root["configuration"].get<std::string>());
  if (!configuration) {
    throw InputError(file, "configuration must be \"eye_in_hand\" or \"eye_to_hand\", not \"" +
                               root["configuration"].get<std::string>() + "\"");
  }
  data.configuration = *configuration;
  for (const auto& [key, value] : root.items()) {
    if (key != "configuration" && key != "pairs" && key != "base_from_tcp" &&
        key != "cam_from_target") {
      throw InputError(file, "unknown key \"" + key + "\"");
    }
  }
  std::vector<std::pair<json, json>> pairs;
  if (root.contains("pairs")) {
    if (!root["pairs"].is_array()) throw InputError(file, "\"pairs\" must be a list");
    for (size_t i = 0; i < root["pairs"].size(); ++i) {
      const json& pair = root["pairs"][i];
      const std::string where = "pairs[" + std::to_string(i) + "]";
      if (!pair.is_object() || !pair.contains("base_from_tcp") ||
          !pair.contains("cam_from_target")) {
        throw InputError(file, where + ": needs \"base_from_tcp\" and \"cam_from_target\"");
      }
      pairs.emplace_back(pair["base_from_tcp"], pair["cam_from_target"]);
    }
  } else if (root.contains("base_from_tcp") && root.contains("cam_from_target")) {
    const json& a = root["base_from_tcp"];
    const json& b = root["cam_from_target"];
    if (!a.is_array() || !b.is_array()) {
      throw InputError(file, "\"base_from_tcp\" and \"cam_from_target\" must be lists of 4x4");
    }
    if (a.size() != b.size()) {
      throw InputError(file, "mismatched counts: " + std::to_string(a.size()) +
                                 " base_from_tcp but " + std::to_string(b.size()) +
                                 " cam_from_target");
    }
    for (size_t i = 0; i < a.size(); ++i) pairs.emplace_back(a[i], b[i]);
  } else {
    throw InputError(file, "missing \"pairs\" (or both \"base_from_tcp\" and \"cam_from_target\")");
  }
  if (pairs.size() < 3) {
    throw InputError(
        file, "hand-eye calibration needs at least 3 poses, got " + std::to_string(pairs.size()));
  }
  for (size_t i = 0; i < pairs.size(); ++i) {
    HandEyeView view;
    view.name = "pairs[" + std::to_string(i) + "]";
    view.pose.base_from_tcp = MatrixFromJson(pairs[i].first, file, view.name + ".base_from_tcp");
    view.pose.cam_from_target =
        MatrixFromJson(pairs[i].second, file, view.name + ".cam_from_target");
    view.pose.name = view.name;
    view.used = true;
    data.views.push_back(view);
  }
  return data;
}

HandEyeData ReadHandEyePairsFile(const fs::path& file) {
  return ParseHandEyePairsJson(ReadText(file), file);
}

HandEyeData ReadHandEyeDataset(const fs::path& dir, const HandEyeDatasetOptions& options) {
  if (!options.Check()) throw std::invalid_argument("HandEyeDatasetOptions: invalid values");
  const DatasetIndex index = IndexDataset(dir);
  const fs::path config_file = dir / "rgbdcal.yaml";
  const RigSpec& rig = index.config.rig;
  if (rig.boards.size() != 1) {
    throw InputError(config_file, "rig: a hand-eye dataset has one board, this rig has " +
                                      std::to_string(rig.boards.size()));
  }
  HandEyeData data;
  data.source = dir;
  data.has_corners = true;
  data.has_depth = options.depth;
  data.configuration = *ParseHandEyeConfiguration(index.config.configuration);
  data.robot_accuracy_m = index.config.uncertainty.robot_accuracy_m;
  data.robot_accuracy_deg = index.config.uncertainty.robot_accuracy_deg;
  std::vector<const DatasetView*> views;
  for (const DatasetSet& set : index.sets) {
    for (const auto& [camera, view] : set.views) {
      if (view.robot_pose.empty() && !index.config.robot_poses_from_tf) {
        throw InputError(view.recording, "recording without its robtarget " +
                                             view.recording.stem().string() + ".txt");
      }
      views.push_back(&view);
    }
  }
  const BoardDetector detector(rig, options.detection);
  const BoardSpec& board = rig.boards[0];
  data.views.resize(views.size());
  Progress progress("hand-eye views", views.size(), options.progress);
  // Per view: the last frame detected, PnP for cam_from_target. Unreadable files are input
  // errors (ParallelFor rethrows the first); a board not found skips the view with the reason.
  ParallelFor(
      views.size(),
      [&](size_t i) {
        HandEyeView& view = data.views[i];
        view.name = views[i]->recording.stem().string();
        view.pose.name = view.name;
        const std::unique_ptr<RgbdSource> source = OpenRgbdSource(views[i]->recording);
        view.recording_warnings = source->warnings();
        if (source->NumFrames() == 0) {
          view.reason = "no frames";
          progress.Advance();
          return;
        }
        const RgbdFrame frame = source->ReadFrame(source->NumFrames() - 1);
        // Every view has a robot pose file or the config reads the tf (checked above).
        view.pose.base_from_tcp =
            *ReadRobotPose(*views[i], index.config, *source, frame.color.stamp.timestamp_ms);
        RgbdGeometry geometry = source->geometry();
        geometry.color_intrinsics = ColorIntrinsicsFor(index.config, geometry.color_intrinsics,
                                                       views[i]->recording, views[i]->camera);
        const Intrinsics& intrinsics = geometry.color_intrinsics;
        const Detection detection = detector.Detect(frame.color, std::nullopt);
        const BoardPose pose = EstimateBoardPosePnp(detection, 0, board, intrinsics, options.pnp);
        if (!pose.summary.success) {
          view.reason = "board not found or no pose: " + pose.summary.reason;
          progress.Advance();
          return;
        }
        view.pose.cam_from_target = pose.cam_from_board;
        view.reprojection_rms_px = pose.summary.reprojection_rms_px;
        view.corners.intrinsics = intrinsics;
        for (const CharucoCornerDetection* corner : detection.CharucoCornersOf(0)) {
          view.corners.pixels.push_back(corner->pixel);
          view.corners.points_in_target.push_back(CharucoCornerInBoard(board, corner->id));
        }
        if (options.depth) {
          DepthImage aligned = frame.depth;
          if (!geometry.depth_aligned_to_color) {
            AlignOptions align;
            align.value = AlignedDepthValue::kTargetZ;
            aligned = AlignDepthToColor(frame.depth, geometry, align);
          }
          for (const Eigen::Vector2d& pixel : view.corners.pixels) {
            view.corners.depth_m.push_back(MedianDepthNear(aligned, pixel, 2));
          }
        }
        view.used = true;
        progress.Advance();
      },
      options.parallel);
  return data;
}

namespace {

// Whether the refined model fits (calib/model_fit.h): its corners against each pose's own board
// pose, and the robot corrections against the arm's stated accuracy.
ModelFit HandEyeModelFit(const HandEyeData& data, const HandEyeRefineResult& refined) {
  ModelFitInputs inputs;
  // Each pose's own fit through the intrinsics the refinement used: with --intrinsics, its
  // estimate (the recorded ones would make the poses' own fits look worse than they are).
  for (const HandEyeView& view : data.views) {
    if (!view.used || view.corners.pixels.size() < 4) continue;
    const double own_px = refined.color_intrinsics
                              ? OwnFitRmsPx(view.corners.pixels, view.corners.points_in_target,
                                            *refined.color_intrinsics)
                              : view.reprojection_rms_px;
    if (!(own_px > 0)) {
      ModelFit untested;
      untested.untested_why = view.name + " has no board pose through the estimated intrinsics";
      return untested;
    }
    ++inputs.views;
    inputs.own_ss_px2 += own_px * own_px * static_cast<double>(view.corners.pixels.size());
  }
  const HandEyeRefineSummary& summary = refined.summary;
  inputs.corners = summary.corners;
  inputs.fitted_ss_px2 = summary.reprojection_ss_px2;
  inputs.priors["robot"] = {summary.robot_prior_chi2, summary.robot_prior_components};
  inputs.free_parameters = summary.free_parameters;
  return TestModelFit(inputs);
}

}  // namespace

HandEyeCalibration CalibrateHandEye(const HandEyeData& data,
                                    const HandEyeCalibrationOptions& options) {
  HandEyeCalibration out;
  out.configuration = data.configuration;
  const std::vector<HandEyePose> poses = data.Poses();
  out.poses = static_cast<int>(poses.size());
  std::vector<std::pair<std::string, std::vector<std::string>>> recording_warnings;
  for (const HandEyeView& view : data.views) {
    if (!view.used) out.warnings.push_back("skipped " + view.name + ": " + view.reason);
    recording_warnings.emplace_back(view.name, view.recording_warnings);
  }
  for (const std::string& warning : internal::GroupRecordingWarnings(recording_warnings)) {
    out.warnings.push_back(warning);
  }
  HandEyeOptions hand_eye = options.hand_eye;
  hand_eye.configuration = data.configuration;
  for (HandEyeMethod method : options.methods) {
    out.methods.push_back(SolveHandEye(poses, method, hand_eye));
    const HandEyeResult& r = out.methods.back();
    if (!r.summary.success) {
      out.warnings.push_back(std::string(HandEyeMethodKey(method)) +
                             " failed: " + r.summary.message);
    } else if (out.best < 0 ||
               Score(r.residuals) < Score(out.methods[static_cast<size_t>(out.best)].residuals)) {
      out.best = static_cast<int>(out.methods.size() - 1);
    }
  }
  if (out.best < 0) {
    if (poses.size() < 3) {
      out.warnings.push_back("only " + std::to_string(poses.size()) +
                             " usable poses; hand-eye calibration needs at least 3");
    }
    return out;
  }
  const HandEyeResult& best = out.methods[static_cast<size_t>(out.best)];
  if (best.residuals.translation_rms_mm > hand_eye.implausible_translation_rms_mm ||
      best.residuals.rotation_rms_deg > hand_eye.implausible_rotation_rms_deg) {
    // Alone (--method X) a bad closed form would otherwise pass unremarked.
    std::ostringstream w;
    w << HandEyeMethodKey(best.summary.method) << " fits the poses badly (AX=XB rms "
      << best.residuals.translation_rms_mm << " mm, " << best.residuals.rotation_rms_deg
      << " deg; a sound calibration leaves under " << hand_eye.implausible_translation_rms_mm
      << " mm and " << hand_eye.implausible_rotation_rms_deg
      << " deg): check the robot poses' units and rotation order"
      << (data.has_corners ? ", and the colour intrinsics (--refine --intrinsics estimates them)"
                           : "")
      << (options.methods.size() == 1 ? " or try another method (--method all)" : "");
    out.warnings.push_back(w.str());
  }
  for (const HandEyeResult& r : out.methods) {
    if (!r.summary.success) continue;
    out.spread_rotation_deg =
        std::max(out.spread_rotation_deg, RadToDeg(RotationDistanceRad(r.x, best.x)));
    out.spread_translation_mm =
        std::max(out.spread_translation_mm, TranslationDistance(r.x, best.x) * 1e3);
    const double deg = RadToDeg(RotationDistanceRad(r.x, best.x));
    const double mm = TranslationDistance(r.x, best.x) * 1e3;
    if (deg > 1.0 || mm > 10.0) {
      std::ostringstream w;
      w << HandEyeMethodKey(r.summary.method) << " disagrees with "
        << HandEyeMethodKey(best.summary.method) << " by " << mm << " mm, " << deg
        << " deg (AX=XB rms " << r.residuals.translation_rms_mm << " mm vs "
        << best.residuals.translation_rms_mm << " mm): ignore it";
      out.warnings.push_back(w.str());
    }
  }
  for (const std::string& w : HandEyeMotionWarnings(poses, hand_eye, &best.residuals)) {
    out.warnings.push_back(w);
  }
  if (options.refine) {
    // (Corners() copies every view's; once is enough.)
    const std::vector<HandEyeCorners> corners = data.Corners();
    HandEyeRefineOptions refine = options.refine_options;
    refine.configuration = data.configuration;
    refine.robot_translation_sigma_m =
        data.robot_accuracy_m.value_or(refine.robot_translation_sigma_m);
    refine.robot_rotation_sigma_deg =
        data.robot_accuracy_deg.value_or(refine.robot_rotation_sigma_deg);
    if (refine.use_depth && !data.has_depth) {
      out.warnings.push_back("depth residuals asked for, but the data has no depth: not used");
      refine.use_depth = false;
    }
    if (refine.estimate_intrinsics && !data.has_corners) {
      out.warnings.push_back("intrinsics asked for, but pose pairs have no corners: not estimated");
      refine.estimate_intrinsics = false;
      refine.estimate_distortion = false;
    }
    if (refine.estimate_intrinsics) {
      // What RefineHandEyeReprojection requires, as an error about the data.
      const std::string why = WhyIntrinsicsCannotBeEstimated(corners);
      if (!why.empty()) throw InputError(data.source, why);
    }
    if (data.has_corners) {
      out.refined = RefineHandEyeReprojection(poses, corners, best, refine);
      out.refined_objective = "reprojection";
      out.distortion_estimated = refine.estimate_intrinsics && refine.estimate_distortion;
      if (refine.estimate_robot_errors) {
        out.robot_prior_mm = 1e3 * refine.robot_translation_sigma_m;
        out.robot_prior_deg = refine.robot_rotation_sigma_deg;
      }
    } else {
      out.refined = RefineHandEyePoses(poses, best, refine);
      out.refined_objective = "poses";
    }
    if (!out.refined->summary.success) {
      out.warnings.push_back("refinement failed: " + out.refined->summary.message);
    }
    if (out.refined->summary.success && out.refined_objective == "reprojection") {
      out.model_fit = HandEyeModelFit(data, *out.refined);
      const ModelFit& fit = *out.model_fit;
      if (fit.refuted) {
        std::ostringstream w;
        w.precision(3);
        w << "the refined model does not fit the data (chance below 1e-6):";
        if (fit.misfit) {
          w << " the corners reproject " << fit.reprojection_rms_px / fit.views_rms_px
            << "x worse than each pose alone fits them (" << fit.reprojection_rms_px << " against "
            << fit.views_rms_px << " px RMS)";
        }
        if (!fit.pulled.empty()) {
          const BundlePriorFit& robot = fit.priors.at("robot");
          w << (fit.misfit ? ";" : "") << " it pulled the robot poses "
            << std::sqrt(robot.chi2 / robot.components)
            << " sigma (RMS) beyond the arm's stated accuracy ("
            << 1e3 * refine.robot_translation_sigma_m << " mm, " << refine.robot_rotation_sigma_deg
            << " deg)";
        }
        w << ": ";
        if (!refine.estimate_intrinsics) {
          w << "the colour intrinsics are likely off (--intrinsics estimates them)";
        } else if (!refine.estimate_distortion) {
          w << "the lens may be off too (--distortion estimates it)";
        } else {
          w << "check the robot poses and the corners";
        }
        if (!fit.pulled.empty()) {
          w << ", or state the arm's accuracy (uncertainty: robot_accuracy_mm, "
               "robot_accuracy_deg in rgbdcal.yaml)";
        }
        w << "; the standard deviations assume the model fits";
        out.warnings.push_back(w.str());
      }
    }
    if (out.refined->summary.success && out.refined->color_intrinsics) {
      // Recorded intrinsics measurably and materially off misplace every view: say so, and how
      // to use the estimate.
      const HandEyeRefineResult& r = *out.refined;
      const std::string differences =
          MaterialIntrinsicsDifferences(*r.color_intrinsics, corners.front().intrinsics,
                                        r.color_intrinsics_std, r.color_distortion_std);
      bool lens_unmodelled = false;
      if (refine.estimate_intrinsics && !refine.estimate_distortion) {
        // A lens the recordings do not state is absorbed by a pinhole fit into fx, fy, cx, cy and
        // X, which it then misplaces (scripts/lens-study.sh: worse than not estimating at all).
        // Look for one with the lens free too, and say so.
        HandEyeRefineOptions with_lens = refine;
        with_lens.estimate_distortion = true;
        const HandEyeRefineResult lens = RefineHandEyeReprojection(poses, corners, best, with_lens);
        const double lens_px =
            lens.summary.success && lens.color_intrinsics
                ? MaterialLensDifferencePx(*lens.color_intrinsics, corners.front().intrinsics,
                                           lens.color_distortion_std)
                : 0;
        if (lens_px > 0) {
          std::ostringstream text;
          text.precision(2);
          text << std::fixed << "the corners show a lens the recordings do not state (up to "
               << lens_px
               << " px from theirs), which a pinhole fit absorbs into fx, fy, cx, cy and "
                  "tcp_from_cam: do not use this result; add --distortion";
          out.warnings.push_back(text.str());
          lens_unmodelled = true;
        }
      }
      if (!differences.empty() && !lens_unmodelled) {
        out.warnings.push_back(
            "the recordings' colour intrinsics differ from the estimated ones: " + differences +
            "; name this result as color_intrinsics in the dataset's "
            "rgbdcal.yaml to use the estimate");
      }
    }
  }
  return out;
}

nlohmann::json HandEyeCalibrationToJson(const HandEyeCalibration& calibration,
                                        const HandEyeData& data) {
  const char* result_key = HandEyeResultName(calibration.configuration);
  const char* fixed_key = calibration.configuration == HandEyeConfiguration::kEyeInHand
                              ? "base_from_target"
                              : "tcp_from_target";
  json methods = json::object();
  for (const HandEyeResult& r : calibration.methods) {
    json m = {{"success", r.summary.success}, {"time_ms", r.summary.time_ms}};
    if (r.summary.success) {
      m[result_key] = Matrix4Json(r.x);
      m[fixed_key] = Matrix4Json(r.fixed_from_target);
      m["residuals"] = ResidualsJson(r.residuals);
      if (data.has_corners)
        m["reprojection_rms_px"] = ReprojectionRms(data, r.x, r.fixed_from_target);
    } else {
      m["message"] = r.summary.message;
    }
    methods[HandEyeMethodKey(r.summary.method)] = m;
  }
  if (calibration.refined) {
    const HandEyeRefineResult& r = *calibration.refined;
    json m = {{"success", r.summary.success},
              {"objective", calibration.refined_objective},
              {"message", r.summary.message},
              {"time_ms", r.summary.time_ms}};
    if (r.summary.success) {
      m[result_key] = Matrix4Json(r.x);
      m[fixed_key] = Matrix4Json(r.fixed_from_target);
      m["residuals"] = ResidualsJson(r.residuals);
      m["rotation_std_deg"] = {r.rotation_std_deg.x(), r.rotation_std_deg.y(),
                               r.rotation_std_deg.z()};
      m["translation_std_mm"] = {r.translation_std_mm.x(), r.translation_std_mm.y(),
                                 r.translation_std_mm.z()};
      m["covariance"] = r.summary.covariance_ok;
      m["iterations"] = r.summary.iterations;
      if (calibration.refined_objective == "reprojection") {
        m["reprojection_rms_px"] = r.summary.reprojection_rms_px;
        m["pixel_sigma_px"] = r.summary.pixel_sigma_px;  // the corner noise estimated (or given)
        if (calibration.robot_prior_mm > 0) {
          m["robot_prior"] = {{"translation_mm", calibration.robot_prior_mm},
                              {"rotation_deg", calibration.robot_prior_deg}};
        }
      }
      if (r.color_intrinsics) {
        // The recorded ones are every used view's (RefineHandEyeReprojection checks they agree).
        const Intrinsics recorded =
            data.Corners().front().intrinsics;  // (a copy: Corners() is a temporary)
        m["color_intrinsics"] = IntrinsicsToJson(*r.color_intrinsics);
        m["color_intrinsics_std_px"] = {{"fx", r.color_intrinsics_std[0]},
                                        {"fy", r.color_intrinsics_std[1]},
                                        {"cx", r.color_intrinsics_std[2]},
                                        {"cy", r.color_intrinsics_std[3]}};
        m["recorded_color_intrinsics"] = IntrinsicsToJson(recorded);
        if (calibration.distortion_estimated) {
          const std::array<double, 5>& sd = r.color_distortion_std;
          m["color_distortion_std"] = {
              {"k1", sd[0]}, {"k2", sd[1]}, {"p1", sd[2]}, {"p2", sd[3]}, {"k3", sd[4]}};
          m["lens_difference_px"] = LensModelDifferencePx(*r.color_intrinsics, recorded);
        }
      }
      if (r.summary.depth_residuals > 0) {
        m["depth_residuals"] = r.summary.depth_residuals;
        m["depth_scale"] = r.summary.depth_scale;
        m["depth_rms_mm"] = r.summary.depth_rms_mm;
      }
      if (calibration.model_fit) m["model_fit"] = internal::ModelFitToJson(*calibration.model_fit);
      m["covariance_scale"] = r.summary.variance_factor;
      m["rms_sigma"] = r.summary.final_rms;
      m["initial_rms_sigma"] = r.summary.initial_rms;
    }
    methods["refined"] = m;
  }
  json views = json::array();
  for (const HandEyeView& v : data.views) {
    json view = {{"name", v.name}, {"used", v.used}};
    if (!v.used) view["reason"] = v.reason;
    if (v.used && data.has_corners) {
      view["corners"] = v.corners.pixels.size();
      view["pnp_rms_px"] = v.reprojection_rms_px;
    }
    views.push_back(view);
  }
  json out = {{"configuration", HandEyeConfigurationName(calibration.configuration)},
              {"source", data.source.string()},
              {"poses", calibration.poses},
              {"methods", methods},
              {"spread",
               {{"rotation_deg", calibration.spread_rotation_deg},
                {"translation_mm", calibration.spread_translation_mm}}},
              {"views", views},
              {"warnings", calibration.warnings}};
  if (calibration.best >= 0) {
    out["best_closed_form"] =
        HandEyeMethodKey(calibration.methods[static_cast<size_t>(calibration.best)].summary.method);
  }
  return out;
}

std::string HandEyeCalibrationToYaml(const HandEyeCalibration& calibration,
                                     const HandEyeData& data) {
  const json j = HandEyeCalibrationToJson(calibration, data);
  const char* result_key = HandEyeResultName(calibration.configuration);
  std::optional<Rigid3d> chosen;
  std::string chosen_from;
  if (calibration.refined && calibration.refined->summary.success) {
    chosen = calibration.refined->x;
    chosen_from = "refined";
  } else if (calibration.best >= 0) {
    chosen = calibration.methods[static_cast<size_t>(calibration.best)].x;
    chosen_from =
        HandEyeMethodKey(calibration.methods[static_cast<size_t>(calibration.best)].summary.method);
  }
  // JSON is a subset of YAML's flow style; emit block YAML for readability via yaml-cpp.
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "configuration" << YAML::Value << j["configuration"].get<std::string>();
  if (chosen) {
    out << YAML::Comment("metres; quaternion x, y, z, w; from " + chosen_from);
    out << YAML::Key << result_key << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "translation" << YAML::Value << YAML::Flow << YAML::BeginSeq
        << chosen->translation.x() << chosen->translation.y() << chosen->translation.z()
        << YAML::EndSeq;
    const Eigen::Quaterniond& q = chosen->rotation;
    out << YAML::Key << "rotation_xyzw" << YAML::Value << YAML::Flow << YAML::BeginSeq << q.x()
        << q.y() << q.z() << q.w() << YAML::EndSeq;
    out << YAML::EndMap;
  }
  if (calibration.refined && calibration.refined->summary.success &&
      calibration.refined->color_intrinsics) {
    // Top level, as rgbdcal.yaml's `color_intrinsics: FILE` reads it.
    out << YAML::Comment("pixels; estimated with " + std::string(result_key));
    out << YAML::Key << "color_intrinsics" << YAML::Value << YAML::Flow
        << YAML::Load(IntrinsicsToJson(*calibration.refined->color_intrinsics).dump());
  }
  out << YAML::Key << "result" << YAML::Value << YAML::Load(j.dump());
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace rgbdcal
