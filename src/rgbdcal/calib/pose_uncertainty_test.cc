#include "rgbdcal/calib/pose_uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <random>

#include "rgbdcal/calib/bundle_test_util.h"

namespace rgbdcal {
namespace {

using bundle_test::Cell;
using bundle_test::Perturbation;

// cv::solvePnP on the corners, from the true pose.
Rigid3d SolvePnp(const std::vector<Eigen::Vector2d>& pixels,
                 const std::vector<Eigen::Vector3d>& points, const Intrinsics& intrinsics,
                 const Rigid3d& start) {
  std::vector<cv::Point2d> image;
  std::vector<cv::Point3d> object;
  for (size_t i = 0; i < pixels.size(); ++i) {
    image.emplace_back(pixels[i].x(), pixels[i].y());
    object.emplace_back(points[i].x(), points[i].y(), points[i].z());
  }
  const cv::Matx33d k(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1);
  const Eigen::AngleAxisd start_rotation(start.rotation);
  const Eigen::Vector3d r = start_rotation.angle() * start_rotation.axis();
  cv::Vec3d rvec(r.x(), r.y(), r.z()),
      tvec(start.translation.x(), start.translation.y(), start.translation.z());
  cv::solvePnP(object, image, k, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  const Eigen::Vector3d rv(rvec[0], rvec[1], rvec[2]);
  return Rigid3d(QuaternionFromRotationVector(rv), Eigen::Vector3d(tvec[0], tvec[1], tvec[2]));
}

Eigen::Matrix<double, 6, 1> LeftError(const Rigid3d& estimate, const Rigid3d& truth) {
  const Eigen::AngleAxisd turn(estimate.rotation * truth.rotation.conjugate());
  Eigen::Matrix<double, 6, 1> d;
  d << turn.angle() * turn.axis(), estimate.translation - truth.translation;
  return d;
}

// The corners of the board a cell's view sees, in the base frame (by the true cell).
std::vector<Eigen::Vector3d> BoardCornersInBase(const Cell& cell, int camera) {
  const BoardSpec& board = cell.rig_true.boards[static_cast<size_t>(camera / 2)];
  std::vector<Eigen::Vector3d> corners;
  for (int id = 0; id < board.NumCharucoCorners(); ++id) {
    corners.push_back(cell.base_from_rig * board.rig_from_board * CharucoCornerInBoard(board, id));
  }
  return corners;
}

// Over repeated noise, the PnP pose's errors have the covariance PnpPoseCovariance predicts from
// one noisy view's residuals: per axis, the predicted and the observed standard deviations agree
// within 15 % (500 trials: ~3 % sampling error), and the corner noise comes out as drawn.
TEST(PnpPoseCovariance, DescribesThePosesErrorsOverRepeatedNoise) {
  const Cell cell;
  const std::vector<BundleView> views = cell.Views();
  const BundleView& view = views[3];
  const Rigid3d truth =
      cell.base_from_cam[3].Inverse() * cell.base_from_rig * cell.rig_true.boards[1].rig_from_board;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0, 0.2);
  Matrix6d observed = Matrix6d::Zero(), predicted = Matrix6d::Zero();
  double sigma_sum = 0;
  const int trials = 500;
  for (int t = 0; t < trials; ++t) {
    std::vector<Eigen::Vector2d> noisy = view.pixels;
    for (Eigen::Vector2d& p : noisy) p += Eigen::Vector2d(normal(rng), normal(rng));
    const Rigid3d pose = SolvePnp(noisy, view.points_in_board, cell.intrinsics, truth);
    const Eigen::Matrix<double, 6, 1> d = LeftError(pose, truth);
    observed += d * d.transpose() / trials;
    double sigma = 0;
    const std::optional<Matrix6d> c =
        PnpPoseCovariance(noisy, view.points_in_board, cell.intrinsics, pose, &sigma);
    ASSERT_TRUE(c.has_value());
    predicted += *c / trials;
    sigma_sum += sigma / trials;
  }
  EXPECT_NEAR(sigma_sum, 0.2, 0.01);
  for (int k = 0; k < 6; ++k) {
    const double ratio = std::sqrt(observed(k, k) / predicted(k, k));
    std::printf("axis %d: observed std %.3g, predicted %.3g (ratio %.3f)\n", k,
                std::sqrt(observed(k, k)), std::sqrt(predicted(k, k)), ratio);
    EXPECT_GT(ratio, 0.85) << k;
    EXPECT_LT(ratio, 1.15) << k;
  }
  // Too few corners, or a point behind the camera: no covariance.
  EXPECT_FALSE(PnpPoseCovariance({view.pixels.begin(), view.pixels.begin() + 3},
                                 {view.points_in_board.begin(), view.points_in_board.begin() + 3},
                                 cell.intrinsics, truth));
  EXPECT_FALSE(PnpPoseCovariance(view.pixels, view.points_in_board, cell.intrinsics,
                                 Rigid3d(truth.rotation, -truth.translation)));
}

// The TCP method with only a robot translation error: each camera centre moves by that error,
// rotated into the base frame, so its covariance is sigma^2 I and its rotation does not move.
TEST(PredictPoseCovariance, TcpMovesTheCentreByTheRobotsError) {
  const Cell cell;
  std::vector<UncertainView> views;
  for (int camera = 0; camera < 6; ++camera) {
    UncertainView& view = views.emplace_back();
    view.observation.camera = camera;
    view.observation.board = camera / 2;
    view.observation.base_from_tcp = cell.base_from_tcp_true[static_cast<size_t>(camera)];
  }
  PoseErrorBudget budget;  // all zero but:
  budget.robot_translation_m = 0.001;
  const std::map<int, Matrix6d> covariance = PredictPoseCovariance(
      ChainMethod::kTcp, views, cell.rig_nominal, cell.tcp_from_cam, budget, 0, 4000);
  ASSERT_EQ(covariance.size(), 6u);
  for (const auto& [camera, c] : covariance) {
    const double rotation_norm = c.topLeftCorner<3, 3>().norm();
    EXPECT_LT(rotation_norm, 1e-20) << camera;
    // 4000 samples: ~2.2 % sampling error on a variance, ~1.6 % on a covariance of 1e-6.
    const Eigen::Matrix3d centre = c.bottomRightCorner<3, 3>() / 1e-6;
    const double worst = (centre - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    EXPECT_LT(worst, 0.1) << camera << "\n" << centre;
  }
}

// Over repeated cells (rig built off its CAD, robot and hand-eye off, noisy corners), what the
// TCP method and the cuboid chain predict at each view's board corners is what they get: the
// pooled RMS of the actual displacement over the predicted one is within 0.8-1.25 (40 cells x 6
// views, each method's prediction from that cell's own noisy data).
TEST(PredictPoseCovariance, PredictedDisplacementIsWhatTheMethodsGetOverRepeatedCells) {
  // The bundle's defaults: 0.15 mm, 0.4 mm, 0.6 mm and their angles.
  const PoseErrorBudget budget = BudgetOf(BundleOptions());
  double actual_sq[2] = {0, 0}, predicted_sq[2] = {0, 0};
  int count = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    std::mt19937_64 rng(seed * 104729);
    std::normal_distribution<double> normal(0, 1);
    Cell cell;
    cell.BuildOffCad(budget.rig_translation_m, budget.rig_rotation_deg, rng);
    const Rigid3d hand_eye = cell.tcp_from_cam * Perturbation(budget.handeye_translation_m,
                                                              budget.handeye_rotation_deg, rng);
    std::vector<UncertainView> views;
    const std::vector<BundleView> exact = cell.Views();
    for (const BundleView& observed : exact) {
      std::vector<Eigen::Vector2d> noisy = observed.pixels;
      for (Eigen::Vector2d& p : noisy) p += 0.15 * Eigen::Vector2d(normal(rng), normal(rng));
      UncertainView& view = views.emplace_back();
      view.observation.camera = observed.camera;
      view.observation.board = observed.board;
      view.observation.base_from_tcp =
          cell.base_from_tcp_true[static_cast<size_t>(observed.camera)] *
          Perturbation(budget.robot_translation_m, budget.robot_rotation_deg, rng);
      view.observation.cam_from_board =
          SolvePnp(noisy, observed.points_in_board, cell.intrinsics, *observed.cam_from_board);
      view.cam_from_board_covariance = PnpPoseCovariance(
          noisy, observed.points_in_board, cell.intrinsics, *view.observation.cam_from_board);
    }
    std::vector<PoseObservation> observations;
    for (const UncertainView& view : views) observations.push_back(view.observation);
    const PoseMethodResult estimates[2] = {
        EstimateTcpPoses(observations, hand_eye),
        EstimateRigChainPoses(observations, cell.rig_nominal, hand_eye, 0)};
    for (int m = 0; m < 2; ++m) {
      const std::map<int, Matrix6d> covariance =
          PredictPoseCovariance(m == 0 ? ChainMethod::kTcp : ChainMethod::kRigChain, views,
                                cell.rig_nominal, hand_eye, budget, 0, 256, seed);
      for (int camera = 0; camera < 6; ++camera) {
        const Rigid3d& estimate = estimates[m].base_from_cam.at(camera);
        const Rigid3d& truth = cell.base_from_cam[static_cast<size_t>(camera)];
        const std::vector<Eigen::Vector3d> corners = BoardCornersInBase(cell, camera);
        double sq = 0;
        for (const Eigen::Vector3d& x : corners) {
          sq += (estimate * (truth.Inverse() * x) - x).squaredNorm() / corners.size();
        }
        actual_sq[m] += sq;
        predicted_sq[m] += std::pow(
            PredictedRmsDisplacement(covariance.at(camera), estimate.translation, corners), 2);
      }
    }
    count += 6;
  }
  for (int m = 0; m < 2; ++m) {
    const double actual_mm = 1e3 * std::sqrt(actual_sq[m] / count);
    const double predicted_mm = 1e3 * std::sqrt(predicted_sq[m] / count);
    std::printf("%s: at the corners, actual %.3f mm RMS, predicted %.3f (ratio %.3f)\n",
                m == 0 ? "tcp" : "cuboid", actual_mm, predicted_mm, actual_mm / predicted_mm);
    EXPECT_GT(actual_mm / predicted_mm, 0.8);
    EXPECT_LT(actual_mm / predicted_mm, 1.25);
  }
}

TEST(PredictedRmsDisplacement, RotationAboutTheCentreAndTranslationAdd) {
  Matrix6d covariance = Matrix6d::Zero();
  covariance(2, 2) = 1e-6;  // 1 mrad about base z
  covariance(3, 3) = 4e-6;  // 2 mm along x
  // A point 1 m from the centre along y: the rotation moves it 1 mm along x.
  EXPECT_NEAR(
      PredictedRmsDisplacement(covariance, Eigen::Vector3d(1, 2, 3), {Eigen::Vector3d(1, 3, 3)}),
      std::sqrt(1e-6 + 4e-6), 1e-12);
  // On the rotation axis, only the translation.
  EXPECT_NEAR(
      PredictedRmsDisplacement(covariance, Eigen::Vector3d(1, 2, 3), {Eigen::Vector3d(1, 2, 5)}),
      2e-3, 1e-12);
  EXPECT_EQ(PredictedRmsDisplacement(covariance, Eigen::Vector3d::Zero(), {}), 0);
}

}  // namespace
}  // namespace rgbdcal
