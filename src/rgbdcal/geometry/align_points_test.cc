#include "rgbdcal/geometry/align_points.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

Rigid3d RandomRigid(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  const Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return Rigid3d(q.normalized(), Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
}

// 1,000 random transforms, 20 points in a 1 m cube, 1 mm isotropic noise on the target points.
// First-order theory: the rotation error dtheta has covariance sigma^2 H^-1 with
// H = sum_i (|c_i|^2 I - c_i c_i^T) over the centred points, and the centroid's translation error
// has covariance sigma^2 / N I. So both normalised errors are chi-square with 3 degrees of freedom:
// their mean over 1,000 trials is 3 +- 0.08 (one standard error) and no single trial exceeds ~26 (p
// = 1e-5).
TEST(AlignPoints, KabschRecoversRandomTransformsWithinNoisePrediction) {
  std::mt19937 rng(1991);
  std::uniform_real_distribution<double> uniform(-0.5, 0.5);
  const double sigma_m = 0.001;
  std::normal_distribution<double> noise(0, sigma_m);
  const int trials = 1000, n = 20;
  double sum_chi2_rotation = 0, sum_chi2_translation = 0, sum_rms2 = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const Rigid3d target_from_source = RandomRigid(rng);
    std::vector<Eigen::Vector3d> source, target;
    for (int i = 0; i < n; ++i) {
      source.emplace_back(uniform(rng), uniform(rng), uniform(rng) + 1.0);
      target.push_back(target_from_source * source.back() +
                       Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    const AlignPointsResult result = AlignPoints(source, target);
    ASSERT_TRUE(result.summary.success) << result.summary.message;
    EXPECT_EQ(result.scale, 1.0);

    Eigen::Vector3d source_mean = Eigen::Vector3d::Zero();
    for (const auto& x : source) source_mean += x / n;
    Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
    for (const auto& x : source) {
      const Eigen::Vector3d c = target_from_source.rotation * (x - source_mean);
      information += Skew(c).transpose() * Skew(c);
    }
    const Eigen::AngleAxisd rotation_error(result.target_from_source.rotation *
                                           target_from_source.rotation.conjugate());
    const Eigen::Vector3d dtheta = rotation_error.angle() * rotation_error.axis();
    const Eigen::Vector3d dcentroid =
        result.target_from_source * source_mean - target_from_source * source_mean;
    const double chi2_rotation = dtheta.dot(information * dtheta) / (sigma_m * sigma_m);
    const double chi2_translation = n * dcentroid.squaredNorm() / (sigma_m * sigma_m);
    EXPECT_LT(chi2_rotation, 30) << "trial " << trial;
    EXPECT_LT(chi2_translation, 30) << "trial " << trial;
    sum_chi2_rotation += chi2_rotation;
    sum_chi2_translation += chi2_translation;
    // n * rms^2 / sigma^2 is chi-square with 3n - 6 = 54 degrees of freedom; 2.5 sigma bounds a
    // single trial's rms (p < 1e-6).
    EXPECT_LT(result.summary.rms_residual_m, 2.5 * sigma_m);
    sum_rms2 += result.summary.rms_residual_m * result.summary.rms_residual_m;
  }
  EXPECT_NEAR(sum_chi2_rotation / trials, 3.0, 0.35);
  EXPECT_NEAR(sum_chi2_translation / trials, 3.0, 0.35);
  // The residual estimates the noise: E[rms^2] = sigma^2 (3n - 6) / n; the mean over 1,000 trials
  // has a relative standard error of 0.6 %.
  EXPECT_NEAR(sum_rms2 / trials / (sigma_m * sigma_m * (3.0 * n - 6) / n), 1.0, 0.03);
}

TEST(AlignPoints, UmeyamaRecoversScaleExactlyAndWithinNoise) {
  std::mt19937 rng(36);
  std::uniform_real_distribution<double> uniform(-0.5, 0.5);
  std::normal_distribution<double> noise(0, 0.001);
  AlignPointsOptions options;
  options.estimate_scale = true;
  for (int trial = 0; trial < 200; ++trial) {
    const Rigid3d target_from_source = RandomRigid(rng);
    const double scale = 0.5 + uniform(rng) + 0.5;  // [0.5, 1.5)
    std::vector<Eigen::Vector3d> source, exact, noisy;
    double spread = 0;
    for (int i = 0; i < 30; ++i) {
      source.emplace_back(uniform(rng), uniform(rng), uniform(rng));
      exact.push_back(target_from_source.rotation * (scale * source.back()) +
                      target_from_source.translation);
      noisy.push_back(exact.back() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& x : source) mean += x / 30.0;
    for (const auto& x : source) spread += (x - mean).squaredNorm();
    const AlignPointsResult exact_fit = AlignPoints(source, exact, {}, options);
    ASSERT_TRUE(exact_fit.summary.success);
    EXPECT_NEAR(exact_fit.scale, scale, 1e-12);
    EXPECT_THAT(exact_fit.target_from_source, Rigid3dNear(target_from_source, 1e-12, 1e-12));
    EXPECT_LT(exact_fit.summary.rms_residual_m, 1e-12);
    // Scale error to first order: sigma / sqrt(sum |c_i|^2); 5 of those bound it.
    const AlignPointsResult noisy_fit = AlignPoints(source, noisy, {}, options);
    EXPECT_NEAR(noisy_fit.scale, scale, 5 * 0.001 / std::sqrt(spread));
  }
}

TEST(AlignPoints, WeightsSelectPoints) {
  // Three exact correspondences plus one gross outlier with weight zero.
  const Rigid3d truth =
      Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.1, 0.2, 0.3), 5, 10, 15);
  std::vector<Eigen::Vector3d> source = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
  std::vector<Eigen::Vector3d> target;
  for (const auto& x : source) target.push_back(truth * x);
  target[3] += Eigen::Vector3d(0.5, 0, 0);
  const AlignPointsResult result = AlignPoints(source, target, {1, 1, 1, 0});
  ASSERT_TRUE(result.summary.success);
  EXPECT_THAT(result.target_from_source, Rigid3dNear(truth, 1e-12, 1e-12));
  // With equal weight the outlier pulls the estimate away.
  EXPECT_GT(TranslationDistance(AlignPoints(source, target).target_from_source, truth), 0.01);
}

TEST(AlignPoints, NeverReturnsAReflection) {
  // A mirrored point set: the best proper rotation still has det +1.
  std::vector<Eigen::Vector3d> source = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<Eigen::Vector3d> target;
  for (const auto& x : source) target.emplace_back(x.x(), x.y(), -x.z());
  const AlignPointsResult result = AlignPoints(source, target);
  ASSERT_TRUE(result.summary.success);
  EXPECT_NEAR(result.target_from_source.RotationMatrix().determinant(), 1.0, 1e-12);
}

TEST(AlignPoints, ReportsDegenerateInputAsFailureAndBadInputAsError) {
  EXPECT_FALSE(AlignPoints({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}}).summary.success);
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  const AlignPointsResult collinear = AlignPoints(line, line);
  EXPECT_FALSE(collinear.summary.success);
  EXPECT_THAT(collinear.summary.message, ::testing::HasSubstr("collinear"));
  EXPECT_THROW(AlignPoints(line, {{0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(AlignPoints(line, line, {1, 1, 1}), std::invalid_argument);
  EXPECT_THROW(AlignPoints(line, line, {1, 1, -1, 1}), std::invalid_argument);
  std::vector<Eigen::Vector3d> with_nan = line;
  with_nan[1].x() = std::nan("");
  EXPECT_THROW(AlignPoints(with_nan, line), std::invalid_argument);
}

}  // namespace
}  // namespace rgbdcal
