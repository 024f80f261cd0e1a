// rgbdcal simulate --scenario S --out DIR: the paper's cell as RealSense recordings with exact
// truth.
#include <cstdio>
#include <regex>

#include "commands.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {

CommandAction SetupSimulate(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    sim::SimulateOptions options;
    std::string out;
    std::string size = "1280x720";
    std::string noise = "d415";
  };
  auto state = std::make_shared<State>();
  app.add_option("--scenario", state->options.scenario.scenario,
                 "paper-cuboid | paper-double-sided | handeye")
      ->required();
  app.add_option("-o,--out", state->out, "Dataset folder to write (created if needed)")->required();
  app.add_option("--sets", state->options.scenario.sets, "Takes per camera position (default 20)");
  app.add_option("--frames", state->options.frames, "Frames per recording (default 5)");
  app.add_option("--seed", state->options.scenario.seed, "Random seed; same seed, same files");
  app.add_option("--size", state->size, "Colour and depth resolution WxH (default 1280x720)");
  app.add_option("--noise", state->noise, "d415 (default) or none (exact depth)");
  app.add_option("--poses", state->options.scenario.handeye_poses,
                 "Robot poses of the handeye scenario (default 30)");
  return [state, &globals] {
    static const std::regex kSize(R"((\d+)x(\d+))");
    std::smatch match;
    if (!std::regex_match(state->size, match, kSize)) {
      throw InputError("--size must be WxH, e.g. 1280x720, not '" + state->size + "'");
    }
    state->options.scenario.width = std::stoi(match[1]);
    state->options.scenario.height = std::stoi(match[2]);
    if (state->noise != "d415" && state->noise != "none") {
      throw InputError("--noise must be d415 or none, not '" + state->noise + "'");
    }
    state->options.noise = state->noise == "d415";
    state->options.threads = globals.threads;
    state->options.progress.enabled = !globals.quiet;
    const sim::SimulateSummary summary = sim::SimulateDataset(state->options, state->out);
    if (!globals.quiet) {
      std::fprintf(stderr, "simulate: %zu views, %zu files, %.1f MB in %s, %.1f s\n", summary.views,
                   summary.files, summary.bytes / 1e6, state->out.c_str(), summary.seconds);
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
