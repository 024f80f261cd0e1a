#include "rgbdcal/pipeline/fuse.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/sim/scenario.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;

using rgbdcal::testing::TempDir;

TEST(VoxelDownsample, MeansPerVoxelAndMajorityView) {
  ViewCloud cloud;
  auto add = [&](Eigen::Vector3f p, uint8_t gray, int32_t view) {
    cloud.points_m.push_back(p);
    cloud.colors_rgb.push_back({gray, gray, gray});
    cloud.view.push_back(view);
  };
  // Voxel [0, 0.01)^3: three points, two of view 1. Voxel x in [-0.01, 0): one point.
  add({0.001f, 0.002f, 0.003f}, 10, 1);
  add({-0.004f, 0.005f, 0.005f}, 200, 2);
  add({0.003f, 0.004f, 0.005f}, 20, 1);
  add({0.009f, 0.009f, 0.001f}, 30, 0);
  add({0.002f, 0.002f, 0.002f}, 40, 0);  // voxel 1 now: views 1, 1, 0, 0 -> tie, lower index
  cloud.view_names = {"a", "b", "c"};
  const ViewCloud out = VoxelDownsample(cloud, 0.01);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out.points_m[0].x(), (0.001 + 0.003 + 0.009 + 0.002) / 4, 1e-7);
  EXPECT_NEAR(out.points_m[0].y(), (0.002 + 0.004 + 0.009 + 0.002) / 4, 1e-7);
  EXPECT_NEAR(out.points_m[0].z(), (0.003 + 0.005 + 0.001 + 0.002) / 4, 1e-7);
  EXPECT_EQ(out.colors_rgb[0][0], 25);  // (10 + 20 + 30 + 40) / 4
  EXPECT_EQ(out.view[0], 0);
  EXPECT_EQ(out.points_m[1], Eigen::Vector3f(-0.004f, 0.005f, 0.005f));
  EXPECT_EQ(out.view[1], 2);
  EXPECT_EQ(out.view_names, cloud.view_names);
  EXPECT_THROW(VoxelDownsample(cloud, 0), std::logic_error);
}

class FuseSimulated : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("fuse_exact");
    options_ = new sim::SimulateOptions;
    options_->scenario.sets = 2;
    options_->frames = 1;
    options_->noise = false;
    options_->progress.enabled = false;
    sim::SimulateDataset(*options_, dir_->path());
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete options_;
  }
  static TempDir* dir_;
  static sim::SimulateOptions* options_;
};
TempDir* FuseSimulated::dir_ = nullptr;
sim::SimulateOptions* FuseSimulated::options_ = nullptr;

// Exact depth, true poses: every fused point that falls on a face of the true rig lies on that
// face's plane (depth units 0.1 mm), and every view puts thousands of points there.
TEST_F(FuseSimulated, TruthPosesPutEveryViewOnTheTrueFaces) {
  FuseOptions options;
  options.method = "truth";
  options.filters = "off";
  options.set = 2;
  options.progress.enabled = false;
  const FuseResult result = FuseDataset(dir_->path(), options);
  EXPECT_EQ(result.set, 2);
  EXPECT_TRUE(result.skipped.empty());
  const sim::Scenario scenario = sim::BuildScenario(options_->scenario);
  ASSERT_EQ(result.cloud.view_names.size(), 6u);
  size_t total = 0;
  for (size_t count : result.points_per_view) total += count;
  EXPECT_EQ(total, result.cloud.size());

  std::vector<int> on_face(6, 0);
  std::vector<double> errors_mm;
  for (size_t i = 0; i < result.cloud.size(); ++i) {
    const Eigen::Vector3d x_in_base = result.cloud.points_m[i].cast<double>();
    // Distance to the nearest face whose print the point lies over (faces meet at the rig's
    // edges, so a point can be near two planes).
    double nearest_m = INFINITY;
    for (const BoardSpec& face : scenario.rig_true.boards) {
      const Eigen::Vector3d x =
          (scenario.base_from_rig * face.rig_from_board).Inverse() * x_in_base;
      if (x.x() < 0.005 || x.y() < 0.005 || x.x() > face.width() - 0.005 ||
          x.y() > face.height() - 0.005 || std::abs(x.z()) > 0.003) {
        continue;
      }
      nearest_m = std::min(nearest_m, std::abs(x.z()));
    }
    if (nearest_m == INFINITY) continue;
    ++on_face[static_cast<size_t>(result.cloud.view[i])];
    errors_mm.push_back(1e3 * nearest_m);
  }
  for (size_t v = 0; v < 6; ++v) EXPECT_GT(on_face[v], 20000) << result.cloud.view_names[v];
  // Points within 3 mm of a face's print count as on it (the rig body behind the plates shows
  // through the gaps between them 4-8 mm below; a misplaced view would leave far fewer points on
  // the faces). Aligned depth takes the value of the depth pixel whose footprint covers the colour
  // pixel, not of the colour pixel's own ray: on faces 15-35 deg off the view that is up to ~0.7 mm
  // per pixel of offset (median here 0.26 mm, P99.9 1.3 mm).
  std::sort(errors_mm.begin(), errors_mm.end());
  const double p999_mm = errors_mm[errors_mm.size() * 999 / 1000];
  const double median_mm = errors_mm[errors_mm.size() / 2];
  EXPECT_LT(median_mm, 0.4);
  EXPECT_LT(p999_mm, 1.5);
  std::printf(
      "fused truth cloud: %zu points, %zu on the faces: median %.3f, P99.9 %.3f, worst %.3f mm\n",
      result.cloud.size(), errors_mm.size(), median_mm, p999_mm, errors_mm.back());

  options.voxel_m = 0.005;
  const FuseResult voxels = FuseDataset(dir_->path(), options);
  EXPECT_LT(voxels.cloud.size(), result.cloud.size() / 10);
  EXPECT_GT(voxels.cloud.size(), 1000u);
}

TEST_F(FuseSimulated, BadRequestsNameTheProblem) {
  FuseOptions options;
  options.progress.enabled = false;
  options.method = "double-sided";  // the dataset is the cuboid
  EXPECT_THROW(FuseDataset(dir_->path(), options), InputError);
  options.method = "icp";
  EXPECT_THROW(FuseDataset(dir_->path(), options), InputError);
  options.method = "tcp";
  options.set = 7;
  try {
    FuseDataset(dir_->path(), options);
    ADD_FAILURE() << "set 7 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no set 7 (sets: 1, 2)"), std::string::npos) << e.what();
  }
  options.set = -1;
  options.voxel_m = std::nan("");
  EXPECT_THROW(FuseDataset(dir_->path(), options), InputError);
  options.voxel_m = 0;
  EXPECT_THROW(FuseDataset(dir_->path() / "missing", options), InputError);
}

}  // namespace
}  // namespace rgbdcal
