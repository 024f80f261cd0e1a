#include "rgbdcal/sim/dataset_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include <fstream>
#include <nlohmann/json.hpp>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::sim {
namespace {
namespace fs = std::filesystem;

using rgbdcal::testing::TempDir;

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

SimulateOptions Small(int threads) {
  SimulateOptions options;
  options.scenario.sets = 1;
  options.scenario.width = 424;
  options.scenario.height = 240;
  options.frames = 2;
  options.threads = threads;
  options.progress.enabled = false;
  return options;
}

TEST(SimulateDataset, SameSeedGivesByteIdenticalFilesWhateverTheThreads) {
  TempDir a("sim_det_a"), b("sim_det_b");
  const SimulateSummary summary = SimulateDataset(Small(1), a.path());
  SimulateDataset(Small(2), b.path());
  EXPECT_EQ(summary.views, 6u);
  EXPECT_EQ(summary.files, 6u * 2 + 2);  // .bag + .txt per view, truth.json, rgbdcal.yaml
  for (const fs::directory_entry& entry : fs::directory_iterator(a.path())) {
    const fs::path other = b.path() / entry.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_TRUE(ReadAll(entry.path()) == ReadAll(other)) << entry.path().filename();
  }
  // Another seed gives other noise.
  TempDir c("sim_det_c");
  SimulateOptions other = Small(2);
  other.scenario.seed = 99;
  SimulateDataset(other, c.path());
  EXPECT_NE(ReadAll(a.path() / "cuboid_0_1.bag"), ReadAll(c.path() / "cuboid_0_1.bag"));
}

// With --noise none: every face a camera sees fully is detected marker for marker, the detected
// corners lie on the truth projected through the file's own intrinsics, depth lies on the true
// board planes, and the files agree with truth.json.
TEST(SimulateDataset, NoiseFreeViewsAgreeWithTheTruth) {
  TempDir dir("sim_exact");
  SimulateOptions options;
  options.scenario.sets = 1;
  options.frames = 1;
  options.noise = false;
  options.progress.enabled = false;
  SimulateDataset(options, dir.path());
  const nlohmann::json truth = nlohmann::json::parse(ReadAll(dir.path() / "truth.json"));
  const Scenario scenario = BuildScenario(options.scenario);
  const BoardDetector detector(scenario.rig_nominal);
  const Rigid3d tcp_from_cam = RigidFromJson(truth["tcp_from_cam"], "truth.json", "tcp_from_cam");
  double worst_corner_px = 0, worst_plane_mm = 0;
  for (const nlohmann::json& view : truth["views"]) {
    const std::string stem = view["file"];
    const RealSenseBagReader reader(dir.path() / (stem + ".bag"));
    const RgbdGeometry geometry = reader.Geometry();
    EXPECT_EQ(geometry.color_intrinsics, scenario.camera.color_intrinsics);
    EXPECT_EQ(geometry.depth_intrinsics, scenario.camera.depth_intrinsics);
    EXPECT_THAT(geometry.color_from_depth,
                Rigid3dNear(scenario.camera.color_from_depth, 1e-12, 1e-12));
    const Rigid3d base_from_cam =
        RigidFromJson(view["base_from_cam"], "truth.json", "base_from_cam");
    const Rigid3d base_from_tcp =
        RigidFromJson(view["base_from_tcp"], "truth.json", "base_from_tcp");
    EXPECT_THAT(base_from_cam, Rigid3dNear(base_from_tcp * tcp_from_cam, 1e-12, 1e-12));
    // The robtarget is the reported pose, to its printed precision.
    EXPECT_THAT(ReadRobTargetFile(dir.path() / (stem + ".txt")),
                Rigid3dNear(RigidFromJson(view["base_from_tcp_reported"], "t", "r"), 1e-8, 1e-7));

    const RealSenseBagReader::FrameSet set = reader.ReadFrameSet(0);
    const int camera = view["camera"];
    const Detection detection = detector.Detect(set.frame.color, camera);
    const std::string board_name = view["board"];
    const int board = *scenario.rig_nominal.FindBoard(board_name);
    EXPECT_EQ(detection.summary.boards[static_cast<size_t>(board)].markers_found, 63) << stem;
    const Rigid3d cam_from_base = base_from_cam.Inverse();
    for (const MarkerDetection* marker : detection.MarkersOf(board)) {
      for (int j = 0; j < 4; ++j) {
        const auto& p =
            truth["boards"][board_name]["corners_in_base"][std::to_string(marker->id * 4 + j)];
        const Eigen::Vector2d expected = geometry.color_intrinsics.Project(
            cam_from_base *
            Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()));
        worst_corner_px = std::max(worst_corner_px, (marker->corners[j] - expected).norm());
      }
    }
    // Depth: pixels whose deprojected point lies on the seen plate must lie on its true plane.
    const BoardSpec& spec = scenario.rig_true.boards[static_cast<size_t>(board)];
    const Rigid3d board_from_depth = (scenario.base_from_rig * spec.rig_from_board).Inverse() *
                                     base_from_cam * geometry.color_from_depth;
    int on_board = 0;
    for (int v = 0; v < set.frame.depth.height(); v += 2) {
      for (int u = 0; u < set.frame.depth.width(); u += 2) {
        const double z = set.frame.depth.DepthMetersAt(u, v);
        if (z <= 0) continue;
        const Eigen::Vector3d x_in_board =
            board_from_depth * geometry.depth_intrinsics.Deproject(Eigen::Vector2d(u, v), z);
        if (x_in_board.x() < 0.005 || x_in_board.y() < 0.005 ||
            x_in_board.x() > spec.width() - 0.005 || x_in_board.y() > spec.height() - 0.005 ||
            std::abs(x_in_board.z()) > 0.02) {
          continue;
        }
        ++on_board;
        worst_plane_mm = std::max(worst_plane_mm, 1e3 * std::abs(x_in_board.z()));
      }
    }
    EXPECT_GT(on_board, 5000) << stem;
  }
  EXPECT_LT(worst_corner_px, 0.3);
  EXPECT_LT(worst_plane_mm, 0.5);
  std::printf("noise-free: worst marker corner %.3f px, worst depth-to-plane %.3f mm\n",
              worst_corner_px, worst_plane_mm);
}

TEST(SimulateDataset, UnwritableOutputIsAnInputError) {
  TempDir dir("sim_bad");
  fs::create_directories(dir.path());
  std::ofstream(dir.path() / "file") << "x";
  EXPECT_THROW(SimulateDataset(Small(1), dir.path() / "file"), InputError);
}

// Fewer sets after more, into the same folder (`make demo`, then `make demo DEMO_ARGS=--quick`):
// the views the new simulation does not write are removed with the old rgbdcal.yaml, so the folder
// holds this simulation only. Other files stay; a recorded dataset is not simulated over.
TEST(SimulateDataset, AnEarlierSimulationsExtraViewsAreRemoved) {
  TempDir dir("sim_again");
  SimulateOptions options = Small(2);
  options.frames = 1;
  options.scenario.sets = 2;
  EXPECT_EQ(SimulateDataset(options, dir.path()).stale_files_removed, 0u);
  ASSERT_TRUE(fs::exists(dir.path() / "cuboid_5_2.bag"));
  std::ofstream(dir.path() / "notes.txt") << "mine";
  std::ofstream(dir.path() / "other_0_2.bag") << "not the simulator's";
  options.scenario.sets = 1;
  const SimulateSummary again = SimulateDataset(options, dir.path());
  EXPECT_EQ(again.stale_files_removed, 12u);  // 6 recordings and 6 robot poses of set 2
  EXPECT_EQ(again.StaleNote(), ", removed 12 files of views an earlier simulation left");
  std::set<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir.path())) {
    names.insert(entry.path().filename().string());
  }
  std::set<std::string> expected = {"rgbdcal.yaml", "truth.json", "notes.txt", "other_0_2.bag"};
  for (int camera = 0; camera < 6; ++camera) {
    expected.insert("cuboid_" + std::to_string(camera) + "_1.bag");
    expected.insert("cuboid_" + std::to_string(camera) + "_1.txt");
  }
  EXPECT_EQ(names, expected);
  // Another scenario into the same folder replaces this one's views too.
  options.scenario.scenario = "paper-double-sided";
  EXPECT_EQ(SimulateDataset(options, dir.path()).stale_files_removed, 12u);
  EXPECT_FALSE(fs::exists(dir.path() / "cuboid_0_1.bag"));
  EXPECT_TRUE(fs::exists(dir.path() / "double_0_1.bag"));
  // A recorded dataset (rgbdcal.yaml, no truth.json) is refused, and nothing in it is touched.
  fs::remove(dir.path() / "truth.json");
  try {
    SimulateDataset(options, dir.path());
    ADD_FAILURE() << "simulated over a recorded dataset";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("holds a recorded dataset"));
  }
  EXPECT_TRUE(fs::exists(dir.path() / "rgbdcal.yaml"));
  EXPECT_TRUE(fs::exists(dir.path() / "double_0_1.bag"));
}

// A hand-eye file the dataset would name but that is not there: refused before anything is
// written (evaluate would refuse the dataset); one beside the dataset folder is found.
TEST(SimulateDataset, AMissingHandEyeFileIsRefusedFirst) {
  TempDir dir("sim_handeye");
  SimulateOptions options = Small(1);
  options.tcp_from_cam_file = "../handeye/handeye.yaml";
  try {
    SimulateDataset(options, dir.path() / "cuboid");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("--tcp-from-cam: no such file"));
  }
  EXPECT_FALSE(fs::exists(dir.path() / "cuboid"));
  fs::create_directories(dir.path() / "handeye");
  std::ofstream(dir.path() / "handeye" / "handeye.yaml") << "tcp_from_cam: {}\n";
  options.scenario.scenario = "paper-cuboid";
  EXPECT_NO_THROW(SimulateDataset(options, dir.path() / "cuboid"));
}

}  // namespace
}  // namespace rgbdcal::sim
