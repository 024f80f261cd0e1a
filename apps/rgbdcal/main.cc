// rgbdcal: calibrate and evaluate the poses of RGB-D camera views for point-cloud fusion.
//
// Exit codes: 0 success, 1 internal failure, 2 bad input or usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <string>

#include "commands.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"
#include "rgbdcal/util/version.h"

namespace {

constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;

// "rgbdcal evaluate" when the failing flag belongs to a subcommand: where its --help is.
std::string CommandPath(CLI::App& app) {
  std::string path = "rgbdcal";
  for (const CLI::App* sub : app.get_subcommands()) path += " " + sub->get_name();
  return path;
}

int Run(int argc, char** argv) {
  using rgbdcal::cli::CommandAction;
  CLI::App app(
      "rgbdcal: where is each RGB-D camera, how accurate is the fused cloud (mm), and which pose "
      "method to trust.",
      "rgbdcal");
  app.set_version_flag("--version", std::string("rgbdcal ") + rgbdcal::kVersion);
  app.require_subcommand(0, 1);
  app.fallthrough();

  rgbdcal::cli::GlobalOptions globals;
  app.add_flag("-q,--quiet", globals.quiet, "No progress bars or informational messages");
  // A bound, so that a typo cannot ask the system for more threads than it will start.
  app.add_option("-j,--threads", globals.threads, "Worker threads (0 = all cores, at most 256)")
      ->check(rgbdcal::cli::NonNegative(256));

  std::map<CLI::App*, CommandAction> actions;
  for (const rgbdcal::cli::Command& command : rgbdcal::cli::Commands()) {
    CLI::App* sub = app.add_subcommand(command.name, command.summary);
    actions[sub] = command.setup(*sub, globals);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, as for every other bad input; the options are one --help away.
    const std::string path = CommandPath(app);
    std::cerr << path << ": error: " << e.what() << " (see '" << path << " --help')\n";
    return kExitBadInput;
  }

  // --threads N bounds the libraries' threads too, so that -j 1 leaves the other cores free.
  const rgbdcal::ProcessThreadLimit thread_limit(globals.threads);
  for (const auto& [sub, action] : actions) {
    if (sub->parsed()) return action();
  }
  // No subcommand is a usage error (a script that forgot its command must not pass): one line
  // that names the commands.
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  std::cerr << "rgbdcal: error: no command given; one of " << names << " (see 'rgbdcal --help')\n";
  return kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const rgbdcal::InputError& e) {
    std::cerr << "rgbdcal: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "rgbdcal: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}
