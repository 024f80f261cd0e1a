// Runs the real rgbdcal binary for end-to-end tests and captures what it prints.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace rgbdcal::testing {

struct CliResult {
  int exit_code = -1;  // the process's exit status; 128 + signal if it died of a signal
  std::string out;     // stdout
  std::string err;     // stderr
};

// The built CLI: $RGBDCAL_BINARY_DIR/bin/rgbdcal (CTest sets the variable).
std::filesystem::path CliPath();

// Runs the CLI with `args` (no shell involved), stdin closed, and waits for it.
CliResult RunCli(const std::vector<std::string>& args);

// The same for another program, looked up in PATH when `program` has no slash.
CliResult RunProgram(const std::string& program, const std::vector<std::string>& args);

}  // namespace rgbdcal::testing
