// `rgbdcal export --align --filter ... --preset paper` on simulated recordings with known truth.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

class ExportAlign : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("rgbdcal_export_align_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    sim::SimulateOptions options;
    options.scenario.sets = 1;
    options.frames = 3;
    options.noise = false;
    options.progress.enabled = false;
    sim::SimulateDataset(options, *dir_ / "exact");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path* dir_;
};
fs::path* ExportAlign::dir_ = nullptr;

// Exact depth, aligned to colour, deprojected with the colour intrinsics lands on the true board
// plane within 1 mm. (With --align-z depth, the SDK's choice of writing the depth camera's Z, the
// worst pixel is 1.2 mm off on this view: the 0.2 deg between the cameras.)
TEST_F(ExportAlign, AlignedDepthLandsOnTheTrueBoardPlanes) {
  const fs::path out = *dir_ / "aligned";
  const CliResult result = RunCli({"export", (*dir_ / "exact" / "cuboid_0_1.bag").string(), "--out",
                                   out.string(), "--align", "-q"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const ImageFolderSource folder(out);
  EXPECT_TRUE(folder.geometry().depth_aligned_to_color);
  EXPECT_EQ(folder.geometry().depth_intrinsics, folder.geometry().color_intrinsics);
  std::ifstream in(*dir_ / "exact" / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(in);
  const Rigid3d base_from_cam = RigidFromJson(truth["views"][0]["base_from_cam"], "t", "v");
  const Rigid3d base_from_rig = RigidFromJson(truth["base_from_rig"], "t", "r");
  const Rigid3d rig_from_front =
      RigidFromJson(truth["boards"]["front"]["rig_from_board"], "t", "b");
  const Rigid3d board_from_cam = (base_from_rig * rig_from_front).Inverse() * base_from_cam;
  const RgbdFrame frame = folder.ReadFrame(0);
  double worst_mm = 0;
  int on_board = 0;
  for (int v = 0; v < frame.depth.height(); v += 2) {
    for (int u = 0; u < frame.depth.width(); u += 2) {
      const double z = frame.depth.DepthMetersAt(u, v);
      if (z <= 0) continue;
      const Eigen::Vector3d x =
          board_from_cam * folder.geometry().color_intrinsics.Deproject({u, v}, z);
      if (x.x() < 0.005 || x.y() < 0.005 || x.x() > 0.275 || x.y() > 0.175 ||
          std::abs(x.z()) > 0.02)
        continue;
      ++on_board;
      worst_mm = std::max(worst_mm, 1e3 * std::abs(x.z()));
    }
  }
  EXPECT_GT(on_board, 5000);
  EXPECT_LT(worst_mm, 1.0);
  std::printf("aligned exact depth: %d board pixels, worst %.3f mm off the true plane\n", on_board,
              worst_mm);
}

TEST_F(ExportAlign, FiltersAreRecordedAndBadFlagsAreUsageErrors) {
  const fs::path out = *dir_ / "filtered";
  const CliResult result =
      RunCli({"export", (*dir_ / "exact" / "cuboid_2_1.bag").string(), "--out", out.string(),
              "--align", "--filter", "both", "--preset", "paper", "-q"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  std::ifstream in(out / "intrinsics.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  EXPECT_TRUE(json["aligned_to_color"].get<bool>());
  ASSERT_EQ(json["filters"].size(), 1u);
  EXPECT_THAT(json["filters"][0].get<std::string>(), HasSubstr("spatial"));
  EXPECT_THAT(json["filters"][0].get<std::string>(), HasSubstr("temporal"));
  EXPECT_NEAR(json["stereo_baseline_m"].get<double>(), 0.055, 1e-6);
  EXPECT_EQ(ImageFolderSource(out).NumFrames(), 3u);
  const std::string bag = (*dir_ / "exact" / "cuboid_2_1.bag").string();
  const CliResult bad_filter =
      RunCli({"export", bag, "--out", (*dir_ / "x").string(), "--filter", "median"});
  EXPECT_EQ(bad_filter.exit_code, 2);
  EXPECT_THAT(bad_filter.err, HasSubstr("--filter must be none, spatial, temporal or both"));
  const CliResult bad_preset =
      RunCli({"export", bag, "--out", (*dir_ / "x").string(), "--preset", "fast"});
  EXPECT_EQ(bad_preset.exit_code, 2);
  EXPECT_THAT(bad_preset.err, HasSubstr("unknown --preset 'fast'"));
  // Aligning an already aligned export is refused.
  const CliResult twice =
      RunCli({"export", out.string(), "--out", (*dir_ / "y").string(), "--align"});
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_THAT(twice.err, HasSubstr("already aligned"));
}

}  // namespace
}  // namespace rgbdcal::testing
