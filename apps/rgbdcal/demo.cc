// rgbdcal demo [--out DIR] [--sets N] [--quick]: simulate the paper's cell, evaluate it, compare.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "rgbdcal/pipeline/evaluate.h"
#include "rgbdcal/pipeline/fuse.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {

void WriteResults(const std::vector<EvaluationResult>& results, const std::string& out);

CommandAction SetupDemo(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string out = "demo";
    int sets = 20;
    bool quick = false;
    uint64_t seed = 1;
    double voxel_mm = 2;
  };
  auto state = std::make_shared<State>();
  app.add_option("-o,--out", state->out, "Output folder (default ./demo)");
  app.add_option("--sets", state->sets, "Sets per dataset (default 20; --quick: 3)");
  app.add_flag("--quick", state->quick,
               "3 sets of 2-frame recordings (the end-to-end test's size); full resolution, "
               "since the paper's 15.56 mm markers need it at 1 m");
  app.add_option("--seed", state->seed, "Simulation seed");
  app.add_option("--voxel", state->voxel_mm,
                 "Voxel edge (mm) of the fused clouds written to OUT/clouds (default 2; 0: all "
                 "points)");
  return [state, &globals] {
    namespace fs = std::filesystem;
    if (!(state->voxel_mm >= 0)) throw InputError("--voxel must be >= 0");
    if (state->sets < 1) throw InputError("--sets must be >= 1");
    EnsureWritableDirectory(state->out);
    const fs::path clouds = fs::path(state->out) / "clouds";
    EnsureWritableDirectory(clouds);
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
      const fs::path dataset = fs::path(state->out) / scenario;
      const sim::SimulateSummary summary = sim::SimulateDataset(simulate, dataset);
      if (!globals.quiet) {
        std::fprintf(stderr, "demo: %s: %zu views, %.0f MB, %.1f s\n", scenario, summary.views,
                     summary.bytes / 1e6, summary.seconds);
      }
      EvaluateOptions evaluate;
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
    std::cout << "\nresults: " << (fs::path(state->out) / "results.json").string() << "\n";
    for (const std::string& file : cloud_files) std::cout << "cloud: " << file << "\n";
    return 0;
  };
}

}  // namespace rgbdcal::cli
