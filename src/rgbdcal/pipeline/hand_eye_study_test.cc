// A statistical study (label `study`: it runs in the Release tests, not under the sanitizers): the
// refined hand-eye's standard deviations against its actual errors over ten simulated seeds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/pipeline/hand_eye_dataset.h"
#include "rgbdcal/sim/dataset_writer.h"

namespace rgbdcal {
namespace {

namespace fs = std::filesystem;

// Are the refined standard deviations honest? Over 10 seeds of the simulated hand-eye scenario
// (12 poses, 848x480, one frame each, default noise: the robot's pose errors dominate), each error
// of the refined tcp_from_cam against the truth (rotation about the tcp axes, translation per
// axis) divided by its reported standard deviation: if the sigmas are right these 60 normalised
// errors have an RMS near 1 (0.82..1.18 holds 95% of independent draws; the six per seed are
// correlated, so 0.7..1.4 is asked) and none beyond 4. Measured: 1.18, largest 3.4 (with
// reweight_pixels 0.99, largest 2.3); with the overall a-posteriori factor the refinement used
// before, 2.19, largest 5.8. Every seed must also be calibrated within 0.5 mm and 0.05 deg (12
// poses; SimulatedScenario asks 0.3 mm / 0.03 deg of 30).
TEST(HandEyeDatasetTest, RefinedStandardDeviationsMatchTheErrors) {
  constexpr int kSeeds = 10;
  std::vector<double> normalised;
  double worst_mm = 0, worst_deg = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const fs::path dir =
        fs::path(::testing::TempDir()) / ("rgbdcal_handeye_sigma_test_" + std::to_string(seed));
    fs::remove_all(dir);
    sim::SimulateOptions simulate;
    simulate.scenario.scenario = "handeye";
    simulate.scenario.handeye_poses = 12;
    simulate.scenario.seed = static_cast<uint64_t>(seed);
    simulate.scenario.width = 848;
    simulate.scenario.height = 480;
    simulate.frames = 1;
    simulate.progress.enabled = false;
    sim::SimulateDataset(simulate, dir);
    std::ifstream truth_file(dir / "truth.json");
    const nlohmann::json truth = nlohmann::json::parse(truth_file);
    const Rigid3d tcp_from_cam =
        RigidFromJson(truth["tcp_from_cam"], dir / "truth.json", "tcp_from_cam");
    const HandEyeData data = ReadHandEyeDataset(dir);
    fs::remove_all(dir);
    HandEyeCalibrationOptions options;
    options.refine = true;
    const HandEyeCalibration calibration = CalibrateHandEye(data, options);
    ASSERT_TRUE(calibration.refined && calibration.refined->summary.success) << "seed " << seed;
    const HandEyeRefineResult& refined = *calibration.refined;
    ASSERT_TRUE(refined.summary.covariance_ok) << "seed " << seed;
    const Eigen::AngleAxisd rotation_error(refined.x.rotation * tcp_from_cam.rotation.conjugate());
    const Eigen::Vector3d rotation_error_deg =
        RadToDeg(1.0) * rotation_error.angle() * rotation_error.axis();
    const Eigen::Vector3d translation_error_mm =
        (refined.x.translation - tcp_from_cam.translation) * 1e3;
    std::printf(
        "  seed %2d: %zu poses, error [%7.3f %7.3f %7.3f] mm [%7.4f %7.4f %7.4f] deg, "
        "std [%.3f %.3f %.3f] mm [%.4f %.4f %.4f] deg, %.3f px, rms %.2f\n",
        seed, data.Poses().size(), translation_error_mm.x(), translation_error_mm.y(),
        translation_error_mm.z(), rotation_error_deg.x(), rotation_error_deg.y(),
        rotation_error_deg.z(), refined.translation_std_mm.x(), refined.translation_std_mm.y(),
        refined.translation_std_mm.z(), refined.rotation_std_deg.x(), refined.rotation_std_deg.y(),
        refined.rotation_std_deg.z(), refined.summary.reprojection_rms_px,
        refined.summary.final_rms);
    for (int k = 0; k < 3; ++k) {
      normalised.push_back(translation_error_mm(k) / refined.translation_std_mm(k));
      normalised.push_back(rotation_error_deg(k) / refined.rotation_std_deg(k));
    }
    worst_mm = std::max(worst_mm, translation_error_mm.norm());
    worst_deg = std::max(worst_deg, rotation_error_deg.norm());
  }
  double sum = 0, largest = 0;
  for (double e : normalised) {
    sum += e * e;
    largest = std::max(largest, std::abs(e));
  }
  const double rms = std::sqrt(sum / static_cast<double>(normalised.size()));
  std::printf("  normalised errors: RMS %.2f, largest %.2f over %zu; worst %.3f mm %.4f deg\n", rms,
              largest, normalised.size(), worst_mm, worst_deg);
  EXPECT_GT(rms, 0.7);
  EXPECT_LT(rms, 1.4);
  EXPECT_LT(largest, 4.0);
  EXPECT_LT(worst_mm, 0.5);
  EXPECT_LT(worst_deg, 0.05);
}

}  // namespace
}  // namespace rgbdcal
