// rgbdcal demo [--out DIR] [--sets N] [--quick]: simulate the paper's cell, evaluate it, compare.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "rgbdcal/pipeline/evaluate.h"
#include "rgbdcal/pipeline/fuse.h"
#include "rgbdcal/pipeline/hand_eye_dataset.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {

void WriteResults(const std::vector<EvaluationResult>& results, const std::string& out);

namespace {

// The paper's hand-eye step: simulate the `handeye` sequence (the same camera on the same flange),
// calibrate it by every method and refine; the refined tcp_from_cam, written to
// OUT/handeye/handeye.yaml (and .json), is what the TCP method of the paper datasets then uses.
std::filesystem::path CalibrateDemoHandEye(const std::filesystem::path& out, uint64_t seed,
                                           bool quick, const GlobalOptions& globals) {
  namespace fs = std::filesystem;
  sim::SimulateOptions simulate;
  simulate.scenario.scenario = "handeye";
  simulate.scenario.seed = seed;
  simulate.scenario.handeye_poses = quick ? 15 : 30;
  simulate.frames = 1;  // the last frame is the one detected
  simulate.threads = globals.threads;
  simulate.progress.enabled = !globals.quiet;
  const fs::path dataset = out / "handeye";
  const sim::SimulateSummary summary = sim::SimulateDataset(simulate, dataset);
  if (!globals.quiet) {
    std::fprintf(stderr, "demo: handeye: %zu views, %.0f MB, %.1f s%s\n", summary.views,
                 summary.bytes / 1e6, summary.seconds, summary.StaleNote().c_str());
  }
  HandEyeDatasetOptions read;
  read.parallel.num_threads = globals.threads;
  read.progress.enabled = !globals.quiet;
  const HandEyeData data = ReadHandEyeDataset(dataset, read);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const HandEyeCalibration calibration = CalibrateHandEye(data, options);
  if (!calibration.refined || !calibration.refined->summary.success) {
    throw std::runtime_error("demo: the simulated hand-eye calibration failed: " +
                             (calibration.refined ? calibration.refined->summary.message
                                                  : std::string("no closed form succeeded")));
  }
  const fs::path result = dataset / "handeye.yaml";
  WriteFileAtomically(result, HandEyeCalibrationToYaml(calibration, data));
  WriteFileAtomically(dataset / "handeye.json",
                      HandEyeCalibrationToJson(calibration, data).dump(2) + "\n");
  if (!globals.quiet) {
    const HandEyeRefineResult& r = *calibration.refined;
    std::fprintf(stderr,
                 "demo: hand-eye of %d poses: refined tcp_from_cam, std [%.3f %.3f %.3f] mm, "
                 "[%.4f %.4f %.4f] deg -> %s\n",
                 calibration.poses, r.translation_std_mm.x(), r.translation_std_mm.y(),
                 r.translation_std_mm.z(), r.rotation_std_deg.x(), r.rotation_std_deg.y(),
                 r.rotation_std_deg.z(), result.string().c_str());
  }
  return result;
}

// An earlier demo's results in `out`: they describe datasets this run replaces, so they go before
// it starts (a failed run then leaves none that pass for its own), and clouds of methods this run
// does not have would otherwise stay in the report. The datasets replace themselves (simulate),
// the exports are replaced by the report.
void RemoveEarlierResults(const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  for (const char* name : {"results.json", "report.html", "report.md"}) {
    RemoveEarlierOutput(out / name);
  }
  for (const auto& [folder, extension] :
       {std::pair<const char*, const char*>{"clouds", ".ply"}, {"rigs", ".yaml"}}) {
    std::error_code ec;
    if (!fs::is_directory(out / folder, ec)) continue;
    for (const fs::directory_entry& entry : fs::directory_iterator(out / folder, ec)) {
      if (entry.path().extension() == extension && entry.is_regular_file(ec)) {
        RemoveEarlierOutput(entry.path());
      }
    }
  }
}

}  // namespace

CommandAction SetupDemo(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string out = "demo";
    int sets = 20;
    bool quick = false;
    uint64_t seed = 1;
    double voxel_mm = 2;
    bool no_icp = false;
  };
  auto state = std::make_shared<State>();
  app.add_option("-o,--out", state->out, "Output folder (default ./demo)");
  app.add_option("--sets", state->sets, "Sets per dataset (default 20; --quick: 3)");
  app.add_flag("--quick", state->quick,
               "3 sets of 2-frame recordings (the end-to-end test's size); full resolution, "
               "since the paper's 15.56 mm markers need it at 1 m");
  app.add_option("--seed", state->seed, "Simulation seed")->check(NonNegative());
  app.add_flag("--no-icp", state->no_icp,
               "Leave out the ICP baselines (icp-*: seconds per set; never in --quick)");
  app.add_option("--voxel", state->voxel_mm,
                 "Voxel edge (mm) of the fused clouds written to OUT/clouds (default 2; 0: all "
                 "points)");
  return [state, &globals] {
    namespace fs = std::filesystem;
    if (!(state->voxel_mm >= 0)) throw InputError("--voxel must be >= 0");
    {
      // The datasets' options are checked before the hand-eye stage writes anything.
      sim::ScenarioOptions scenario;
      scenario.sets = state->sets;
      scenario.seed = state->seed;
      scenario.Check();
    }
    EnsureWritableDirectory(state->out);
    RemoveEarlierResults(state->out);
    const fs::path clouds = fs::path(state->out) / "clouds";
    EnsureWritableDirectory(clouds);
    const fs::path hand_eye = CalibrateDemoHandEye(state->out, state->seed, state->quick, globals);
    std::vector<EvaluationResult> results;
    std::vector<std::string> cloud_files;
    for (const char* scenario : {"paper-cuboid", "paper-double-sided"}) {
      sim::SimulateOptions simulate;
      simulate.scenario.scenario = scenario;
      simulate.scenario.seed = state->seed;
      simulate.scenario.sets = state->quick && state->sets == 20 ? 3 : state->sets;
      if (state->quick) simulate.frames = 2;
      simulate.threads = globals.threads;
      simulate.progress.enabled = !globals.quiet;
      // The TCP method uses the hand-eye result calibrated above.
      simulate.tcp_from_cam_file = (fs::path("..") / "handeye" / hand_eye.filename()).string();
      const fs::path dataset = fs::path(state->out) / scenario;
      const sim::SimulateSummary summary = sim::SimulateDataset(simulate, dataset);
      if (!globals.quiet) {
        std::fprintf(stderr, "demo: %s: %zu views, %.0f MB, %.1f s%s\n", scenario, summary.views,
                     summary.bytes / 1e6, summary.seconds, summary.StaleNote().c_str());
      }
      EvaluateOptions evaluate;
      if (!state->quick && !state->no_icp) {
        // Every method, with the ICP baselines (seconds per set: ~15 min more for both datasets
        // on 2 cores; not in the quick run).
        evaluate.with_icp = true;
      }
      evaluate.threads = globals.threads;
      evaluate.progress.enabled = !globals.quiet;
      results.push_back(EvaluateDataset(dataset, evaluate));
      // The first set fused by every method (the paper's Figs. 9-10), filtered.
      FuseOptions fuse;
      fuse.voxel_m = state->voxel_mm * 1e-3;
      fuse.threads = globals.threads;
      fuse.progress.enabled = !globals.quiet;
      const auto methods = results.back().config["methods"].get<std::vector<std::string>>();
      for (const FuseResult& fused : FuseDataset(dataset, fuse, methods)) {
        const fs::path file = clouds / (fused.dataset + "_" + fused.method + ".ply");
        WritePly(file, fused.cloud);
        cloud_files.push_back(file.string());
      }
    }
    WriteResults(results, state->out);
    std::cout << FormatTables(results);
    const ReportSummary report = WriteReportFor(state->out, globals);
    std::cout << "\nresults: " << (fs::path(state->out) / "results.json").string() << "\n";
    for (const std::string& file : cloud_files) std::cout << "cloud: " << file << "\n";
    std::cout << FormatRunSummary(ResultsJson(results), report);
    return 0;
  };
}

}  // namespace rgbdcal::cli
