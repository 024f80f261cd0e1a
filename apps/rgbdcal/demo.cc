// rgbdcal demo [--out DIR] [--sets N] [--quick]: simulate the paper's cell, evaluate it, compare.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "rgbdcal/pipeline/evaluate.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/util/atomic_file.h"

namespace rgbdcal::cli {

void WriteResults(const std::vector<EvaluationResult>& results, const std::string& out);

CommandAction SetupDemo(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string out = "demo";
    int sets = 20;
    bool quick = false;
    uint64_t seed = 1;
  };
  auto state = std::make_shared<State>();
  app.add_option("-o,--out", state->out, "Output folder (default ./demo)");
  app.add_option("--sets", state->sets, "Sets per dataset (default 20; --quick: 3)");
  app.add_flag("--quick", state->quick,
               "3 sets of 2-frame recordings (the end-to-end test's size); full resolution, "
               "since the paper's 15.56 mm markers need it at 1 m");
  app.add_option("--seed", state->seed, "Simulation seed");
  return [state, &globals] {
    namespace fs = std::filesystem;
    EnsureWritableDirectory(state->out);
    std::vector<EvaluationResult> results;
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
    }
    WriteResults(results, state->out);
    std::cout << FormatTables(results);
    std::cout << "\nresults: " << (fs::path(state->out) / "results.json").string() << "\n";
    return 0;
  };
}

}  // namespace rgbdcal::cli
