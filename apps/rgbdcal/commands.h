// The subcommand table of the rgbdcal CLI.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "rgbdcal/report/report.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal::cli {

// Flags every subcommand understands (given before or after the subcommand name).
struct GlobalOptions {
  bool quiet = false;  // no progress bars, no informational output on stderr
  int threads = 0;     // worker threads; 0 = all cores
};

// What a subcommand's setup returns: the action to run once the command line has been parsed.
// It returns the process exit code; it throws rgbdcal::InputError for bad input (exit 2).
using CommandAction = std::function<int()>;

struct Command {
  const char* name;
  const char* summary;
  // Adds the subcommand's flags to `app` (bound to state the action captures) and returns its
  // action.
  CommandAction (*setup)(CLI::App& app, const GlobalOptions& globals);
};

// Checks for counts, indices and seeds: "must be >= 0, not -3" (CLI11's own check prints the
// range up to the largest double, and unsigned options would take -1 as 2^64 - 1); at most `max`
// when one is given.
CLI::Validator AtLeast(double min, double max = -1);
inline CLI::Validator NonNegative(double max = -1) { return AtLeast(0, max); }

// Check for comma-separated lists of names (--methods, --reference): given, the list must not be
// empty nor hold an empty name ("tcp,,cuboid"), which would otherwise quietly mean the defaults or
// fewer methods.
CLI::Validator NameList();

// A rig file, or a dataset's rgbdcal.yaml (or its folder), whose `rig:` is one (detect, board).
RigSpec ReadRigArgument(const std::filesystem::path& path);

// Every subcommand, in the order `rgbdcal --help` lists them.
const std::vector<Command>& Commands();

// One per subcommand file.
CommandAction SetupInspect(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupExport(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupDetect(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupBoard(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupSimulate(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupEvaluate(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupFuse(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupDemo(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupHandEye(CLI::App& app, const GlobalOptions& globals);
CommandAction SetupReport(CLI::App& app, const GlobalOptions& globals);

// report.cc: writes dir/report.html and dir/extrinsics/ from dir/results.json and warns on stderr
// about what it left out (evaluate and demo call it after results.json).
ReportSummary WriteReportFor(const std::string& dir, const GlobalOptions& globals,
                             const ReportOptions& options = {});

}  // namespace rgbdcal::cli
