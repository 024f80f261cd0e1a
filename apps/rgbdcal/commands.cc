#include "commands.h"

#include <sstream>

#include "rgbdcal/io/dataset.h"
#include "rgbdcal/target/rig_io.h"

namespace rgbdcal::cli {

RigSpec ReadRigArgument(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return ReadDatasetConfig(path).rig;
  if (path.filename() == "rgbdcal.yaml") {
    return ReadDatasetConfig(path.has_parent_path() ? path.parent_path()
                                                    : std::filesystem::path("."))
        .rig;
  }
  return ReadRigFile(path);
}

CLI::Validator NameList() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        if (value.empty()) return "empty list (leave the flag out for the defaults)";
        if (value.front() == ',' || value.back() == ',' || value.find(",,") != std::string::npos) {
          return "empty name in '" + value + "'";
        }
        return "";
      },
      "LIST");
}

CLI::Validator AtLeast(double min, double max) {
  return CLI::Validator(
      [min, max](std::string& value) -> std::string {
        double number = 0;
        if (!CLI::detail::lexical_cast(value, number)) return "'" + value + "' is not a number";
        std::ostringstream out;
        if (!(number >= min)) {
          out << "must be >= " << min << ", not " << value;
        } else if (max >= min && number > max) {
          out << "must be at most " << max << ", not " << value;
        }
        return out.str();
      },
      min == 0 ? "NONNEGATIVE" : "NUMBER");
}

// Each subcommand lives in its own file (inspect.cc, export.cc, ...) and adds one line here.
const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"demo", "Simulate the paper's cell, evaluate every method, compare with the paper",
       &SetupDemo},
      {"inspect",
       "Show what a recording holds (RealSense SDK or ROS camera driver): streams, intrinsics, "
       "extrinsics",
       &SetupInspect},
      {"export", "Write a recording as colour PNGs, 16-bit depth PNGs and intrinsics.json",
       &SetupExport},
      {"detect", "Find a rig's ChArUco boards in one view: corners, poses, and why not",
       &SetupDetect},
      {"board", "Write a rig's boards at true size for printing (SVG, and PNG with its dpi)",
       &SetupBoard},
      {"simulate", "Simulate the paper's robot cell as RealSense recordings with exact truth",
       &SetupSimulate},
      {"evaluate", "Place every view by each method and measure the fused points in mm",
       &SetupEvaluate},
      {"fuse", "Merge one set's views, placed by one method, into a coloured PLY cloud",
       &SetupFuse},
      {"handeye", "Hand-eye calibration (AX = XB) by every method, refined, with residuals",
       &SetupHandEye},
      {"report", "Write the HTML report (tables, charts, 3-D viewer) and the extrinsics exports",
       &SetupReport},
  };
  return commands;
}

}  // namespace rgbdcal::cli
