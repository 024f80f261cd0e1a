#include "commands.h"

namespace rgbdcal::cli {

// Each subcommand lives in its own file (inspect.cc, export.cc, ...) and adds one line here.
const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {};
  return commands;
}

}  // namespace rgbdcal::cli
