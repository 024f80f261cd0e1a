// rgbdcal fuse DIR --method M [--set N] --out CLOUD.ply: one set's views in the base frame (without
// a robot, the world camera's).
#include <cctype>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "rgbdcal/pipeline/fuse.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {

CommandAction SetupFuse(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string dataset, out;
    FuseOptions options;
    double voxel_mm = 0;
  };
  auto state = std::make_shared<State>();
  app.add_option("DIR", state->dataset, "Dataset folder (rgbdcal.yaml + recordings)")->required();
  app.add_option(
         "--method", state->options.method,
         "tcp, cuboid | double-sided, bundle, bundle-depth, truth, icp-p2plane, "
         "icp-colored, icp-p2plane-rough, icp-colored-rough, icp-multiway; without a "
         "robot (world_camera) bundle-sets, bundle-sets-depth, bundle-sets-intrinsics and no "
         "tcp (icp then starts from the rig chain)")
      ->required();
  app.add_option("--set", state->options.set, "Take number to fuse (default: the first set)")
      ->check(AtLeast(1));
  app.add_option("--filters", state->options.filters,
                 "on (the paper's filter preset, default) or off");
  app.add_option("--frame", state->options.frame, "Frame of each recording (default: the last)")
      ->check(NonNegative());
  app.add_option("--voxel", state->voxel_mm,
                 "Voxel edge in mm: one point (mean) per voxel; 0 keeps every point (default)");
  app.add_option("--min-z", state->options.min_z_m, "Nearest depth kept, m (default 0.4)");
  app.add_option("--max-z", state->options.max_z_m, "Farthest depth kept, m (default 1.5)");
  app.add_option("-o,--out", state->out, "Binary PLY to write: x y z, red green blue, view")
      ->required();
  return [state, &globals] {
    FuseOptions options = state->options;
    options.voxel_m = state->voxel_mm * 1e-3;
    options.threads = globals.threads;
    options.progress.enabled = !globals.quiet;
    options.Check();
    // The cloud is PLY whatever the name says; a name of another kind is most likely a slip
    // that would replace an input (a recording), so it is refused.
    const std::filesystem::path out(state->out);
    std::string extension = out.extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (extension != ".ply") throw InputError(out, "--out must name a .ply file");
    CheckOutputFile(out);  // before the long work
    const FuseResult result = FuseDataset(state->dataset, options);
    WritePly(state->out, result.cloud);
    for (const auto& [input, reason] : result.skipped) {
      std::fprintf(stderr, "skipped %s: %s\n", input.c_str(), reason.c_str());
    }
    for (const std::string& warning : result.warnings) {
      std::fprintf(stderr, "warning: %s\n", warning.c_str());
    }
    if (!globals.quiet) {
      std::fprintf(stderr, "fuse: %s set %d by %s: %zu views, %zu points -> %s\n",
                   result.dataset.c_str(), result.set, result.method.c_str(),
                   result.cloud.view_names.size(), result.cloud.size(), state->out.c_str());
      if (result.expected_board_rms_mm > 0) {
        std::fprintf(stderr,
                     "fuse: the views' pose error expected at their boards: %.2f mm RMS (from "
                     "the error budget)\n",
                     result.expected_board_rms_mm);
      }
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
