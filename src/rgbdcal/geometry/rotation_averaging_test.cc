#include "rgbdcal/geometry/rotation_averaging.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

Eigen::Quaterniond Perturb(const Eigen::Quaterniond& q, double sigma_rad, std::mt19937& rng) {
  std::normal_distribution<double> normal(0, sigma_rad);
  const Eigen::Vector3d w(normal(rng), normal(rng), normal(rng));
  return q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()));
}

TEST(AverageRotations, NoisyCopiesConvergeToTruth) {
  std::mt19937 rng(42);
  const Eigen::Quaterniond truth =
      Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d::Zero(), 40, -70, 120).rotation;
  const double sigma = DegToRad(2.0);
  double previous_error = INFINITY;
  for (int n : {10, 100, 1000, 10000}) {
    std::vector<Eigen::Quaterniond> copies;
    for (int i = 0; i < n; ++i) {
      Eigen::Quaterniond q = Perturb(truth, sigma, rng);
      if (i % 2) q.coeffs() *= -1;  // random signs must not matter
      copies.push_back(q);
    }
    const double error = AngularDistanceRad(AverageRotations(copies), truth);
    // The mean of n copies with per-axis sigma has per-axis error sigma/sqrt(n); its angle is a
    // Maxwell variable with mean 1.6 sigma/sqrt(n). 5 sigma/sqrt(n) bounds it with margin.
    EXPECT_LT(error, 5 * sigma / std::sqrt(n)) << n << " copies";
    if (n >= 1000) {
      EXPECT_LT(error, previous_error * 1.5);
    }
    previous_error = error;
  }
}

TEST(AverageRotations, ExactForIdenticalAndSymmetricInputs) {
  const Eigen::Quaterniond q =
      Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d::Zero(), 10, 20, 30).rotation;
  EXPECT_NEAR(AngularDistanceRad(AverageRotations({q, q, Eigen::Quaterniond(-q.coeffs())}), q), 0,
              1e-12);
  // +-10 deg about z around q averages to q exactly.
  const Eigen::Quaterniond plus =
      q * Eigen::Quaterniond(Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond minus =
      q * Eigen::Quaterniond(Eigen::AngleAxisd(-0.17, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(AngularDistanceRad(AverageRotations({plus, minus}), q), 0, 1e-12);
  // Weights: all weight on one input returns it.
  EXPECT_NEAR(AngularDistanceRad(AverageRotations({plus, minus}, {1.0, 0.0}), plus), 0, 1e-12);
}

TEST(AverageRotations, RejectsBadInput) {
  EXPECT_THROW(AverageRotations({}), std::invalid_argument);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  EXPECT_THROW(AverageRotations({q, q}, {1.0}), std::invalid_argument);
  EXPECT_THROW(AverageRotations({q}, {-1.0}), std::invalid_argument);
  EXPECT_THROW(AverageRotations({q}, {0.0}), std::invalid_argument);
  EXPECT_THROW(AverageRotations({q}, {std::nan("")}), std::invalid_argument);
}

TEST(AverageRigid3d, AveragesTranslationArithmetically) {
  const Rigid3d a(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0, 0));
  const Rigid3d b(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 1, 0));
  EXPECT_THAT(AverageRigid3d({a, b}, {3, 1}),
              Rigid3dNear(Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.75, 0.25, 0)),
                          1e-12, 1e-12));
}

}  // namespace
}  // namespace rgbdcal
