// `rgbdcal handeye` on a small simulated hand-eye dataset and on bad pairs files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/image_folder.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

Rigid3d FromRows(const nlohmann::json& rows) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c].get<double>();
  return Rigid3d::FromMatrix(m, 1e-6);
}

// 15 poses, one frame each, default noise: the refined tcp_from_cam lands within 0.5 mm and
// 0.05 deg of the simulator's truth (looser than the 30-pose library test's 0.3 mm / 0.03 deg).
TEST(HandEyeCli, CalibratesSimulatedDataset) {
  const fs::path dir =
      fs::temp_directory_path() / ("rgbdcal_handeye_e2e_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const CliResult simulate = RunCli({"--quiet", "simulate", "--scenario", "handeye", "--out",
                                     (dir / "data").string(), "--poses", "15", "--frames", "1"});
  ASSERT_EQ(simulate.exit_code, 0) << simulate.err;
  const fs::path out = dir / "handeye.yaml";
  const CliResult result =
      RunCli({"handeye", (dir / "data").string(), "--refine", "--json", "--out", out.string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  EXPECT_EQ(json["configuration"], "eye_in_hand");
  EXPECT_EQ(json["poses"], 15);
  for (const char* key :
       {"horaud", "tsai", "park", "andreff", "daniilidis", "opencv_horaud", "refined"}) {
    EXPECT_TRUE(json["methods"].contains(key)) << key;
  }
  std::ifstream truth_file(dir / "data" / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(truth_file);
  const Rigid3d tcp_from_cam = RigidFromJson(truth["tcp_from_cam"], "truth.json", "tcp_from_cam");
  const nlohmann::json& refined = json["methods"]["refined"];
  ASSERT_TRUE(refined["success"].get<bool>()) << refined.dump();
  const Rigid3d estimate = FromRows(refined["tcp_from_cam"]);
  EXPECT_LT(TranslationDistance(estimate, tcp_from_cam) * 1e3, 0.5);
  EXPECT_LT(RadToDeg(RotationDistanceRad(estimate, tcp_from_cam)), 0.05);
  EXPECT_EQ(refined["translation_std_mm"].size(), 3u);
  const Rigid3d horaud = FromRows(json["methods"]["horaud"]["tcp_from_cam"]);
  EXPECT_LT(TranslationDistance(horaud, tcp_from_cam) * 1e3, 2.0);
  std::ifstream yaml(out);
  const std::string text((std::istreambuf_iterator<char>(yaml)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("tcp_from_cam: {translation: ["));
  // --quiet silences progress, not the result (as evaluate's tables).
  const CliResult quiet = RunCli({"--quiet", "handeye", (dir / "data").string()});
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_THAT(quiet.out, HasSubstr("horaud"));
  EXPECT_EQ(quiet.err, "");
  // --intrinsics: the colour camera's estimate, printed and at the YAML's top level (where
  // rgbdcal.yaml's `color_intrinsics: FILE` reads it). This unit's are exact: the estimate stays
  // within 1 px of them.
  const fs::path with_intrinsics = dir / "handeye-intrinsics.yaml";
  const CliResult estimated = RunCli({"--quiet", "handeye", (dir / "data").string(), "--refine",
                                      "--intrinsics", "--out", with_intrinsics.string()});
  ASSERT_EQ(estimated.exit_code, 0) << estimated.err;
  EXPECT_THAT(estimated.out, HasSubstr("colour intrinsics (px): fx "));
  EXPECT_THAT(estimated.out, ::testing::Not(HasSubstr("differ from the estimated ones")));
  std::ifstream estimated_yaml(with_intrinsics);
  const std::string estimated_text((std::istreambuf_iterator<char>(estimated_yaml)),
                                   std::istreambuf_iterator<char>());
  EXPECT_THAT(estimated_text, HasSubstr("\ncolor_intrinsics: {"));
  const Intrinsics truth_color =
      IntrinsicsFromJson(truth["intrinsics"]["color"], "truth.json", "intrinsics.color");
  const CliResult as_json =
      RunCli({"--quiet", "handeye", (dir / "data").string(), "--refine", "--intrinsics", "--json"});
  ASSERT_EQ(as_json.exit_code, 0) << as_json.err;
  const nlohmann::json k =
      nlohmann::json::parse(as_json.out)["methods"]["refined"]["color_intrinsics"];
  EXPECT_NEAR(k["fx"].get<double>(), truth_color.fx, 1.0);
  EXPECT_NEAR(k["cx"].get<double>(), truth_color.cx, 1.0);
  // --distortion: the lens too, printed; this unit has none, so no warning.
  const CliResult lens = RunCli(
      {"--quiet", "handeye", (dir / "data").string(), "--refine", "--intrinsics", "--distortion"});
  ASSERT_EQ(lens.exit_code, 0) << lens.err;
  EXPECT_THAT(lens.out, HasSubstr("  lens (inverse_brown_conrady): k1 "));
  EXPECT_THAT(lens.out, ::testing::Not(HasSubstr("differ from the estimated ones")));
  fs::remove_all(dir);
}

TEST(HandEyeCli, BadInputExitsTwoWithOneClearLine) {
  const fs::path dir =
      fs::temp_directory_path() / ("rgbdcal_handeye_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path pairs = dir / "pairs.json";
  std::ofstream(pairs) << R"({"configuration": "eye_in_hand", "pairs": [
      {"base_from_tcp": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],
       "cam_from_target": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  CliResult result = RunCli({"handeye", "--pairs", pairs.string()});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("at least 3 poses, got 1"));
  result = RunCli({"handeye"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("either a dataset folder"));
  result = RunCli({"handeye", "--pairs", pairs.string(), "--method", "magic"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("--method"));
  result = RunCli({"handeye", "--pairs", pairs.string(), "--intrinsics"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("--intrinsics needs --refine"));
  result = RunCli({"handeye", "--pairs", pairs.string(), "--refine", "--distortion"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("--distortion needs --intrinsics"));
  result = RunCli({"handeye", "--pairs", pairs.string(), "--refine", "--intrinsics"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("--intrinsics needs a dataset folder"));
  EXPECT_FALSE(fs::exists(dir / "never.yaml"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal::testing
