#include "rgbdcal/sim/robot.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rgbdcal::sim {
namespace {

TEST(LookAt, CameraLooksAtTheTargetWithImageYDown) {
  const Eigen::Vector3d eye(1, 2, 1.5), target(2, 3, 0.8);
  const Rigid3d base_from_cam = LookAt(eye, target);
  const Eigen::Vector3d target_in_cam = base_from_cam.Inverse() * target;
  EXPECT_NEAR(target_in_cam.x(), 0, 1e-12);
  EXPECT_NEAR(target_in_cam.y(), 0, 1e-12);
  EXPECT_NEAR(target_in_cam.z(), (target - eye).norm(), 1e-12);
  // Camera x is horizontal; camera y points downwards in the world.
  EXPECT_NEAR((base_from_cam.rotation * Eigen::Vector3d::UnitX()).z(), 0, 1e-12);
  EXPECT_LT((base_from_cam.rotation * Eigen::Vector3d::UnitY()).z(), 0);
  EXPECT_NEAR(base_from_cam.RotationMatrix().determinant(), 1, 1e-12);
  // Straight down still gives a valid frame.
  EXPECT_NEAR(LookAt(eye, eye - Eigen::Vector3d::UnitZ()).RotationMatrix().determinant(), 1, 1e-12);
}

TEST(SimulateVisits, ErrorsHaveTheConfiguredSpreadAndAccuracyRepeats) {
  std::mt19937_64 rng(4600);
  RobotErrorOptions options;
  const std::vector<Rigid3d> nominal(200,
                                     Rigid3d::FromTranslationEulerXyzDeg({1, 0, 1}, 10, 20, 30));
  const auto visits = SimulateVisits(nominal, 2, options, rng);
  double sum_sq_accuracy = 0, sum_sq_repeat = 0;
  for (size_t i = 0; i < nominal.size(); ++i) {
    const Rigid3d error0 = nominal[i].Inverse() * visits[0][i];
    const Rigid3d between = visits[0][i].Inverse() * visits[1][i];
    sum_sq_accuracy += error0.translation.squaredNorm();
    sum_sq_repeat += between.translation.squaredNorm();
  }
  // 3-D RMS: sqrt(3) sigma for accuracy (plus negligible repeatability); the difference of two
  // visits has sqrt(2) * sqrt(3) sigma_repeat.
  const double accuracy_rms = std::sqrt(sum_sq_accuracy / nominal.size());
  const double repeat_rms = std::sqrt(sum_sq_repeat / nominal.size());
  EXPECT_NEAR(accuracy_rms / (std::sqrt(3.0) * options.accuracy_sigma_m), 1.0, 0.12);
  EXPECT_NEAR(repeat_rms / (std::sqrt(6.0) * options.repeatability_sigma_m), 1.0, 0.12);
}

}  // namespace
}  // namespace rgbdcal::sim
