#include "commands.h"

namespace rgbdcal::cli {

// Each subcommand lives in its own file (inspect.cc, export.cc, ...) and adds one line here.
const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"inspect", "Show what a RealSense recording holds: device, streams, intrinsics, extrinsics",
       &SetupInspect},
      {"export", "Write a recording as colour PNGs, 16-bit depth PNGs and intrinsics.json",
       &SetupExport},
  };
  return commands;
}

}  // namespace rgbdcal::cli
