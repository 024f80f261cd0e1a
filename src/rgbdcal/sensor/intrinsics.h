// Camera intrinsics and lens models, with the semantics of the RealSense SDK (rs2_intrinsics,
// rs2_project_point_to_pixel, rs2_deproject_pixel_to_point; docs: realsense.md A.8 and B).
//
// Pixel convention: the centre of pixel (u, v) is at (u, v); the pixel covers [u-0.5, u+0.5].
// u grows to the right (columns), v downwards (rows). Camera frame: x right, y down, z forward.
//
// Models (coefficients k1, k2, p1, p2, k3, k4, k5, k6 in coeffs[0..7], the order of RealSense,
// OpenCV and ROS; k4..k6 belong to kRationalPolynomial alone and are zero for every other model);
// with x = X/Z, y = Y/Z, r2 = x^2 + y^2 and f = 1 + k1 r2 + k2 r2^2 + k3 r2^3:
//  - kNone: pinhole, u = fx x + cx.
//  - kBrownConrady: x_d = x f + 2 p1 x y + p2 (r2 + 2 x^2), y_d = y f + 2 p2 x y + p1 (r2 + 2 y^2).
//    OpenCV's and ROS's plumb_bob. D400 depth and infrared streams use it with all-zero
//    coefficients (they are rectified).
//  - kModifiedBrownConrady and kInverseBrownConrady: the tangential terms act on the radially
//    scaled (x f, y f), with r2 still from the undistorted point. D400 colour uses
//    kInverseBrownConrady.
//  - kRationalPolynomial: kBrownConrady with f = (1 + k1 r2 + k2 r2^2 + k3 r2^3) /
//    (1 + k4 r2 + k5 r2^2 + k6 r2^3): OpenCV's CALIB_RATIONAL_MODEL and ROS's
//    rational_polynomial, what Azure Kinect and Orbbec Femto drivers publish. The RealSense SDK
//    has no such model.
// Project applies the model forward; Deproject inverts it. The SDK inverts with 10 fixed-point
// iterations; we iterate Newton's method to convergence, so Project(Deproject(p)) == p to ~1e-9 px
// (the SDK's answer differs from ours by far less than a pixel for the small coefficients cameras
// use).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace rgbdcal {

enum class DistortionModel {
  kNone,
  kBrownConrady,
  kModifiedBrownConrady,
  kInverseBrownConrady,
  kRationalPolynomial,
};

// Our spelling in JSON and on the command line: none, brown_conrady, modified_brown_conrady,
// inverse_brown_conrady, rational_polynomial.
std::string_view DistortionModelName(DistortionModel model);
// The RealSense SDK's spelling in camera_info (rs2_distortion_to_string): "None", "Brown Conrady",
// "Modified Brown Conrady", "Inverse Brown Conrady"; "" for kRationalPolynomial (not an SDK
// model).
std::string_view RealSenseDistortionName(DistortionModel model);
// How many coefficients a model's calibration files state: 8 for kRationalPolynomial (k1, k2, p1,
// p2, k3, k4, k5, k6), 5 for the others (k1, k2, p1, p2, k3).
constexpr int LensCoefficientCount(DistortionModel model) {
  return model == DistortionModel::kRationalPolynomial ? 8 : 5;
}
// Accepts either spelling; nullopt for anything else.
std::optional<DistortionModel> ParseDistortionModel(std::string_view name);

// The number of lens coefficients Intrinsics holds (k1, k2, p1, p2, k3, k4, k5, k6).
inline constexpr int kLensCoefficients = 8;

// The lens model on normalised image coordinates (x = X/Z, y = Y/Z) with the coefficients k1, k2,
// p1, p2, k3, k4, k5, k6 in `coeffs` (kLensCoefficients values; only kRationalPolynomial reads the
// last three), for any scalar type (Ceres' Jets too, so that the coefficients can be estimated).
// Intrinsics::Distort is this with its own model and coefficients.
template <typename T>
Eigen::Matrix<T, 2, 1> DistortNormalized(DistortionModel model, const T* coeffs, const T& x,
                                         const T& y) {
  if (model == DistortionModel::kNone) return {x, y};
  const T &k1 = coeffs[0], &k2 = coeffs[1], &p1 = coeffs[2], &p2 = coeffs[3], &k3 = coeffs[4];
  const T r2 = x * x + y * y;
  T f = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  if (model == DistortionModel::kRationalPolynomial) {
    f /= T(1) + r2 * (coeffs[5] + r2 * (coeffs[6] + r2 * coeffs[7]));
  }
  if (model == DistortionModel::kBrownConrady || model == DistortionModel::kRationalPolynomial) {
    return {x * f + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x),
            y * f + T(2) * p2 * x * y + p1 * (r2 + T(2) * y * y)};
  }
  // Modified / inverse Brown-Conrady: tangential terms on the radially scaled point.
  const T xs = x * f, ys = y * f;
  return {xs + T(2) * p1 * xs * ys + p2 * (r2 + T(2) * xs * xs),
          ys + T(2) * p2 * xs * ys + p1 * (r2 + T(2) * ys * ys)};
}

struct Intrinsics {
  int width = 0;   // pixels
  int height = 0;  // pixels
  double fx = 0;   // focal lengths, pixels
  double fy = 0;
  double cx = 0;  // principal point, pixels (RealSense ppx, ppy)
  double cy = 0;
  DistortionModel model = DistortionModel::kNone;
  std::array<double, kLensCoefficients> coeffs{};  // k1, k2, p1, p2, k3, k4, k5, k6

  // True if the values describe a usable camera; otherwise false and, if `why` is given, the
  // reason. Besides sizes and finite values: k4..k6 must be zero unless the model is
  // kRationalPolynomial, and a rational lens must be invertible over the image (its denominator
  // positive and Deproject finding every border pixel's ray), since its coefficients are large
  // and cancel, and a mistyped one folds the image over.
  bool IsValid(std::string* why = nullptr) const;
  // True unless the model is kNone or every coefficient is zero.
  bool HasDistortion() const;

  // Pixel of a point in the camera frame (metres). Precondition: z > 0; otherwise the result is
  // NaN.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const;
  // Point in the camera frame at depth `z_m` (along the optical axis, as RealSense Z16) seen at
  // `pixel`.
  Eigen::Vector3d Deproject(const Eigen::Vector2d& pixel, double z_m) const;

  // The lens model on normalised image coordinates (x = X/Z, y = Y/Z).
  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted) const;
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;
  // d Distort / d undistorted (analytic; the identity without distortion).
  Eigen::Matrix2d DistortJacobian(const Eigen::Vector2d& undistorted) const;

  // Whether `pixel` lies on the image, i.e. in [-0.5, width-0.5) x [-0.5, height-0.5).
  bool Contains(const Eigen::Vector2d& pixel) const;

  bool operator==(const Intrinsics& other) const;
  bool operator!=(const Intrinsics& other) const { return !(*this == other); }
};

// The largest distance, in `reference`'s pixels, between where `reference`'s lens model and
// `other`'s put the same ray, over the image's border and a grid inside it (the pinhole parts
// taken as `reference`'s: only the lens models are compared). Zero for equal models.
double LensModelDifferencePx(const Intrinsics& reference, const Intrinsics& other);

// Where `other`'s pinhole part differs from `reference`'s by more than matters: beyond 0.1 % of
// the focal length for fx, fy and 0.5 px for cx, cy (each ~0.5 mm at 1 m), and beyond 4 of
// `reference`'s standard deviations `sigma_px` (fx, fy, cx, cy; zero: not known). As text, e.g.
// "fx by -5.44 px (78 sigma), cx by -2.55 px (74 sigma)"; "" when nothing does.
std::string MaterialPinholeDifferences(const Intrinsics& reference, const Intrinsics& other,
                                       const Eigen::Vector4d& sigma_px = Eigen::Vector4d::Zero());

// LensModelDifferencePx when it matters and is measurable: the models put some ray more than
// 2 px apart (at the image's corners, where a lens shows most: a D415-sized lens, ~1 px there,
// changes no pose method's error by a measurable amount, scripts/lens-study.sh) and, where
// `reference`'s coefficients have standard deviations `coeff_sigma` (k1, k2, p1, p2, k3; zero: not
// known or held), some coefficient differs by more than 4 of them. Zero otherwise.
double MaterialLensDifferencePx(const Intrinsics& reference, const Intrinsics& other,
                                const std::array<double, 5>& coeff_sigma);

// MaterialPinholeDifferences, and the lens (MaterialLensDifferencePx) as "the lens by up to
// 2.31 px".
std::string MaterialIntrinsicsDifferences(const Intrinsics& reference, const Intrinsics& other,
                                          const Eigen::Vector4d& sigma_px,
                                          const std::array<double, 5>& coeff_sigma);

}  // namespace rgbdcal
