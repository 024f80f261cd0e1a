// rgbdcal handeye DIR | --pairs FILE: hand-eye calibration (AX = XB) by every method, optionally
// refined, with residuals, spread and warnings (pipeline/hand_eye_dataset.h).
#include <array>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "rgbdcal/pipeline/hand_eye_dataset.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {
namespace {

void PrintText(const HandEyeCalibration& calibration, const HandEyeData& data) {
  const char* result_key = HandEyeResultName(calibration.configuration);
  std::printf("%s, %d poses used of %zu (%s)\n",
              HandEyeConfigurationName(calibration.configuration), calibration.poses,
              data.views.size(), data.source.string().c_str());
  std::printf("%-14s %-44s %-10s %s\n", "method", (std::string(result_key) + " t [mm]").c_str(),
              "angle", "AX=XB rms mm / deg");
  const auto row = [&](const char* name, const Rigid3d& x, const HandEyeResiduals& r) {
    const Eigen::Vector3d t = x.translation * 1e3;
    std::printf("%-14s [%10.3f %10.3f %10.3f]        %8.4f   %.3f / %.4f\n", name, t.x(), t.y(),
                t.z(), RadToDeg(x.RotationAngleRad()), r.translation_rms_mm, r.rotation_rms_deg);
  };
  for (const HandEyeResult& r : calibration.methods) {
    if (r.summary.success) {
      row(HandEyeMethodKey(r.summary.method), r.x, r.residuals);
    } else {
      std::printf("%-14s failed: %s\n", HandEyeMethodKey(r.summary.method),
                  r.summary.message.c_str());
    }
  }
  if (calibration.refined && calibration.refined->summary.success) {
    const HandEyeRefineResult& r = *calibration.refined;
    row("refined", r.x, r.residuals);
    std::printf("  std: t [%.3f %.3f %.3f] mm, rotation [%.4f %.4f %.4f] deg (%s objective)\n",
                r.translation_std_mm.x(), r.translation_std_mm.y(), r.translation_std_mm.z(),
                r.rotation_std_deg.x(), r.rotation_std_deg.y(), r.rotation_std_deg.z(),
                calibration.refined_objective.c_str());
    if (r.summary.depth_residuals > 0) {
      std::printf("  depth: %d corners, scale %.5f, rms %.3f mm\n", r.summary.depth_residuals,
                  r.summary.depth_scale, r.summary.depth_rms_mm);
    }
    if (r.color_intrinsics) {
      const Intrinsics recorded =
          data.Corners().front().intrinsics;  // (a copy: Corners() is a temporary)
      const Intrinsics& k = *r.color_intrinsics;
      const Eigen::Vector4d& sd = r.color_intrinsics_std;
      std::printf(
          "  colour intrinsics (px): fx %.2f +- %.2f, fy %.2f +- %.2f, cx %.2f +- %.2f, cy %.2f "
          "+- %.2f; the recording's %.2f %.2f %.2f %.2f\n",
          k.fx, sd[0], k.fy, sd[1], k.cx, sd[2], k.cy, sd[3], recorded.fx, recorded.fy, recorded.cx,
          recorded.cy);
      if (calibration.distortion_estimated) {
        const std::array<double, 5>& sd = r.color_distortion_std;
        std::printf(
            "  lens (%s): k1 %.5f +- %.5f, k2 %.5f +- %.5f, p1 %.6f +- %.6f, p2 %.6f +- %.6f, k3 "
            "%.5f (held)%s; up to %.2f px from the recording's\n",
            std::string(DistortionModelName(k.model)).c_str(), k.coeffs[0], sd[0], k.coeffs[1],
            sd[1], k.coeffs[2], sd[2], k.coeffs[3], sd[3], k.coeffs[4],
            k.model == DistortionModel::kRationalPolynomial ? ", k4 k5 k6 held" : "",
            LensModelDifferencePx(k, recorded));
      }
      std::printf(
          "  with them the corners reproject to %.3f px RMS (the AX=XB residuals above are of the "
          "board poses PnP found with the recording's)\n",
          r.summary.reprojection_rms_px);
    }
  }
  std::printf("spread of the closed forms around the best: %.3f mm, %.4f deg\n",
              calibration.spread_translation_mm, calibration.spread_rotation_deg);
  for (const std::string& w : calibration.warnings) std::printf("warning: %s\n", w.c_str());
}

}  // namespace

CommandAction SetupHandEye(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string dir;
    std::string pairs;
    std::string method = "all";
    bool refine = false;
    bool depth = false;
    bool intrinsics = false;
    bool distortion = false;
    std::string out;
    bool json = false;
  };
  auto state = std::make_shared<State>();
  app.add_option("DIR", state->dir,
                 "Hand-eye dataset folder (rgbdcal.yaml, <prefix>_0_<k>.bag/.txt)");
  app.add_option("--pairs", state->pairs,
                 "JSON file of pose pairs: {configuration, pairs: [{base_from_tcp, "
                 "cam_from_target}]}, 4x4 in metres");
  app.add_option("--method", state->method,
                 "horaud | tsai | park | andreff | daniilidis | opencv_horaud | all (default)");
  app.add_flag("--refine", state->refine,
               "Refine the best closed form (reprojection of every corner; pose pairs: pose "
               "discrepancies) and report standard deviations; on a dataset, warn when the "
               "refined model does not fit (its corners against each pose's own fit)");
  app.add_flag("--depth", state->depth,
               "With --refine on a dataset: add each corner's measured depth to the refinement "
               "(and estimate the depth scale)");
  app.add_flag("--intrinsics", state->intrinsics,
               "With --refine on a dataset: also estimate the colour camera's fx, fy, cx, cy (when "
               "its factory calibration is off); rgbdcal.yaml's `color_intrinsics: FILE.yaml` "
               "then uses them");
  app.add_flag("--distortion", state->distortion,
               "With --intrinsics: also estimate the colour lens's k1, k2, p1, p2 (a D415's "
               "colour stream states none, though its lens has some)");
  app.add_option("-o,--out", state->out, "Write the result as YAML (atomically)");
  app.add_flag("--json", state->json, "Print one JSON object on stdout");
  return [state, &globals] {
    if (state->dir.empty() == state->pairs.empty()) {
      throw InputError("give either a dataset folder DIR or --pairs FILE");
    }
    HandEyeCalibrationOptions options;
    options.refine = state->refine;
    if (state->method != "all") {
      const auto method = ParseHandEyeMethodKey(state->method);
      if (!method) {
        throw InputError(
            "--method must be horaud, tsai, park, andreff, daniilidis, "
            "opencv_horaud or all, not '" +
            state->method + "'");
      }
      options.methods = {*method};
    }
    if (state->depth && !state->refine) throw InputError("--depth needs --refine");
    if (state->depth && !state->pairs.empty()) {
      throw InputError("--depth needs a dataset folder (pose pairs carry no depth)");
    }
    if (state->intrinsics && !state->refine) throw InputError("--intrinsics needs --refine");
    if (state->intrinsics && !state->pairs.empty()) {
      throw InputError("--intrinsics needs a dataset folder (pose pairs carry no corners)");
    }
    options.refine_options.use_depth = state->depth;
    if (state->distortion && !state->intrinsics)
      throw InputError("--distortion needs --intrinsics");
    options.refine_options.estimate_intrinsics = state->intrinsics;
    options.refine_options.estimate_distortion = state->distortion;
    HandEyeDatasetOptions read;
    read.depth = state->depth;
    read.parallel.num_threads = globals.threads;
    read.progress.enabled = !globals.quiet;
    const HandEyeData data = state->pairs.empty() ? ReadHandEyeDataset(state->dir, read)
                                                  : ReadHandEyePairsFile(state->pairs);
    const HandEyeCalibration calibration = CalibrateHandEye(data, options);
    if (!state->out.empty()) {
      WriteFileAtomically(state->out, HandEyeCalibrationToYaml(calibration, data));
    }
    if (state->json) {
      std::cout << HandEyeCalibrationToJson(calibration, data).dump(2) << "\n";
    } else {
      PrintText(calibration, data);  // the result itself, which --quiet does not silence
    }
    if (calibration.best < 0) {
      std::fprintf(stderr, "handeye: no method succeeded (%d usable poses)\n", calibration.poses);
      return 1;
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
