// The CLI contract (DESIGN.md): --help and --version on stdout with exit 0; unknown subcommands,
// bad flags and no subcommand at all print one line on stderr, naming the problem and where --help
// is, and exit 2.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <tuple>

#include "rgbdcal/util/version.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {

using ::testing::HasSubstr;

TEST(Cli, HelpListsUsageOnStdout) {
  const CliResult result = RunCli({"--help"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("Usage:"));
  EXPECT_THAT(result.out, HasSubstr("--quiet"));
  EXPECT_THAT(result.out, HasSubstr("--version"));
  EXPECT_EQ(result.err, "");
}

TEST(Cli, VersionPrintsTheProjectVersion) {
  const CliResult result = RunCli({"--version"});
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_THAT(result.out, HasSubstr(std::string("rgbdcal ") + kVersion));
}

TEST(Cli, UnknownSubcommandIsAUsageError) {
  const CliResult result = RunCli({"frobnicate", "x.bag"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("frobnicate"));
  EXPECT_THAT(result.err, HasSubstr("(see 'rgbdcal --help')"));
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_EQ(result.out, "");
}

TEST(Cli, NoSubcommandIsAUsageErrorNamingTheCommands) {
  const CliResult result = RunCli({});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("rgbdcal: error: no command given; one of demo, inspect"));
  EXPECT_THAT(result.err, HasSubstr("evaluate"));
  EXPECT_THAT(result.err, HasSubstr("(see 'rgbdcal --help')"));
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_EQ(result.out, "");
  // A global flag alone is no command either.
  EXPECT_EQ(RunCli({"--quiet"}).exit_code, 2);
}

TEST(Cli, BadFlagIsAUsageError) {
  const CliResult unknown = RunCli({"--no-such-flag"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--no-such-flag"));
  const CliResult negative = RunCli({"--threads", "-3"});
  EXPECT_EQ(negative.exit_code, 2);
  EXPECT_THAT(negative.err, HasSubstr("--threads: must be >= 0, not -3"));
  // A subcommand's flag: its own --help is named, and the help text is not dumped.
  const CliResult missing = RunCli({"evaluate", "somewhere"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("rgbdcal evaluate: error: --out is required"));
  EXPECT_THAT(missing.err, HasSubstr("(see 'rgbdcal evaluate --help')"));
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1) << missing.err;
  // Unsigned and index options do not wrap a negative value round to a huge one.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"simulate", "--seed", "-1", "--out", "x"},
        std::vector<std::string>{"fuse", "d", "--method", "tcp", "--set", "0", "--out", "x.ply"},
        std::vector<std::string>{"evaluate", "d", "--frame", "-2", "--out", "x"},
        std::vector<std::string>{"report", "d", "--max-points", "-1"}}) {
    const CliResult result = RunCli(args);
    EXPECT_EQ(result.exit_code, 2) << args[1] << ": " << result.err;
    EXPECT_THAT(result.err, HasSubstr(": must be >= ")) << result.err;
  }
  EXPECT_THAT(RunCli({"--threads", "100000"}).err, HasSubstr("must be at most 256"));
  // A list with an empty name is a slip, not a request for the defaults or for fewer methods.
  for (const auto& [flag, value, message] :
       {std::tuple<std::string, std::string, std::string>{"--methods", "", "empty list"},
        {"--methods", "tcp,,cuboid", "empty name in 'tcp,,cuboid'"},
        {"--reference", "paper,", "empty name in 'paper,'"}}) {
    const CliResult result = RunCli({"evaluate", "d", "--out", "x", flag, value});
    EXPECT_EQ(result.exit_code, 2) << flag << " '" << value << "': " << result.err;
    EXPECT_THAT(result.err, HasSubstr(flag + ": " + message)) << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  }
  // demo checks its datasets' size before the hand-eye stage writes anything.
  const std::string demo_out = ::testing::TempDir() + "/rgbdcal_cli_bad_demo";
  const CliResult demo = RunCli({"demo", "--sets", "100000", "--out", demo_out});
  EXPECT_EQ(demo.exit_code, 2);
  EXPECT_THAT(demo.err, HasSubstr("--sets must be between 1 and 1000"));
  EXPECT_FALSE(std::filesystem::exists(demo_out));
  // A value the option does not know: named, and nothing written.
  const std::string out = ::testing::TempDir() + "/rgbdcal_cli_bad_cell";
  const CliResult cell =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--cell", "mixed", "--out", out});
  EXPECT_EQ(cell.exit_code, 2);
  EXPECT_THAT(cell.err, HasSubstr("--cell must be per-rig or shared, not 'mixed'"));
  EXPECT_FALSE(std::filesystem::exists(out));
  // Fixed cameras have no robot: nothing that needs one.
  for (const auto& [args, message] :
       {std::pair<std::vector<std::string>, std::string>{
            {"--scenario", "handeye"}, "--fixed-cameras applies to the paper scenarios"},
        {{"--scenario", "paper-cuboid", "--recording", "ros", "--robot-poses", "tf"},
         "--fixed-cameras has no robot"}}) {
    std::vector<std::string> command = {"simulate", "--fixed-cameras", "--out", out};
    command.insert(command.end(), args.begin(), args.end());
    const CliResult fixed = RunCli(command);
    EXPECT_EQ(fixed.exit_code, 2) << message;
    EXPECT_THAT(fixed.err, HasSubstr(message));
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // Sizes: not WxH, too many digits for an int, or out of range.
  for (const auto& [flag, value, message] :
       {std::tuple<std::string, std::string, std::string>{"--depth-size", "848",
                                                          "--depth-size must be WxH"},
        {"--size", "99999999999x720", "--size must be WxH"},
        {"--depth-size", "100x80", "--depth-size must be between 160x120 and 4096x4096"},
        {"--color-lens", "0.05",
         "--color-lens must be K1,K2[,P1,P2[,K3[,K4,K5,K6]]] (2 to 8 numbers)"},
        {"--color-lens", "0.05,x", "--color-lens must be K1,K2[,P1,P2[,K3[,K4,K5,K6]]]"},
        {"--color-lens", "0.05,-0.1,,0", "--color-lens must be K1,K2[,P1,P2[,K3[,K4,K5,K6]]]"},
        {"--color-lens", "0,0,0,0,0,0,0,0,0", "(2 to 8 numbers)"},
        {"--color-lens", "0.05,-3", "--color-lens coefficients must be finite and within [-1, 1]"},
        {"--color-lens", "0.05,0,0,0,0,0.1",
         "--color-lens K4,K5,K6 need --color-lens-model rational_polynomial"},
        {"--color-lens-model", "fisheye", "--color-lens-model must be inverse_brown_conrady"},
        {"--depth-lens-model", "inverse_brown_conrady",
         "--depth-lens-model must be brown_conrady or rational_polynomial"},
        {"--depth-lens", "0.05,1.5", "--depth-lens coefficients must be finite and within [-1, 1]"},
        // Our spelling only (the SDK's is for its recordings).
        {"--color-lens-model", "Brown Conrady", "--color-lens-model must be"}}) {
    const CliResult size =
        RunCli({"simulate", "--scenario", "paper-cuboid", flag, value, "--out", out});
    EXPECT_EQ(size.exit_code, 2) << flag << " " << value;
    EXPECT_THAT(size.err, HasSubstr(message)) << size.err;
    EXPECT_EQ(std::count(size.err.begin(), size.err.end(), '\n'), 1) << size.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // A rational lens: what a recording can state, and a lens that folds the image over.
  for (const auto& [args, message] :
       {std::pair<std::vector<std::string>, std::string>{
            {"--color-lens-model", "rational_polynomial", "--color-lens",
             "0.5157,-2.6167,0.0007,-0.0002,1.5485,0.3964,-2.4426,1.4748", "--color-lens-recorded"},
            "needs a ROS --recording (the RealSense SDK's format has no rational lens model)"},
        {{"--depth-lens-model", "rational_polynomial", "--depth-lens", "0.1,0.1",
          "--depth-lens-recorded"},
         "--depth-lens-model rational_polynomial --depth-lens-recorded needs a ROS --recording"},
        {{"--color-lens", "0.05,-0.1", "--color-lens-recorded", "--recording", "ros2"},
         "--color-lens-recorded with a ROS or k4a --recording needs --color-lens-model "
         "brown_conrady"},
        {{"--color-lens", "0.05,-0.1", "--color-lens-recorded", "--recording", "k4a"},
         "--color-lens-recorded with a ROS or k4a --recording needs --color-lens-model "
         "brown_conrady"},
        {{"--color-lens-model", "rational_polynomial", "--color-lens", "0,0,0,0,0,9"},
         "--color-lens: the rational_polynomial lens is not invertible over the image"},
        {{"--color-lens-model", "rational_polynomial", "--color-lens", "0,0,0,0,0,0,0,-11"},
         "within [-10, 10]"}}) {
    std::vector<std::string> command = {"simulate", "--scenario", "paper-cuboid", "--out", out};
    command.insert(command.end(), args.begin(), args.end());
    const CliResult result = RunCli(command);
    EXPECT_EQ(result.exit_code, 2) << args.front();
    EXPECT_THAT(result.err, HasSubstr(message)) << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

}  // namespace
}  // namespace rgbdcal::testing
