// The HTML report of an evaluation: one self-contained, offline report.html beside results.json.
//
// It shows the method comparison laid out like the paper's Tables 1-3 with the published values
// beside ours (pooled and mean of sets named as such), pose errors against the truth, charts (RMSE
// per method and camera, per set, error histograms and CDFs, filtered vs unfiltered), the error of
// every labelled corner on each board face, the corners without valid depth per view, the
// hand-eye summary when there is one, timings per stage, and a 3-D viewer of the fused clouds
// (RESULTS_DIR/clouds/<dataset>_<method>.ply, as the demo writes them) with the cameras as frusta.
//
// Everything is embedded: the data, our scripts and styles (compiled in), and three.js read at
// report time from Debian's libjs-three (ReportOptions::javascript_dir). Without it the report is
// still written; its 3-D viewer says what is missing. Clouds are decimated to a point budget so
// the page stays small (well under 50 MB) and responsive.
//
// The report only presents what results.json says (DESIGN: reports serialise summaries, they
// never recompute), except for two presentation steps on the clouds: decimation, and, when the
// results hold the truth's poses, each point's displacement from where the truth's pose of its
// view puts it (mm), for the viewer's colour-by-error.
#pragma once

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rgbdcal/util/progress.h"

namespace rgbdcal {

struct ReportOptions {
  // Where Debian's libjs-* packages put their files (three/three.min.js and
  // three/examples/js/controls/OrbitControls.js from libjs-three).
  std::filesystem::path javascript_dir = "/usr/share/javascript";
  size_t max_points_per_cloud = 250000;  // each embedded cloud is decimated to at most this
  size_t max_points_total = 1500000;     // over all clouds (about 16 bytes per point in the page)
  ProgressOptions progress;

  void Check() const;  // throws InputError
};

// One fused cloud in the report.
struct ReportCloud {
  std::string dataset, method;
  std::filesystem::path file;
  size_t points_in_file = 0;
  size_t points_embedded = 0;
  bool has_error = false;  // per-point displacement from the truth's placement
};

struct ReportSummary {
  std::filesystem::path html;
  std::filesystem::path markdown;  // report.md: the tables as Markdown, for notes and tickets
  uint64_t bytes = 0;
  std::vector<ReportCloud> clouds;
  bool viewer = false;                         // three.js found and embedded
  bool handeye = false;                        // a hand-eye summary was found
  std::vector<std::filesystem::path> exports;  // the extrinsics files written
  std::vector<std::string> warnings;
  double seconds = 0;
};

// Reads results_dir/results.json (throws InputError naming it if missing or malformed), the clouds
// in results_dir/clouds/ whose names match a dataset of the results, and a hand-eye result
// (results.json's `handeye`, or results_dir/handeye.json, the `handeye --json` output, or
// results_dir/handeye.yaml, its `--out`; also in results_dir/handeye/, where the demo writes them),
// and writes results_dir/report.html, results_dir/report.md and the exports (exports.h)
// atomically.
ReportSummary WriteReport(const std::filesystem::path& results_dir, const ReportOptions& options);

// A one-screen text summary of results.json for the end of a run: per dataset the pooled RMSE of
// every method against each reference (filtered when there is a filtered run), ranked, and the
// mean pose error against the truth; then the files written.
std::string FormatRunSummary(const nlohmann::json& results, const ReportSummary& report);

// The tables of `results` as Markdown (report.md): per dataset the skipped inputs, warnings and
// views a method could not place, every summary row, the pose errors against the truth, and the
// paper's Tables 2-3 beside ours.
std::string RenderReportMarkdown(const nlohmann::json& results);

// The page for `results` without clouds, hand-eye or three.js (for tests of the tables).
std::string RenderReportHtml(const nlohmann::json& results);

// Standard base64 (RFC 4648, with padding).
std::string Base64Encode(const std::vector<uint8_t>& bytes);

}  // namespace rgbdcal
