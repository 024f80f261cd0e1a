#include "commands.h"

namespace rgbdcal::cli {

// Each subcommand lives in its own file (inspect.cc, export.cc, ...) and adds one line here.
const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"inspect", "Show what a RealSense recording holds: device, streams, intrinsics, extrinsics",
       &SetupInspect},
      {"export", "Write a recording as colour PNGs, 16-bit depth PNGs and intrinsics.json",
       &SetupExport},
      {"detect", "Find a rig's ChArUco boards in one view: corners, poses, and why not",
       &SetupDetect},
      {"simulate", "Simulate the paper's robot cell as RealSense recordings with exact truth",
       &SetupSimulate},
  };
  return commands;
}

}  // namespace rgbdcal::cli
