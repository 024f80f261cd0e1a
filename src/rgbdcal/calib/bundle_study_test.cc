// Monte Carlo study of the bundle method (labelled `study`: Release only): on the cuboid cell with
// every error the pipeline's priors state (corner noise, rig build, hand-eye, robot accuracy) drawn
// from those sigmas, the standard deviations the bundle reports describe its actual errors, and it
// places the cameras better than the TCP chain.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/calib/bundle_test_util.h"
#include "rgbdcal/calib/pose_uncertainty.h"

namespace rgbdcal {
namespace {

using bundle_test::Cell;
using bundle_test::Perturbation;

TEST(BundleStudy, ReportedSigmasMatchTheErrorsOver40Seeds) {
  double z_translation_sq = 0, z_rotation_sq = 0, bundle_sum = 0, tcp_sum = 0;
  double corner_actual_sq = 0, corner_predicted_sq = 0;
  int z_count = 0, views = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    std::mt19937_64 rng(seed * 7919);
    std::normal_distribution<double> normal(0, 1);
    Cell cell;
    cell.BuildOffCad(0.0006, 0.12, rng);
    std::vector<Rigid3d> reported;
    for (const Rigid3d& pose : cell.base_from_tcp_true) {
      reported.push_back(pose * Perturbation(0.00015, 0.015, rng).Inverse());
    }
    const Rigid3d handeye = cell.tcp_from_cam * Perturbation(0.0004, 0.03, rng);
    std::vector<BundleView> observed = cell.Views(reported);
    for (BundleView& view : observed) {
      for (Eigen::Vector2d& pixel : view.pixels) {
        pixel += 0.1 * Eigen::Vector2d(normal(rng), normal(rng));
      }
    }
    BundleOptions options;
    options.refine_rig = true;
    const BundleResult result =
        BundleAdjustSet(observed, cell.rig_nominal, handeye, std::nullopt, options);
    ASSERT_TRUE(result.summary.success) << result.summary.message;
    ASSERT_TRUE(result.summary.covariance_ok);
    for (int camera = 0; camera < 6; ++camera) {
      const Rigid3d& truth = cell.base_from_cam[static_cast<size_t>(camera)];
      const BundleCameraPose& pose = result.cameras.at(camera);
      const Eigen::Vector3d dt_mm = 1e3 * (pose.base_from_cam.translation - truth.translation);
      // Rotation error about the base axes: est = exp(d) * truth.
      const Eigen::AngleAxisd d(pose.base_from_cam.rotation * truth.rotation.conjugate());
      const Eigen::Vector3d dr_deg = RadToDeg(d.angle()) * d.axis();
      for (int k = 0; k < 3; ++k) {
        z_translation_sq += std::pow(dt_mm[k] / pose.translation_std_mm[k], 2);
        z_rotation_sq += std::pow(dr_deg[k] / pose.rotation_std_deg[k], 2);
        ++z_count;
      }
      bundle_sum += dt_mm.norm();
      // At the corners of the board the view sees: the displacement the full covariance
      // predicts, against the actual one.
      const BoardSpec& board = cell.rig_true.boards[static_cast<size_t>(camera / 2)];
      std::vector<Eigen::Vector3d> corners;
      double actual_sq = 0;
      for (int id = 0; id < board.NumCharucoCorners(); ++id) {
        corners.push_back(cell.base_from_rig * board.rig_from_board *
                          CharucoCornerInBoard(board, id));
        actual_sq += (pose.base_from_cam * (truth.Inverse() * corners.back()) - corners.back())
                         .squaredNorm();
      }
      corner_actual_sq += actual_sq / static_cast<double>(corners.size());
      corner_predicted_sq += std::pow(
          PredictedRmsDisplacement(pose.covariance, pose.base_from_cam.translation, corners), 2);
      // The full covariance's diagonal is the reported standard deviations.
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(std::sqrt(pose.covariance(k, k)), DegToRad(pose.rotation_std_deg[k]), 1e-12);
        EXPECT_NEAR(std::sqrt(pose.covariance(3 + k, 3 + k)), 1e-3 * pose.translation_std_mm[k],
                    1e-12);
      }
      tcp_sum += 1e3 * TranslationDistance(reported[static_cast<size_t>(camera)] * handeye, truth);
      ++views;
    }
  }
  const double z_translation = std::sqrt(z_translation_sq / z_count);
  const double z_rotation = std::sqrt(z_rotation_sq / z_count);
  std::printf(
      "normalised error RMS: translation %.2f, rotation %.2f; mean error bundle %.3f mm, "
      "tcp %.3f mm\n",
      z_translation, z_rotation, bundle_sum / views, tcp_sum / views);
  // 720 normalised errors per kind (correlated within a seed): an honest sigma gives ~1.
  EXPECT_GT(z_translation, 0.7);
  EXPECT_LT(z_translation, 1.4);
  EXPECT_GT(z_rotation, 0.7);
  EXPECT_LT(z_rotation, 1.4);
  EXPECT_LT(bundle_sum, tcp_sum);
  // 240 views: the pooled RMS at the corners, actual over predicted.
  const double corner_ratio = std::sqrt(corner_actual_sq / corner_predicted_sq);
  std::printf("at the corners: actual %.3f mm RMS, predicted %.3f (ratio %.3f)\n",
              1e3 * std::sqrt(corner_actual_sq / views),
              1e3 * std::sqrt(corner_predicted_sq / views), corner_ratio);
  EXPECT_GT(corner_ratio, 0.7);
  EXPECT_LT(corner_ratio, 1.4);
}

}  // namespace
}  // namespace rgbdcal
