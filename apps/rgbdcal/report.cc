// rgbdcal report RESULTS_DIR: the HTML report (RESULTS_DIR/report.html) and the standard exports
// (RESULTS_DIR/extrinsics/) of an evaluation's results.json; evaluate and demo write them too.
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "rgbdcal/report/report.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {

ReportSummary WriteReportFor(const std::string& dir, const GlobalOptions& globals,
                             const ReportOptions& base) {
  ReportOptions options = base;
  options.progress.enabled = !globals.quiet;
  const ReportSummary summary = WriteReport(dir, options);
  for (const std::string& warning : summary.warnings) {
    std::fprintf(stderr, "report: warning: %s\n", warning.c_str());
  }
  return summary;
}

CommandAction SetupReport(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string dir;
    ReportOptions options;
    std::string javascript_dir;
  };
  auto state = std::make_shared<State>();
  app.add_option("RESULTS_DIR", state->dir,
                 "Folder with results.json (and clouds/, handeye.json) from evaluate or demo")
      ->required();
  app.add_option(
      "--javascript-dir", state->javascript_dir,
      "Where Debian's libjs-three is (default " + state->options.javascript_dir.string() + ")");
  app.add_option("--max-points", state->options.max_points_per_cloud,
                 "Points shown per fused cloud (decimated; default " +
                     std::to_string(state->options.max_points_per_cloud) + ")")
      ->check(AtLeast(1));
  return [state, &globals] {
    if (!state->javascript_dir.empty()) state->options.javascript_dir = state->javascript_dir;
    const ReportSummary summary = WriteReportFor(state->dir, globals, state->options);
    size_t points = 0;
    for (const ReportCloud& cloud : summary.clouds) points += cloud.points_embedded;
    std::printf("report: %s (%.1f MB; %zu clouds, %zu points shown%s; %zu export files)\n",
                summary.html.string().c_str(), summary.bytes / 1e6, summary.clouds.size(), points,
                summary.handeye ? "; hand-eye summary" : "", summary.exports.size());
    return 0;
  };
}

}  // namespace rgbdcal::cli
