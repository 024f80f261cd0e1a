#include "rgbdcal/geometry/rigid3.h"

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

class Rigid3dProperty : public ::testing::Test {
 protected:
  std::mt19937 rng_{20221};  // fixed seed: every run sees the same 1,000 transforms
};

TEST_F(Rigid3dProperty, InverseTimesSelfIsIdentity) {
  for (int i = 0; i < 1000; ++i) {
    const Rigid3d b_from_a = RandomRigid(rng_);
    EXPECT_THAT(b_from_a.Inverse() * b_from_a, Rigid3dNear(Rigid3d::Identity(), 1e-12, 1e-12));
    EXPECT_THAT(b_from_a * b_from_a.Inverse(), Rigid3dNear(Rigid3d::Identity(), 1e-12, 1e-12));
    EXPECT_TRUE((b_from_a.Inverse().ToMatrix() - b_from_a.ToMatrix().inverse()).isZero(1e-12));
  }
}

TEST_F(Rigid3dProperty, CompositionIsAssociativeAndMatchesMatrices) {
  std::normal_distribution<double> normal;
  for (int i = 0; i < 1000; ++i) {
    const Rigid3d a = RandomRigid(rng_), b = RandomRigid(rng_), c = RandomRigid(rng_);
    EXPECT_THAT((a * b) * c, Rigid3dNear(a * (b * c), 1e-12, 1e-12));
    EXPECT_TRUE(((a * b).ToMatrix() - a.ToMatrix() * b.ToMatrix()).isZero(1e-12));
    const Eigen::Vector3d x(normal(rng_), normal(rng_), normal(rng_));
    EXPECT_TRUE(((a * b) * x - a * (b * x)).isZero(1e-12));
    EXPECT_TRUE((a * x - (a.RotationMatrix() * x + a.translation)).isZero(1e-12));
  }
}

TEST_F(Rigid3dProperty, MatrixRoundTrip) {
  for (int i = 0; i < 1000; ++i) {
    const Rigid3d t = RandomRigid(rng_);
    EXPECT_THAT(Rigid3d::FromMatrix(t.ToMatrix()), Rigid3dNear(t, 1e-12, 1e-15));
    EXPECT_THAT(Rigid3d::FromMatrix(t.ToMatrix3x4()), Rigid3dNear(t, 1e-12, 1e-15));
  }
}

TEST(Rigid3d, FromMatrixRejectsNonRigid) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = 1.01;  // scaled
  EXPECT_THROW(Rigid3d::FromMatrix(m), std::invalid_argument);
  m = Eigen::Matrix4d::Identity();
  m(2, 2) = -1;  // reflection
  EXPECT_THROW(Rigid3d::FromMatrix(m), std::invalid_argument);
  m = Eigen::Matrix4d::Identity();
  m(3, 0) = 0.5;  // projective row
  EXPECT_THROW(Rigid3d::FromMatrix(m), std::invalid_argument);
  m = Eigen::Matrix4d::Identity();
  m(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Rigid3d::FromMatrix(m), std::invalid_argument);
}

TEST_F(Rigid3dProperty, QuaternionAndItsNegativeAreEqual) {
  for (int i = 0; i < 1000; ++i) {
    const Rigid3d t = RandomRigid(rng_);
    const Eigen::Quaterniond& q = t.rotation;
    const Rigid3d negated =
        Rigid3d::FromQuaternionXyzw(-q.x(), -q.y(), -q.z(), -q.w(), t.translation);
    EXPECT_THAT(negated, Rigid3dNear(t, 1e-12, 0));
    EXPECT_TRUE(negated.RotationMatrix().isApprox(t.RotationMatrix(), 1e-12));
    EXPECT_NEAR(AngularDistanceRad(q, Eigen::Quaterniond(-q.coeffs())), 0, 1e-12);
  }
}

TEST(Rigid3d, QuaternionOrdersAreExplicit) {
  // 90 deg about z: (x, y, z, w) = (0, 0, s, s) with s = sqrt(1/2).
  const double s = std::sqrt(0.5);
  const Rigid3d xyzw = Rigid3d::FromQuaternionXyzw(0, 0, s, s);
  const Rigid3d wxyz = Rigid3d::FromQuaternionWxyz(s, 0, 0, s);
  EXPECT_THAT(xyzw, Rigid3dNear(wxyz, 1e-12, 0));
  EXPECT_TRUE((xyzw * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  // Unnormalised input (as hand-edited robtargets have) is normalised.
  EXPECT_THAT(Rigid3d::FromQuaternionWxyz(2 * s, 0, 0, 2 * s), Rigid3dNear(wxyz, 1e-12, 0));
  EXPECT_THROW(Rigid3d::FromQuaternionWxyz(0, 0, 0, 0), std::invalid_argument);
  EXPECT_THROW(Rigid3d::FromQuaternionXyzw(std::nan(""), 0, 0, 1), std::invalid_argument);
  EXPECT_THROW(Rigid3d::FromQuaternionXyzw(0, 0, 0, INFINITY), std::invalid_argument);
}

Eigen::Matrix3d RotX(double deg) {
  const double c = std::cos(DegToRad(deg)), s = std::sin(DegToRad(deg));
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
Eigen::Matrix3d RotY(double deg) {
  const double c = std::cos(DegToRad(deg)), s = std::sin(DegToRad(deg));
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
Eigen::Matrix3d RotZ(double deg) {
  const double c = std::cos(DegToRad(deg)), s = std::sin(DegToRad(deg));
  Eigen::Matrix3d r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

TEST(Rigid3d, EulerChainMatchesExplicitMatrices) {
  // The paper's hand-eye result: Translation(-0.050, -0.04418, 0.078) * RotX(90.918) * RotY(1.1774)
  // * RotZ(0.4859).
  const Eigen::Vector3d t(-0.050, -0.04418, 0.078);
  const Rigid3d tcp_from_cam = Rigid3d::FromTranslationEulerXyzDeg(t, 90.918, 1.1774, 0.4859);
  EXPECT_TRUE(
      tcp_from_cam.RotationMatrix().isApprox(RotX(90.918) * RotY(1.1774) * RotZ(0.4859), 1e-12));
  EXPECT_TRUE(tcp_from_cam.translation.isApprox(t));
  // The cuboid's front_from_top = Translation(0.280, 0.187, -0.190) * RotY(180) * RotX(-90): an
  // intrinsic chain in another order, checked against explicit matrices so the convention is
  // pinned: translate first, then rotate (x_in_front = t + R * x_in_top).
  const Rigid3d front_from_top(Eigen::Matrix3d(RotY(180) * RotX(-90)),
                               Eigen::Vector3d(0.280, 0.187, -0.190));
  const Eigen::Vector3d x_in_top(0.01, 0.02, 0.03);
  EXPECT_TRUE(
      (front_from_top * x_in_top)
          .isApprox(Eigen::Vector3d(0.280, 0.187, -0.190) + RotY(180) * RotX(-90) * x_in_top,
                    1e-12));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-180, 180);
  for (int i = 0; i < 1000; ++i) {
    const double a = angle(rng), b = angle(rng), c = angle(rng);
    EXPECT_TRUE(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d::Zero(), a, b, c)
                    .RotationMatrix()
                    .isApprox(RotX(a) * RotY(b) * RotZ(c), 1e-12));
  }
}

TEST(Rigid3d, DistancesAreExactForKnownOffsets) {
  const Rigid3d a = Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(1, 2, 3), 10, 20, 30);
  const Rigid3d b = a * Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0, 0, 0), 0, 0, 0.5);
  EXPECT_NEAR(RadToDeg(RotationDistanceRad(a, b)), 0.5, 1e-10);
  EXPECT_NEAR(RotationDistanceRad(a, a), 0, 1e-15);
  const Rigid3d c(a.rotation, a.translation + Eigen::Vector3d(0.003, -0.004, 0));
  EXPECT_NEAR(TranslationDistance(a, c), 0.005, 1e-15);
  // Tiny angles stay accurate (acos would return 0 or noise here).
  const Rigid3d d = a * Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d::Zero(), 1e-7, 0, 0);
  EXPECT_NEAR(RotationDistanceRad(a, d) / DegToRad(1e-7), 1.0, 1e-6);
  EXPECT_NEAR(
      Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d::Zero(), 0, 179, 0).RotationAngleRad(),
      DegToRad(179), 1e-12);
}

}  // namespace
}  // namespace rgbdcal
