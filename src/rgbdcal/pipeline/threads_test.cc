// The parallel pipeline on tiny simulated datasets, small enough for the ThreadSanitizer build
// (`make tsan`): the simulator, EvaluateDataset, FuseDataset and ReadHandEyeDataset each run their
// views on two threads, and the result must equal the one-thread result. evaluate_test, fuse_test
// and hand_eye_dataset_test check the same code's results on larger data.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core/utility.hpp>
#include <vector>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/pipeline/evaluate.h"
#include "rgbdcal/pipeline/fuse.h"
#include "rgbdcal/pipeline/hand_eye_dataset.h"
#include "rgbdcal/sim/dataset_writer.h"

namespace rgbdcal {
namespace {
using rgbdcal::testing::TempDir;

// OpenCV's own loops run on threads of the uninstrumented library, where ThreadSanitizer sees
// only false races (scripts/tsan.supp); checking and suppressing each costs more than the whole
// test otherwise does (the hand-eye test: 71 s with OpenCV's threads, 15 s without). This test is
// about our threads, so OpenCV runs sequentially here.
void RunOpenCvSequentially() { cv::setNumThreads(0); }

// The simulations here: 848x480 (at 424x240 the markers are too few pixels to be found), one frame
// per recording, written by two threads.
sim::SimulateOptions SmallSimulation() {
  sim::SimulateOptions options;
  options.scenario.width = 848;
  options.scenario.height = 480;
  options.frames = 1;
  options.threads = 2;
  options.progress.enabled = false;
  return options;
}

// Two sets of the paper's cuboid (six views each), a SmallSimulation. Two sets, so that the
// evaluation's methods also run on two threads (over the sets).
class ThreadsCuboid : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    RunOpenCvSequentially();
    dir_ = new TempDir("threads_cuboid");
    sim::SimulateOptions options = SmallSimulation();
    options.scenario.sets = 2;
    sim::SimulateDataset(options, dir_->path());
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
};
TempDir* ThreadsCuboid::dir_ = nullptr;

TEST_F(ThreadsCuboid, EvaluateOnTwoThreadsEqualsOne) {
  EvaluateOptions options;
  options.methods = {"tcp", "cuboid", "bundle", "truth"};
  options.filters = "on";
  options.progress.enabled = false;
  options.threads = 1;
  const EvaluationResult one = EvaluateDataset(dir_->path(), options);
  options.threads = 2;
  const EvaluationResult two = EvaluateDataset(dir_->path(), options);
  EXPECT_EQ(one.takes, (std::vector<int>{1, 2}));
  EXPECT_TRUE(one.skipped.empty());
  ASSERT_FALSE(one.stats.empty());
  ASSERT_EQ(two.stats.size(), one.stats.size());
  for (size_t i = 0; i < one.stats.size(); ++i) {
    SCOPED_TRACE(one.stats[i].method + " " + one.stats[i].reference);
    // At this size the paper's and the model's labelled points are not all found; the truth
    // reference pairs every labelled corner found, so its pairs show the views were processed.
    if (one.stats[i].reference == "truth" && one.stats[i].method != "cuboid") {
      EXPECT_GT(one.stats[i].pooled.pairs, 0u);
    }
    EXPECT_EQ(two.stats[i].pooled.pairs, one.stats[i].pooled.pairs);
    EXPECT_EQ(two.stats[i].pooled.rmse_mm, one.stats[i].pooled.rmse_mm);
  }
  EXPECT_EQ(two.views, one.views);
  // Every pose bit for bit, and the bundle's standard deviations too (Ceres orders the
  // covariance by parameter addresses; the bundle keeps them in one array for this).
  ASSERT_EQ(two.poses.size(), one.poses.size());
  for (size_t i = 0; i < one.poses.size(); ++i) {
    SCOPED_TRACE(one.poses[i].method + " set " + std::to_string(one.poses[i].take) + " camera " +
                 std::to_string(one.poses[i].camera));
    EXPECT_EQ(two.poses[i].method, one.poses[i].method);
    EXPECT_EQ(two.poses[i].base_from_cam.ToMatrix(), one.poses[i].base_from_cam.ToMatrix());
  }
  EXPECT_EQ(one.estimates.size(), 12u);  // the bundle's, per set and camera
  EXPECT_EQ(two.estimates, one.estimates);
}

TEST_F(ThreadsCuboid, FuseOnTwoThreadsEqualsOne) {
  FuseOptions options;
  options.method = "tcp";
  options.filters = "off";  // the evaluation above runs the filter chain
  options.progress.enabled = false;
  options.threads = 1;
  const FuseResult one = FuseDataset(dir_->path(), options);
  options.threads = 2;
  const FuseResult two = FuseDataset(dir_->path(), options);
  EXPECT_TRUE(one.skipped.empty());
  EXPECT_EQ(one.points_per_view.size(), 6u);
  EXPECT_EQ(two.points_per_view, one.points_per_view);
  ASSERT_GT(one.cloud.size(), 0u);
  ASSERT_EQ(two.cloud.size(), one.cloud.size());
  EXPECT_EQ(two.cloud.points_m, one.cloud.points_m);
  EXPECT_EQ(two.cloud.view, one.cloud.view);
}

// A cell of fixed cameras, two sets (a SmallSimulation): the bundles over the sets run side by side
// on two threads, and give what they give one after the other.
TEST(ThreadsFixedCameras, BundlesOverTheSetsOnTwoThreadsEqualOne) {
  RunOpenCvSequentially();
  TempDir dir("threads_fixed");
  sim::SimulateOptions simulate = SmallSimulation();
  simulate.scenario.sets = 2;
  simulate.scenario.fixed_cameras = true;
  sim::SimulateDataset(simulate, dir.path());
  EvaluateOptions options;
  options.methods = {"bundle-sets", "bundle-sets-intrinsics", "truth"};
  options.filters = "on";
  options.progress.enabled = false;
  options.threads = 1;
  const EvaluationResult one = EvaluateDataset(dir.path(), options);
  options.threads = 2;
  const EvaluationResult two = EvaluateDataset(dir.path(), options);
  EXPECT_TRUE(one.skipped.empty());
  ASSERT_EQ(two.poses.size(), one.poses.size());
  ASSERT_GT(one.poses.size(), 12u);
  for (size_t i = 0; i < one.poses.size(); ++i) {
    EXPECT_EQ(two.poses[i].method, one.poses[i].method);
    EXPECT_EQ(two.poses[i].base_from_cam.ToMatrix(), one.poses[i].base_from_cam.ToMatrix())
        << one.poses[i].method << " camera " << one.poses[i].camera;
  }
  // (At this size not every camera finds enough corners to be placed.)
  EXPECT_GE(one.color_intrinsics.size(), 3u);
  EXPECT_EQ(two.color_intrinsics, one.color_intrinsics);
}

// Six hand-eye poses (a SmallSimulation), read on two threads and calibrated.
TEST(ThreadsHandEye, ReadOnTwoThreadsEqualsOne) {
  RunOpenCvSequentially();
  TempDir dir("threads_handeye");
  sim::SimulateOptions simulate = SmallSimulation();
  simulate.scenario.scenario = "handeye";
  simulate.scenario.handeye_poses = 6;
  sim::SimulateDataset(simulate, dir.path());
  HandEyeDatasetOptions read;
  read.depth = true;
  read.progress.enabled = false;
  read.parallel.num_threads = 1;
  const HandEyeData one = ReadHandEyeDataset(dir.path(), read);
  read.parallel.num_threads = 2;
  const HandEyeData two = ReadHandEyeDataset(dir.path(), read);
  ASSERT_EQ(one.views.size(), 6u);
  ASSERT_EQ(two.views.size(), one.views.size());
  for (size_t i = 0; i < one.views.size(); ++i) {
    SCOPED_TRACE(one.views[i].name);
    EXPECT_EQ(two.views[i].name, one.views[i].name);
    EXPECT_EQ(two.views[i].used, one.views[i].used);
    EXPECT_EQ(two.views[i].corners.pixels, one.views[i].corners.pixels);
    const std::vector<double>& a = one.views[i].corners.depth_m;
    const std::vector<double>& b = two.views[i].corners.depth_m;
    ASSERT_EQ(b.size(), a.size());
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_TRUE(b[k] == a[k] || (std::isnan(a[k]) && std::isnan(b[k]))) << k;
    }
  }
  ASSERT_GE(two.Poses().size(), 4u);
  const HandEyeCalibration calibration = CalibrateHandEye(two);
  EXPECT_GE(calibration.best, 0);
}

}  // namespace
}  // namespace rgbdcal
