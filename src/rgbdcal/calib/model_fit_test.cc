#include "rgbdcal/calib/model_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "rgbdcal/calib/bundle_test_util.h"

namespace rgbdcal {
namespace {

using bundle_test::Cell;
using bundle_test::Perturbation;
using ::testing::ElementsAre;

TEST(ChiSquareUpperTail, MatchesClosedFormsAndTables) {
  for (double x : {0.0, 0.5, 3.0, 17.0, 80.0}) {
    EXPECT_NEAR(ChiSquareUpperTail(x, 2), std::exp(-x / 2), 1e-13) << x;
    EXPECT_NEAR(ChiSquareUpperTail(x, 4), std::exp(-x / 2) * (1 + x / 2), 1e-13) << x;
    EXPECT_NEAR(ChiSquareUpperTail(x, 1), std::erfc(std::sqrt(x / 2)), 1e-12) << x;
  }
  // Printed tables' quantiles: 5 % for 10 degrees of freedom, 1 % for 30.
  EXPECT_NEAR(ChiSquareUpperTail(18.307, 10), 0.05, 1e-5);
  EXPECT_NEAR(ChiSquareUpperTail(50.892, 30), 0.01, 1e-5);
  // Even degrees of freedom 2 m: exp(-x/2) sum_{i<m} (x/2)^i / i!, up to a bundle's 150.
  for (int dof : {6, 30, 150}) {
    for (double x : {0.3 * dof, 1.0 * dof, 1.4 * dof, 3.0 * dof}) {
      double term = 1, sum = 1;
      for (int i = 1; i < dof / 2; ++i) sum += (term *= x / 2 / i);
      const double exact = std::exp(-x / 2) * sum;
      EXPECT_NEAR(ChiSquareUpperTail(x, dof), exact, 1e-12 + 1e-10 * exact) << dof << " " << x;
    }
  }
  EXPECT_GE(ChiSquareUpperTail(1000, 6), 0);
  EXPECT_LT(ChiSquareUpperTail(1000, 6), 1e-200);
  EXPECT_EQ(ChiSquareUpperTail(5, 0), 1);
  EXPECT_TRUE(std::isnan(ChiSquareUpperTail(NAN, 6)));
}

// The cell's views with corner noise of `sigma_px` per coordinate, and each view's own fit: its
// pose alone on its corners, the rig held where it is (what PnP gives).
struct NoisyViews {
  std::vector<BundleView> views;
  std::vector<double> own_rms_px;
};
NoisyViews Noisy(const Cell& cell, std::vector<BundleView> views, double sigma_px,
                 std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0, sigma_px);
  NoisyViews out;
  for (BundleView& view : views) {
    for (Eigen::Vector2d& pixel : view.pixels) pixel += Eigen::Vector2d(noise(rng), noise(rng));
    BundleOptions alone;
    alone.use_tcp_priors = false;
    alone.estimate_tcp_from_cam = false;
    const BundleResult own =
        BundleAdjustSet({view}, cell.rig_nominal, std::nullopt, cell.base_from_rig, alone);
    out.own_rms_px.push_back(own.summary.success ? own.summary.reprojection_rms_px : 0);
  }
  out.views = std::move(views);
  return out;
}

// The robot poses as reported, off by the arm's stated accuracy.
std::vector<Rigid3d> Reported(const Cell& cell, std::mt19937_64& rng) {
  std::vector<Rigid3d> reported;
  for (const Rigid3d& pose : cell.base_from_tcp_true) {
    reported.push_back(pose * Perturbation(0.00015, 0.015, rng).Inverse());
  }
  return reported;
}

// With the model right (every error drawn from the sigmas the bundle states), the statistic is
// chi-square: over 12 cells its mean over the degrees of freedom is near 1, and nothing is
// refuted.
TEST(ModelFit, TheRightModelFitsItsStatedErrors) {
  const Cell cell;
  double sum_ratio = 0;
  int seeds = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    std::mt19937_64 rng(seed);
    const std::vector<Rigid3d> reported = Reported(cell, rng);
    const Rigid3d hand_eye = cell.tcp_from_cam * Perturbation(0.0004, 0.03, rng);
    const NoisyViews noisy = Noisy(cell, cell.Views(reported), 0.1, rng);
    const BundleResult bundle =
        BundleAdjustSet(noisy.views, cell.rig_nominal, hand_eye, std::nullopt);
    const ModelFit fit = FitOfBundle(bundle, noisy.own_rms_px, hand_eye);
    ASSERT_TRUE(fit.tested) << fit.untested_why;
    // 6 views' own poses and 42 prior components (6 robot poses, the hand-eye) against 48 free
    // parameters (6 cameras, the rig's placement, the hand-eye).
    EXPECT_EQ(fit.dof, 30);
    EXPECT_EQ(fit.views, 6);
    EXPECT_EQ(fit.priors.size(), 2u);
    EXPECT_EQ(fit.priors.at("robot").components, 36);
    EXPECT_FALSE(fit.refuted) << seed << ": chi2 " << fit.chi2 << " p " << fit.p_value;
    EXPECT_FALSE(fit.misfit) << fit.reprojection_rms_px << " " << fit.views_rms_px;
    EXPECT_GT(fit.p_value, 1e-4) << seed;
    ASSERT_TRUE(fit.hand_eye_moved_mm);
    EXPECT_LT(*fit.hand_eye_moved_mm, 2.0);
    sum_ratio += fit.chi2 / fit.dof;
    ++seeds;
  }
  std::printf("right model: mean chi2 / dof %.3f over %d cells\n", sum_ratio / seeds, seeds);
  EXPECT_NEAR(sum_ratio / seeds, 1.0, 0.35);
}

// Colour intrinsics off (the corners seen through fx, fy 0.5 % longer and the principal point 2
// px away from the recorded ones): the corners cannot all fit, and the test says so.
TEST(ModelFit, OffIntrinsicsDoNotFit) {
  Cell cell;
  const Intrinsics recorded = cell.intrinsics;
  cell.intrinsics.fx *= 1.005;
  cell.intrinsics.fy *= 1.005;
  cell.intrinsics.cx += 2;
  cell.intrinsics.cy -= 2;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    std::mt19937_64 rng(seed);
    std::vector<BundleView> views = cell.Views(Reported(cell, rng));
    for (BundleView& view : views) view.intrinsics = recorded;
    const Rigid3d hand_eye = cell.tcp_from_cam * Perturbation(0.0004, 0.03, rng);
    const NoisyViews noisy = Noisy(cell, views, 0.1, rng);
    const BundleResult bundle =
        BundleAdjustSet(noisy.views, cell.rig_nominal, hand_eye, std::nullopt);
    const ModelFit fit = FitOfBundle(bundle, noisy.own_rms_px, hand_eye);
    std::printf(
        "off intrinsics, seed %d: %.3f against %.3f px, chi2 %.1f / %d, hand-eye's %.1f / %d\n",
        static_cast<int>(seed), fit.reprojection_rms_px, fit.views_rms_px, fit.chi2, fit.dof,
        fit.priors.at("hand_eye").chi2, fit.priors.at("hand_eye").components);
    ASSERT_TRUE(fit.tested) << fit.untested_why;
    EXPECT_TRUE(fit.refuted);
    EXPECT_LT(fit.p_value, 1e-6);
    // Here the poses absorb it, and the hand-eye takes the strain; in the simulated cell, whose
    // corner noise the bundle estimates from its residuals, the corners do (pipeline tests).
    EXPECT_FALSE(fit.misfit);
    EXPECT_THAT(fit.pulled, ElementsAre("hand_eye"));
  }
}

// A hand-eye 3 mm and 0.3 deg off where its stated accuracy is 0.4 mm and 0.03 deg: the corners
// fit, but only by pulling the hand-eye far beyond its sigmas; the test names it, and how far it
// moved.
TEST(ModelFit, AHandEyeOffBeyondItsStatedAccuracyIsPulled) {
  const Cell cell;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    std::mt19937_64 rng(seed);
    const std::vector<Rigid3d> reported = Reported(cell, rng);
    Eigen::Vector3d offset_m(0.003, -0.002, 0.001);
    const Rigid3d hand_eye =
        cell.tcp_from_cam *
        Rigid3d(QuaternionFromRotationVector(Eigen::Vector3d(0.3, 0, -0.2) * DegToRad(1.0)),
                offset_m);
    const NoisyViews noisy = Noisy(cell, cell.Views(reported), 0.1, rng);
    const BundleResult bundle =
        BundleAdjustSet(noisy.views, cell.rig_nominal, hand_eye, std::nullopt);
    const ModelFit fit = FitOfBundle(bundle, noisy.own_rms_px, hand_eye);
    ASSERT_TRUE(fit.tested) << fit.untested_why;
    std::printf("hand-eye off, seed %d: chi2 %.1f / %d, hand-eye's %.1f / 6, moved %.2f mm\n",
                static_cast<int>(seed), fit.chi2, fit.dof, fit.priors.at("hand_eye").chi2,
                *fit.hand_eye_moved_mm);
    EXPECT_TRUE(fit.refuted);
    EXPECT_THAT(fit.pulled, ElementsAre("hand_eye"));
    // It moved most of the way back to the truth (3.7 mm off).
    EXPECT_GT(*fit.hand_eye_moved_mm, 2.5);
    EXPECT_LT(*fit.hand_eye_moved_mm, 4.5);
  }
}

TEST(ModelFit, UntestedWithoutTheViewsOwnFits) {
  const Cell cell;
  const BundleResult bundle =
      BundleAdjustSet(cell.Views(), cell.rig_nominal, cell.tcp_from_cam, std::nullopt);
  ModelFit fit = FitOfBundle(bundle, {});
  EXPECT_FALSE(fit.tested);
  EXPECT_FALSE(fit.refuted);
  EXPECT_THAT(fit.untested_why, ::testing::HasSubstr("no board pose of its own"));
  BundleResult failed;
  fit = FitOfBundle(failed, {});
  EXPECT_FALSE(fit.tested);
  EXPECT_EQ(fit.untested_why, "the bundle failed");
}

}  // namespace
}  // namespace rgbdcal
