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

// How a fused cloud lies on the true rig's faces: the points over a face's print (within 3 mm of
// its plane) per view, and their distances to the plane, sorted.
struct OnTheFaces {
  std::vector<int> points_per_view;
  std::vector<double> errors_mm;
  double Quantile(double q) const {
    return errors_mm[static_cast<size_t>(static_cast<double>(errors_mm.size() - 1) * q)];
  }
};
// `base_from_cloud`: where the cloud's frame is in the simulator's base (a cell without a robot:
// its world camera's pose).
OnTheFaces PointsOnTheTrueFaces(const FuseResult& result, const sim::Scenario& scenario,
                                const Rigid3d& base_from_cloud = Rigid3d()) {
  OnTheFaces out;
  out.points_per_view.assign(result.cloud.view_names.size(), 0);
  for (size_t i = 0; i < result.cloud.size(); ++i) {
    const Eigen::Vector3d x_in_base = base_from_cloud * result.cloud.points_m[i].cast<double>();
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
    ++out.points_per_view[static_cast<size_t>(result.cloud.view[i])];
    out.errors_mm.push_back(1e3 * nearest_m);
  }
  std::sort(out.errors_mm.begin(), out.errors_mm.end());
  return out;
}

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

  const OnTheFaces faces = PointsOnTheTrueFaces(result, scenario);
  for (size_t v = 0; v < 6; ++v) {
    EXPECT_GT(faces.points_per_view[v], 20000) << result.cloud.view_names[v];
  }
  // Points within 3 mm of a face's print count as on it (the rig body behind the plates shows
  // through the gaps between them 4-8 mm below; a misplaced view would leave far fewer points on
  // the faces). Aligned depth takes the value of the depth pixel whose footprint covers the colour
  // pixel, not of the colour pixel's own ray: on faces 15-35 deg off the view that is up to ~0.7 mm
  // per pixel of offset (median here 0.26 mm, P99.9 1.3 mm).
  const double p999_mm = faces.Quantile(0.999);
  const double median_mm = faces.Quantile(0.5);
  EXPECT_LT(median_mm, 0.4);
  EXPECT_LT(p999_mm, 1.5);
  std::printf(
      "fused truth cloud: %zu points, %zu on the faces: median %.3f, P99.9 %.3f, worst %.3f mm\n",
      result.cloud.size(), faces.errors_mm.size(), median_mm, p999_mm, faces.errors_mm.back());

  EXPECT_EQ(result.expected_board_rms_mm, 0);  // the truth has no error to expect
  // The methods that can say how well they place the views do.
  options.filters = "off";
  for (const FuseResult& fused : FuseDataset(dir_->path(), options, {"tcp", "cuboid", "bundle"})) {
    EXPECT_GT(fused.expected_board_rms_mm, 0.05) << fused.method;
    EXPECT_LT(fused.expected_board_rms_mm, 5) << fused.method;
  }

  options.voxel_m = 0.005;
  const FuseResult voxels = FuseDataset(dir_->path(), options);
  EXPECT_LT(voxels.cloud.size(), result.cloud.size() / 10);
  EXPECT_GT(voxels.cloud.size(), 1000u);
}

// A cell of fixed cameras without a robot: the cloud is in camera 0's colour frame. Placed there
// by the truth, every view lies on the true faces as in the robot cell; by the rig chain and the
// bundle over both sets, within the rig's build error (~1 mm here).
TEST_F(FuseSimulated, FixedCamerasAreFusedInTheWorldCamerasFrame) {
  TempDir dir("fuse_exact_fixed");
  sim::SimulateOptions simulate = *options_;
  simulate.scenario.fixed_cameras = true;
  sim::SimulateDataset(simulate, dir.path());
  const sim::Scenario scenario = sim::BuildScenario(simulate.scenario);
  Rigid3d base_from_world;
  for (const sim::ScenarioView& view : scenario.views) {
    if (view.take == 2 && view.camera == 0) base_from_world = view.base_from_cam_true;
  }
  FuseOptions options;
  options.filters = "off";
  options.set = 2;
  options.progress.enabled = false;
  // bundle-sets reads the other set too, to place the cameras from both.
  const std::vector<FuseResult> fused =
      FuseDataset(dir.path(), options, {"truth", "cuboid", "bundle-sets"});
  ASSERT_EQ(fused.size(), 3u);
  for (const FuseResult& result : fused) {
    EXPECT_TRUE(result.skipped.empty()) << result.method;
    const OnTheFaces faces = PointsOnTheTrueFaces(result, scenario, base_from_world);
    for (size_t v = 0; v < 6; ++v) {
      EXPECT_GT(faces.points_per_view[v], 15000) << result.method << " view " << v;
    }
    EXPECT_LT(faces.Quantile(0.5), result.method == "truth" ? 0.4 : 1.0) << result.method;
    std::printf("fixed cameras, %s: median %.3f, P99 %.3f mm from the true faces\n",
                result.method.c_str(), faces.Quantile(0.5), faces.Quantile(0.99));
  }
  // In the simulator's base frame (as if camera 0 stood at the origin), it would not lie there.
  EXPECT_LT(PointsOnTheTrueFaces(fused[0], scenario).errors_mm.size(), 1000u);
}

// Depth recorded smaller than colour (848x480 under 1280x720, as many recordings are made): each
// depth pixel's footprint covers about 1.5 x 1.5 colour pixels, which alignment fills without
// holes, so every view still lies on the true faces, as densely as at equal sizes. The median is
// the same (set by the depth camera's Z written for the colour's, as the SDK does: measured 0.263
// mm at both sizes); the tail is longer with the larger footprint (P99.9 1.51 mm against 1.25).
TEST_F(FuseSimulated, DepthSmallerThanColourIsAlignedOntoTheTrueFaces) {
  TempDir dir("fuse_exact_848x480");
  sim::SimulateOptions simulate = *options_;
  simulate.scenario.sets = 1;
  simulate.scenario.depth_width = 848;
  simulate.scenario.depth_height = 480;
  sim::SimulateDataset(simulate, dir.path());
  FuseOptions options;
  options.method = "truth";
  options.filters = "off";
  options.set = 1;
  options.progress.enabled = false;
  const sim::Scenario scenario = sim::BuildScenario(simulate.scenario);
  const OnTheFaces smaller = PointsOnTheTrueFaces(FuseDataset(dir.path(), options), scenario);
  const OnTheFaces equal = PointsOnTheTrueFaces(FuseDataset(dir_->path(), options),
                                                sim::BuildScenario(options_->scenario));
  for (size_t v = 0; v < 6; ++v) {
    EXPECT_GT(smaller.points_per_view[v], 0.95 * equal.points_per_view[v]) << v;
  }
  std::printf("848x480 depth: median %.3f, P99.9 %.3f mm; 1280x720: median %.3f, P99.9 %.3f mm\n",
              smaller.Quantile(0.5), smaller.Quantile(0.999), equal.Quantile(0.5),
              equal.Quantile(0.999));
  EXPECT_LT(smaller.Quantile(0.5), 0.5);
  EXPECT_LT(smaller.Quantile(0.999), 2.0);
  EXPECT_LT(smaller.Quantile(0.5), 1.8 * equal.Quantile(0.5));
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
