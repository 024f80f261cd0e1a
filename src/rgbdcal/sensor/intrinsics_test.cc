#include "rgbdcal/sensor/intrinsics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <vector>

namespace rgbdcal {
namespace {

Intrinsics D415Color(DistortionModel model, std::array<double, kLensCoefficients> coeffs) {
  Intrinsics intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = 921.4;
  intrinsics.fy = 919.8;
  intrinsics.cx = 638.2;
  intrinsics.cy = 361.7;
  intrinsics.model = model;
  intrinsics.coeffs = coeffs;
  return intrinsics;
}

// Coefficients of the size colour lenses have (a few per cent of radial distortion at the corners).
constexpr std::array<double, kLensCoefficients> kLensCoeffs = {0.12, -0.25, 0.0012, -0.0008, 0.09};

// A rational lens with coefficients of the size an Azure Kinect's colour calibration states (at
// 1280x720): large coefficients whose numerator and denominator nearly cancel.
constexpr std::array<double, kLensCoefficients> kRationalCoeffs = {
    0.5157, -2.6167, 0.0007, -0.0002, 1.5485, 0.3964, -2.4426, 1.4748};

// The coefficients a model is tested with.
std::array<double, kLensCoefficients> CoeffsFor(DistortionModel model) {
  return model == DistortionModel::kRationalPolynomial ? kRationalCoeffs : kLensCoeffs;
}

class RoundTrip : public ::testing::TestWithParam<DistortionModel> {};

TEST_P(RoundTrip, ProjectOfDeprojectIsIdentityOverTheFullImage) {
  const Intrinsics intrinsics = D415Color(GetParam(), CoeffsFor(GetParam()));
  double worst_px = 0;
  // Every 4th pixel of the image including all borders and corners, at several depths.
  for (int v = 0; v < intrinsics.height; v += (v + 4 < intrinsics.height ? 4 : 1)) {
    for (int u = 0; u < intrinsics.width; u += (u + 4 < intrinsics.width ? 4 : 1)) {
      for (double z : {0.3, 1.0, 4.0}) {
        const Eigen::Vector2d pixel(u, v);
        const Eigen::Vector3d point = intrinsics.Deproject(pixel, z);
        ASSERT_DOUBLE_EQ(point.z(), z);
        worst_px = std::max(worst_px, (intrinsics.Project(point) - pixel).norm());
      }
    }
  }
  EXPECT_LT(worst_px, 1e-6) << DistortionModelName(GetParam());
}

TEST_P(RoundTrip, DeprojectOfProjectIsIdentity) {
  const Intrinsics intrinsics = D415Color(GetParam(), CoeffsFor(GetParam()));
  for (double x = -0.6; x <= 0.6; x += 0.05) {
    for (double y = -0.35; y <= 0.35; y += 0.05) {
      const Eigen::Vector3d point(x, y, 1.0);
      EXPECT_LT((intrinsics.Deproject(intrinsics.Project(point), 1.0) - point).norm(), 1e-9);
    }
  }
}

TEST_P(RoundTrip, JacobianMatchesCentralDifferences) {
  const Intrinsics intrinsics = D415Color(GetParam(), CoeffsFor(GetParam()));
  constexpr double kStep = 1e-6;
  for (double x = -0.7; x <= 0.7; x += 0.1) {
    for (double y = -0.4; y <= 0.4; y += 0.1) {
      const Eigen::Vector2d point(x, y);
      Eigen::Matrix2d numeric;
      for (int axis = 0; axis < 2; ++axis) {
        const Eigen::Vector2d step = Eigen::Vector2d::Unit(axis) * kStep;
        numeric.col(axis) =
            (intrinsics.Distort(point + step) - intrinsics.Distort(point - step)) / (2 * kStep);
      }
      // Central differences: truncation ~kStep^2, rounding ~1e-16 / kStep = 1e-10, both well
      // below the bound; a wrong term in the Jacobian is off by ~1e-3 or more.
      EXPECT_LT((intrinsics.DistortJacobian(point) - numeric).cwiseAbs().maxCoeff(), 1e-8)
          << x << " " << y;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, RoundTrip,
                         ::testing::Values(DistortionModel::kNone, DistortionModel::kBrownConrady,
                                           DistortionModel::kModifiedBrownConrady,
                                           DistortionModel::kInverseBrownConrady,
                                           DistortionModel::kRationalPolynomial),
                         [](const auto& info) {
                           return std::string(DistortionModelName(info.param));
                         });

TEST(Intrinsics, PinholeMatchesThePaperEquations) {
  // Paper eq. 5-7: x = (u - cx) / fx * z, y = (v - cy) / fy * z.
  const Intrinsics intrinsics = D415Color(DistortionModel::kBrownConrady, {0, 0, 0, 0, 0});
  EXPECT_FALSE(intrinsics.HasDistortion());
  const Eigen::Vector3d point = intrinsics.Deproject({1000, 100}, 1.5);
  EXPECT_DOUBLE_EQ(point.x(), (1000 - 638.2) / 921.4 * 1.5);
  EXPECT_DOUBLE_EQ(point.y(), (100 - 361.7) / 919.8 * 1.5);
  EXPECT_TRUE(intrinsics.Project({0, 0, 2}).isApprox(Eigen::Vector2d(638.2, 361.7)));
  EXPECT_TRUE(intrinsics.Project({0, 0, -1}).hasNaN());
}

TEST(Intrinsics, ModelsDifferOnlyInTheTangentialTerm) {
  // Hand-computed at x = 0.3, y = -0.2 with k1 = 0.1, p1 = 0.01 and the rest zero:
  // r2 = 0.13, f = 1.013. Brown: x_d = 0.3039 + 2*0.01*0.3*(-0.2) = 0.3027,
  // y_d = -0.2026 + 0.01*(0.13 + 0.08) = -0.2005. Modified: xs = 0.3039, ys = -0.2026,
  // x_d = 0.3039 + 2*0.01*0.3039*(-0.2026) = 0.302668..., y_d = -0.2026 + 0.01*(0.13 + 2*0.2026^2).
  const std::array<double, kLensCoefficients> coeffs = {0.1, 0, 0.01, 0, 0};
  const Eigen::Vector2d brown =
      D415Color(DistortionModel::kBrownConrady, coeffs).Distort({0.3, -0.2});
  EXPECT_NEAR(brown.x(), 0.3027, 1e-12);
  EXPECT_NEAR(brown.y(), -0.2005, 1e-12);
  const Eigen::Vector2d modified =
      D415Color(DistortionModel::kInverseBrownConrady, coeffs).Distort({0.3, -0.2});
  EXPECT_NEAR(modified.x(), 0.3039 + 2 * 0.01 * 0.3039 * -0.2026, 1e-12);
  EXPECT_NEAR(modified.y(), -0.2026 + 0.01 * (0.13 + 2 * 0.2026 * 0.2026), 1e-12);
  EXPECT_EQ(D415Color(DistortionModel::kNone, coeffs).Distort({0.3, -0.2}),
            Eigen::Vector2d(0.3, -0.2));
}

// OpenCV's projectPoints with eight coefficients is its rational model (CALIB_RATIONAL_MODEL),
// and with five its plumb_bob: ours must put every point where OpenCV does.
TEST(Intrinsics, RationalAndBrownConradyProjectAsOpenCv) {
  for (const DistortionModel model :
       {DistortionModel::kBrownConrady, DistortionModel::kRationalPolynomial}) {
    const Intrinsics intrinsics = D415Color(model, CoeffsFor(model));
    const cv::Matx33d camera(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0,
                             1);
    const int count = model == DistortionModel::kRationalPolynomial ? 8 : 5;
    const std::vector<double> coeffs(intrinsics.coeffs.begin(), intrinsics.coeffs.begin() + count);
    std::vector<cv::Point3d> points;
    for (double x = -0.7; x <= 0.7; x += 0.05) {
      for (double y = -0.4; y <= 0.4; y += 0.05) points.emplace_back(x * 1.5, y * 1.5, 1.5);
    }
    std::vector<cv::Point2d> pixels;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera, coeffs, pixels);
    double worst_px = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d ours =
          intrinsics.Project(Eigen::Vector3d(points[i].x, points[i].y, points[i].z));
      worst_px = std::max(worst_px, (ours - Eigen::Vector2d(pixels[i].x, pixels[i].y)).norm());
    }
    EXPECT_LT(worst_px, 1e-9) << DistortionModelName(model);
  }
}

// With k4..k6 zero the rational model is Brown-Conrady (ROS's plumb_bob), to the last bit.
TEST(Intrinsics, RationalWithoutADenominatorIsBrownConrady) {
  const Intrinsics brown = D415Color(DistortionModel::kBrownConrady, kLensCoeffs);
  const Intrinsics rational = D415Color(DistortionModel::kRationalPolynomial, kLensCoeffs);
  for (double x = -0.7; x <= 0.7; x += 0.1) {
    for (double y = -0.4; y <= 0.4; y += 0.1) {
      EXPECT_EQ(rational.Distort({x, y}), brown.Distort({x, y}));
      EXPECT_EQ(rational.DistortJacobian({x, y}), brown.DistortJacobian({x, y}));
    }
  }
  // The denominator acts: k4 = 0.1 divides the radial factor by 1 + 0.1 r2 (hand-computed at
  // x = 0.3, y = -0.2 with k1 = 0.1 only: r2 = 0.13, f = 1.013 / 1.013 = 1).
  const Intrinsics divided =
      D415Color(DistortionModel::kRationalPolynomial, {0.1, 0, 0, 0, 0, 0.1, 0, 0});
  EXPECT_NEAR((divided.Distort({0.3, -0.2}) - Eigen::Vector2d(0.3, -0.2)).norm(), 0, 1e-15);
}

TEST(Intrinsics, RationalLensMustBeInvertibleAndOnlyRationalHasK4ToK6) {
  std::string why;
  EXPECT_TRUE(D415Color(DistortionModel::kRationalPolynomial, kRationalCoeffs).IsValid(&why))
      << why;
  // k4..k6 with another model: refused, whichever of the three.
  for (int i = 5; i < kLensCoefficients; ++i) {
    std::array<double, kLensCoefficients> coeffs = kLensCoeffs;
    coeffs[i] = 0.01;
    for (DistortionModel model : {DistortionModel::kNone, DistortionModel::kBrownConrady,
                                  DistortionModel::kInverseBrownConrady}) {
      EXPECT_FALSE(D415Color(model, coeffs).IsValid(&why)) << i;
      EXPECT_NE(why.find("k4, k5 and k6 belong to the rational_polynomial lens model only"),
                std::string::npos)
          << why;
    }
    EXPECT_TRUE(D415Color(DistortionModel::kRationalPolynomial, coeffs).IsValid());
  }
  // k4 = 9: x / (1 + 9 r2) never grows past 1/6 (at r = 1/3), so the image's corners (r about
  // 0.8) have no ray: refused.
  EXPECT_FALSE(
      D415Color(DistortionModel::kRationalPolynomial, {0, 0, 0, 0, 0, 9, 0, 0}).IsValid(&why));
  EXPECT_EQ(why, "the rational_polynomial lens is not invertible over the image");
  // k4 = -3: a pincushion so strong that Newton's method from the distorted point (r about 0.8 at
  // the corners) starts beyond the pole (r2 = 1/3) and finds a root on its far side; the lens is
  // still invertible (x / (1 - 3 r2) grows to the pole), and Deproject finds the ray on its
  // first branch.
  const Intrinsics pincushion =
      D415Color(DistortionModel::kRationalPolynomial, {0, 0, 0, 0, 0, -3, 0, 0});
  EXPECT_TRUE(pincushion.IsValid(&why)) << why;
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(1279, 719)}) {
    const Eigen::Vector3d ray = pincushion.Deproject(corner, 1.0);
    EXPECT_LT(ray.head<2>().squaredNorm(), 1.0 / 3);
    EXPECT_LT((pincushion.Project(ray) - corner).norm(), 1e-9);
  }
  // A mistyped sign on that lens's k5 folds the image over.
  std::array<double, kLensCoefficients> mistyped = kRationalCoeffs;
  mistyped[6] = -mistyped[6];
  EXPECT_FALSE(D415Color(DistortionModel::kRationalPolynomial, mistyped).IsValid(&why));
}

TEST(Intrinsics, ModelNamesRoundTripInBothSpellings) {
  for (DistortionModel model :
       {DistortionModel::kNone, DistortionModel::kBrownConrady,
        DistortionModel::kModifiedBrownConrady, DistortionModel::kInverseBrownConrady}) {
    EXPECT_EQ(ParseDistortionModel(DistortionModelName(model)), model);
    EXPECT_EQ(ParseDistortionModel(RealSenseDistortionName(model)), model);
  }
  EXPECT_EQ(RealSenseDistortionName(DistortionModel::kInverseBrownConrady),
            "Inverse Brown Conrady");
  EXPECT_FALSE(ParseDistortionModel("Kannala Brandt4").has_value());
  // The rational model is ours and ROS's, not the SDK's: it has no SDK spelling, and an empty
  // name is no model.
  EXPECT_EQ(DistortionModelName(DistortionModel::kRationalPolynomial), "rational_polynomial");
  EXPECT_EQ(ParseDistortionModel("rational_polynomial"), DistortionModel::kRationalPolynomial);
  EXPECT_EQ(RealSenseDistortionName(DistortionModel::kRationalPolynomial), "");
  EXPECT_FALSE(ParseDistortionModel("").has_value());
}

TEST(Intrinsics, ValidityNamesTheProblem) {
  Intrinsics intrinsics = D415Color(DistortionModel::kNone, {});
  EXPECT_TRUE(intrinsics.IsValid());
  std::string why;
  intrinsics.fx = -1;
  EXPECT_FALSE(intrinsics.IsValid(&why));
  EXPECT_NE(why.find("focal"), std::string::npos);
  intrinsics = D415Color(DistortionModel::kNone, {});
  intrinsics.width = 0;
  EXPECT_FALSE(intrinsics.IsValid(&why));
  intrinsics = D415Color(DistortionModel::kBrownConrady, {0, std::nan(""), 0, 0, 0});
  EXPECT_FALSE(intrinsics.IsValid(&why));
  EXPECT_TRUE(D415Color(DistortionModel::kNone, {}).Contains({-0.5, 719.4}));
  EXPECT_FALSE(D415Color(DistortionModel::kNone, {}).Contains({1279.5, 0}));
}

// The lens difference is where the two models put a ray, in pixels, at its largest: for a
// radial k1 alone against none, at the image's corner (farthest from the principal point),
// fx * k1 * r^3 along the radius to first order.
TEST(Intrinsics, LensModelDifferenceIsTheLargestMoveOfARay) {
  const Intrinsics pinhole = D415Color(DistortionModel::kBrownConrady, {});
  EXPECT_EQ(LensModelDifferencePx(pinhole, pinhole), 0);
  const Intrinsics lens = D415Color(DistortionModel::kBrownConrady, {0.002, 0, 0, 0, 0});
  const double x = 638.2 / 921.4, y = 361.7 / 919.8;  // the corner (0, 0), normalised
  const double r = std::hypot(x, y);
  const double expected = 921.4 * 0.002 * r * r * r;
  EXPECT_NEAR(LensModelDifferencePx(pinhole, lens), expected, 0.02 * expected);
  EXPECT_NEAR(LensModelDifferencePx(lens, pinhole), expected, 0.02 * expected);
  EXPECT_LT(LensModelDifferencePx(lens, lens), 1e-9);
}

TEST(Intrinsics, MaterialPinholeDifferencesNameWhatMatters) {
  const Intrinsics reference = D415Color(DistortionModel::kNone, {});
  Intrinsics other = reference;
  EXPECT_EQ(MaterialPinholeDifferences(reference, other), "");
  other.fx += 0.5;  // 0.05 %: below 0.1 % of the focal length
  other.cy -= 0.4;  // below 0.5 px
  EXPECT_EQ(MaterialPinholeDifferences(reference, other), "");
  other.fx = reference.fx + 2;
  other.cx = reference.cx - 1;
  EXPECT_EQ(MaterialPinholeDifferences(reference, other), "fx by +2 px, cx by -1 px");
  // Within 4 standard deviations is not a difference, however large.
  EXPECT_EQ(MaterialPinholeDifferences(reference, other, Eigen::Vector4d(1, 1, 0.2, 0.2)),
            "cx by -1 px (5 sigma)");
}

TEST(Intrinsics, MaterialIntrinsicsDifferencesAddTheLens) {
  const Intrinsics recorded = D415Color(DistortionModel::kInverseBrownConrady, {});
  Intrinsics estimated = recorded;
  estimated.coeffs = {0.01, 0, 0, 0, 0};  // 4.6 px at the image's corners (r 0.8 there)
  const Eigen::Vector4d no_sigma = Eigen::Vector4d::Zero();
  EXPECT_EQ(MaterialIntrinsicsDifferences(estimated, recorded, no_sigma, {}),
            "the lens by up to 4.61 px");
  // Measurably: k1 beyond 4 of its deviations; not: within them.
  EXPECT_EQ(MaterialIntrinsicsDifferences(estimated, recorded, no_sigma, {0.001, 0, 0, 0, 0}),
            "the lens by up to 4.61 px");
  EXPECT_EQ(MaterialIntrinsicsDifferences(estimated, recorded, no_sigma, {0.004, 0, 0, 0, 0}), "");
  // Immaterially: within 2 px everywhere (1.4 px at the corners).
  estimated.coeffs = {0.003, 0, 0, 0, 0};
  EXPECT_EQ(MaterialIntrinsicsDifferences(estimated, recorded, no_sigma, {}), "");
  estimated.fx += 3;
  EXPECT_EQ(MaterialIntrinsicsDifferences(estimated, recorded, no_sigma, {}), "fx by -3 px");
}

}  // namespace
}  // namespace rgbdcal
