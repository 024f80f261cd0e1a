// rgbdcal evaluate DIR --out OUT: every method against every reference, filtered and unfiltered.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "rgbdcal/pipeline/evaluate.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {
namespace {

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

}  // namespace

EvaluateOptions ParseEvaluateFlags(const std::string& methods, const std::string& references,
                                   const std::string& labels, const GlobalOptions& globals) {
  EvaluateOptions options;
  options.methods = SplitList(methods);
  options.references = SplitList(references);
  const std::optional<CornerDepthMode> mode = ParseCornerDepthMode(labels);
  if (!mode) throw InputError("--labels must be paper or robust, not '" + labels + "'");
  options.labels = *mode;
  options.threads = globals.threads;
  options.progress.enabled = !globals.quiet;
  return options;
}

void WriteResults(const std::vector<EvaluationResult>& results, const std::string& out) {
  EnsureWritableDirectory(out);
  // The rigs as measured first: results.json names them, and is what a reader waits for.
  for (const EvaluationResult& result : results) {
    if (!result.rig_as_built) {
      // An earlier run's rig file of this dataset would pass for this run's, which has none.
      RemoveEarlierOutput(std::filesystem::path(out) / "rigs" / (result.dataset + ".yaml"));
      continue;
    }
    const std::filesystem::path file =
        std::filesystem::path(out) / result.rig_as_built_json.value("file", std::string());
    EnsureWritableDirectory(file.parent_path());
    std::ostringstream header;
    header << "# The rig of dataset " << result.dataset << " as the "
           << result.rig_as_built_json.value("method", std::string())
           << " method measured it: each "
           << "board's rig_from_board refined per set and averaged over "
           << result.rig_as_built_json.value("sets", 0)
           << " sets (rgbdcal evaluate; results.json's datasets[].rig_as_built has how far each "
              "board moved from the rig file and its spread over the sets).\n"
              "# A rig file like any other: detect --rig, or a dataset's rgbdcal.yaml, can use "
              "it.\n";
    WriteFileAtomically(file, header.str() + RigToYaml(*result.rig_as_built));
  }
  // The colour intrinsics a method estimated, one file per camera, as color_intrinsics_per_camera
  // reads them; an earlier run's of the same dataset go first (they would pass for this run's).
  for (const EvaluationResult& result : results) {
    const std::filesystem::path earlier =
        std::filesystem::path(out) /
        EstimatedIntrinsicsPrefix(result.dataset, "bundle-sets-intrinsics");
    std::error_code ec;
    if (std::filesystem::is_directory(earlier.parent_path(), ec)) {
      const std::string stem = earlier.filename().string();
      for (const auto& entry : std::filesystem::directory_iterator(earlier.parent_path(), ec)) {
        if (entry.path().filename().string().rfind(stem, 0) == 0) RemoveEarlierOutput(entry.path());
      }
    }
    for (const nlohmann::json& estimate : result.color_intrinsics) {
      const std::filesystem::path file =
          std::filesystem::path(out) / estimate["file"].get<std::string>();
      EnsureWritableDirectory(file.parent_path());
      WriteFileAtomically(file, estimate["estimated"].dump(1) + "\n");
    }
  }
  WriteFileAtomically(std::filesystem::path(out) / "results.json",
                      ResultsJson(results).dump(1) + "\n");
}

CommandAction SetupEvaluate(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string dataset, out, methods, references, labels = "paper";
    std::string filters = "both";
    int frame = -1;
  };
  auto state = std::make_shared<State>();
  app.add_option("DIR", state->dataset, "Dataset folder (rgbdcal.yaml + recordings)")->required();
  app.add_option("-o,--out", state->out, "Output folder for results.json")->required();
  app.add_option("--methods", state->methods,
                 "Comma-separated: tcp, cuboid | double-sided, bundle, bundle-depth, truth "
                 "(default: all that apply); without a robot (world_camera) bundle-sets, "
                 "bundle-sets-depth, bundle-sets-intrinsics (each camera's colour intrinsics "
                 "estimated too, written to OUT/intrinsics/) and no tcp; the ICP baselines on "
                 "request (without a robot, from the rig chain's poses): icp-p2plane, "
                 "icp-colored, icp-p2plane-rough, icp-colored-rough, icp-multiway")
      ->check(NameList());
  app.add_option("--reference", state->references,
                 "Comma-separated: paper, model, truth (default: all that apply)")
      ->check(NameList());
  app.add_option("--filters", state->filters, "on | off | both (default both)");
  app.add_option("--labels", state->labels,
                 "3-D corners: paper (depth pixel at the rounded corner) or robust (local plane)");
  app.add_option("--frame", state->frame, "Frame of each recording to use (default: the last)")
      ->check(NonNegative());
  return [state, &globals] {
    EvaluateOptions options =
        ParseEvaluateFlags(state->methods, state->references, state->labels, globals);
    options.filters = state->filters;
    options.frame = state->frame;
    options.Check();
    OutputDirectory out(state->out);  // fail before the long work, not after
    for (const char* file : {"results.json", "report.html"}) {
      CheckOutputFile(std::filesystem::path(state->out) / file);
    }
    const EvaluationResult result = EvaluateDataset(state->dataset, options);
    for (const auto& [input, reason] : result.skipped) {
      std::fprintf(stderr, "skipped %s: %s\n", input.c_str(), reason.c_str());
    }
    if (result.takes.empty()) {
      throw InputError(state->dataset, "no complete set to evaluate (" +
                                           std::to_string(result.skipped.size()) +
                                           " inputs skipped, listed above)");
    }
    WriteResults({result}, state->out);
    out.Keep();
    std::cout << FormatTables({result});
    const ReportSummary report = WriteReportFor(state->out, globals);
    std::cout << FormatRunSummary(ResultsJson({result}), report);
    // The lines that would use the estimates of the cameras whose recorded intrinsics are off.
    std::string lines;
    for (const nlohmann::json& estimate : result.color_intrinsics) {
      if (!estimate.value("recorded_off", false)) continue;
      lines += "  " + std::to_string(estimate["camera"].get<int>()) + ": " +
               std::filesystem::absolute(std::filesystem::path(state->out) /
                                         estimate["file"].get<std::string>())
                   .lexically_normal()
                   .string() +
               "\n";
    }
    if (!lines.empty()) {
      std::cout << "\nTo lift and place every method's corners with the estimated colour "
                   "intrinsics, add to "
                << (std::filesystem::path(state->dataset) / "rgbdcal.yaml").string()
                << " and evaluate again:\ncolor_intrinsics_per_camera:\n"
                << lines;
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
