// A cell of fixed cameras from the command line: `simulate --fixed-cameras` with each camera's
// colour factory calibration off, `evaluate` estimating each camera's intrinsics
// (bundle-sets-intrinsics) and writing them, and the files named in rgbdcal.yaml for a second run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

json ReadJson(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return json::parse(text.str());
}

TEST(FixedCameras, EstimatedIntrinsicsAreWrittenAndReadBack) {
  const fs::path dir =
      fs::temp_directory_path() / ("rgbdcal_fixed_cameras_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path cell = dir / "cell", out = dir / "eval";
  const CliResult simulate = RunCli({"--quiet",
                                     "simulate",
                                     "--scenario",
                                     "paper-cuboid",
                                     "--fixed-cameras",
                                     "--sets",
                                     "4",
                                     "--frames",
                                     "1",
                                     "--rig-move-deg",
                                     "20",
                                     "--rig-move-mm",
                                     "60",
                                     "--calibration-focal",
                                     "0.003",
                                     "--calibration-center-px",
                                     "1.5",
                                     "--calibration-streams",
                                     "color",
                                     "--out",
                                     cell.string()});
  ASSERT_EQ(simulate.exit_code, 0) << simulate.err;
  const CliResult first = RunCli({"--quiet", "evaluate", cell.string(), "--methods",
                                  "bundle-sets,bundle-sets-intrinsics,truth", "--filters", "on",
                                  "--out", out.string()});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_THAT(first.out, HasSubstr("colour intrinsics estimated by bundle-sets-intrinsics"));
  EXPECT_THAT(first.out,
              HasSubstr("colour intrinsics are not what its corners over the sets show"));
  // Which to trust: not bundle-sets, whose expectation holds the refuted intrinsics.
  EXPECT_THAT(first.out, HasSubstr("-> trust bundle-sets-intrinsics\n      not ranked (they hold "
                                   "the recorded colour intrinsics of cameras 0, 1, 2, 3, 4, 5, "
                                   "which their corners refute"));
  EXPECT_THAT(first.out, HasSubstr("): bundle-sets "));
  const json results = ReadJson(out / "results.json");
  const json& estimates = results["datasets"][0]["color_intrinsics"];
  ASSERT_EQ(estimates.size(), 6u);

  // Each file is the estimate, and the lines evaluate prints for the cameras it warned of (here
  // every one) make rgbdcal.yaml take them.
  const std::string lines = "color_intrinsics_per_camera:\n";
  const size_t at = first.out.find(lines);
  ASSERT_NE(at, std::string::npos) << first.out;
  std::ofstream yaml(cell / "rgbdcal.yaml", std::ios::app);
  yaml << first.out.substr(at);
  yaml.close();
  for (const json& estimate : estimates) {
    const fs::path file = out / estimate["file"].get<std::string>();
    ASSERT_TRUE(fs::exists(file)) << file;
    EXPECT_EQ(ReadJson(file), estimate["estimated"]);
    EXPECT_TRUE(estimate["recorded_off"].get<bool>()) << estimate;
    EXPECT_THAT(first.out.substr(at), HasSubstr(fs::absolute(file).lexically_normal().string()));
  }
  const fs::path again = dir / "again";
  const CliResult second = RunCli({"--quiet", "evaluate", cell.string(), "--methods",
                                   "bundle-sets,bundle-sets-intrinsics,truth", "--filters", "on",
                                   "--out", again.string()});
  ASSERT_EQ(second.exit_code, 0) << second.err;
  // Started from the estimates, the corners find them again: nothing is off any more.
  EXPECT_THAT(second.out, Not(HasSubstr("colour intrinsics are not what"))) << second.out;
  EXPECT_THAT(second.out, Not(HasSubstr(lines)));
  EXPECT_THAT(second.out, Not(HasSubstr("not ranked"))) << second.out;
  for (const json& estimate : ReadJson(again / "results.json")["datasets"][0]["color_intrinsics"]) {
    EXPECT_EQ(estimate["recorded"], estimates[estimate["camera"].get<size_t>()]["estimated"]);
    EXPECT_LT(estimate["mahalanobis"].get<double>(), 1.0) << estimate;
  }
  // An evaluation that estimates none removes an earlier run's files of the dataset.
  const CliResult other = RunCli({"--quiet", "evaluate", cell.string(), "--methods",
                                  "bundle-sets,truth", "--filters", "on", "--out", out.string()});
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_FALSE(fs::exists(out / estimates[0]["file"].get<std::string>()));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal::testing
