#include "rgbdcal/sensor/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace rgbdcal {

std::string_view DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kBrownConrady:
      return "brown_conrady";
    case DistortionModel::kModifiedBrownConrady:
      return "modified_brown_conrady";
    case DistortionModel::kInverseBrownConrady:
      return "inverse_brown_conrady";
    case DistortionModel::kRationalPolynomial:
      return "rational_polynomial";
  }
  return "none";
}

std::string_view RealSenseDistortionName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "None";
    case DistortionModel::kBrownConrady:
      return "Brown Conrady";
    case DistortionModel::kModifiedBrownConrady:
      return "Modified Brown Conrady";
    case DistortionModel::kInverseBrownConrady:
      return "Inverse Brown Conrady";
    case DistortionModel::kRationalPolynomial:
      return "";
  }
  return "None";
}

std::optional<DistortionModel> ParseDistortionModel(std::string_view name) {
  for (DistortionModel model :
       {DistortionModel::kNone, DistortionModel::kBrownConrady,
        DistortionModel::kModifiedBrownConrady, DistortionModel::kInverseBrownConrady,
        DistortionModel::kRationalPolynomial}) {
    const std::string_view sdk_name = RealSenseDistortionName(model);
    if (name == DistortionModelName(model) || (!sdk_name.empty() && name == sdk_name)) {
      return model;
    }
  }
  return std::nullopt;
}

namespace {

// The radial factor f(r2) of `model` (Brown-Conrady's polynomial, or the rational model's ratio)
// and, in `denominator`, the rational model's denominator (1 for the others).
double RadialFactor(DistortionModel model, const std::array<double, kLensCoefficients>& c,
                    double r2, double* denominator) {
  *denominator = model == DistortionModel::kRationalPolynomial
                     ? 1 + r2 * (c[5] + r2 * (c[6] + r2 * c[7]))
                     : 1.0;
  return (1 + r2 * (c[0] + r2 * (c[1] + r2 * c[4]))) / *denominator;
}

}  // namespace

bool Intrinsics::IsValid(std::string* why) const {
  auto fail = [&](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  if (width <= 0 || height <= 0) return fail("image size must be positive");
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0 || fy <= 0) {
    return fail("focal lengths must be positive and finite");
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) return fail("principal point must be finite");
  for (double c : coeffs) {
    if (!std::isfinite(c)) return fail("distortion coefficients must be finite");
  }
  if (model != DistortionModel::kRationalPolynomial &&
      (coeffs[5] != 0 || coeffs[6] != 0 || coeffs[7] != 0)) {
    return fail("k4, k5 and k6 belong to the rational_polynomial lens model only");
  }
  if (model == DistortionModel::kRationalPolynomial && HasDistortion()) {
    // Walk the image's border (where a lens bends most): every pixel there must deproject to a
    // ray that projects back onto it, with the denominator positive along the way.
    constexpr int kSteps = 32;
    for (int i = 0; i <= kSteps; ++i) {
      const double s = static_cast<double>(i) / kSteps;
      const double w = width - 1, h = height - 1;
      for (const Eigen::Vector2d& pixel : {Eigen::Vector2d(s * w, 0), Eigen::Vector2d(s * w, h),
                                           Eigen::Vector2d(0, s * h), Eigen::Vector2d(w, s * h)}) {
        const Eigen::Vector2d ray =
            Undistort(Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy));
        double denominator = 1;
        RadialFactor(model, coeffs, ray.squaredNorm(), &denominator);
        const Eigen::Vector2d back = Distort(ray);
        const Eigen::Vector2d there(back.x() * fx + cx, back.y() * fy + cy);
        if (!(denominator > 0) || !((there - pixel).norm() < 1e-6)) {
          return fail("the rational_polynomial lens is not invertible over the image");
        }
      }
    }
  }
  return true;
}

bool Intrinsics::HasDistortion() const {
  if (model == DistortionModel::kNone) return false;
  for (double c : coeffs) {
    if (c != 0) return true;
  }
  return false;
}

namespace {

// The distortion of `undistorted` and, when `jacobian` is given, its derivative with respect to
// the undistorted point (analytic, so Newton's method below needs one evaluation per step).
Eigen::Vector2d DistortWithJacobian(DistortionModel model,
                                    const std::array<double, kLensCoefficients>& coeffs,
                                    const Eigen::Vector2d& undistorted, Eigen::Matrix2d* jacobian) {
  const double k1 = coeffs[0], k2 = coeffs[1], p1 = coeffs[2], p2 = coeffs[3], k3 = coeffs[4];
  const double x = undistorted.x(), y = undistorted.y();
  const double r2 = x * x + y * y;
  double f = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  // Derivatives of the radial factor f(r2) along x and y (dr2/dx = 2x).
  double df_dr2 = k1 + r2 * (2 * k2 + 3 * k3 * r2);
  if (model == DistortionModel::kRationalPolynomial) {
    // f = n / d: f' = (n' - f d') / d.
    const double k4 = coeffs[5], k5 = coeffs[6], k6 = coeffs[7];
    const double d = 1 + r2 * (k4 + r2 * (k5 + r2 * k6));
    f /= d;
    df_dr2 = (df_dr2 - f * (k4 + r2 * (2 * k5 + 3 * k6 * r2))) / d;
  }
  const double df_dx = 2 * x * df_dr2, df_dy = 2 * y * df_dr2;
  if (model == DistortionModel::kBrownConrady || model == DistortionModel::kRationalPolynomial) {
    if (jacobian) {
      *jacobian << f + x * df_dx + 2 * p1 * y + 6 * p2 * x, x * df_dy + 2 * p1 * x + 2 * p2 * y,
          y * df_dx + 2 * p2 * y + 2 * p1 * x, f + y * df_dy + 2 * p2 * x + 6 * p1 * y;
    }
    return DistortNormalized(model, coeffs.data(), x, y);
  }
  // Modified / inverse Brown-Conrady: tangential terms on the radially scaled point (xs, ys),
  // with r2 still that of the unscaled point.
  const double xs = x * f, ys = y * f;
  if (jacobian) {
    const double dxs_dx = f + x * df_dx, dxs_dy = x * df_dy;
    const double dys_dx = y * df_dx, dys_dy = f + y * df_dy;
    const double dxsys_dx = dxs_dx * ys + xs * dys_dx, dxsys_dy = dxs_dy * ys + xs * dys_dy;
    *jacobian << dxs_dx + 2 * p1 * dxsys_dx + p2 * (2 * x + 4 * xs * dxs_dx),
        dxs_dy + 2 * p1 * dxsys_dy + p2 * (2 * y + 4 * xs * dxs_dy),
        dys_dx + 2 * p2 * dxsys_dx + p1 * (2 * x + 4 * ys * dys_dx),
        dys_dy + 2 * p2 * dxsys_dy + p1 * (2 * y + 4 * ys * dys_dy);
  }
  return DistortNormalized(model, coeffs.data(), x, y);
}

}  // namespace

Eigen::Vector2d Intrinsics::Distort(const Eigen::Vector2d& undistorted) const {
  if (!HasDistortion()) return undistorted;
  return DistortWithJacobian(model, coeffs, undistorted, nullptr);
}

Eigen::Matrix2d Intrinsics::DistortJacobian(const Eigen::Vector2d& undistorted) const {
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Identity();
  if (HasDistortion()) DistortWithJacobian(model, coeffs, undistorted, &jacobian);
  return jacobian;
}

namespace {

// Newton's method on Distort(x) = distorted with the analytic Jacobian (a closed-form 2x2 solve)
// from `x`; true if it converged.
bool NewtonUndistort(DistortionModel model, const std::array<double, kLensCoefficients>& coeffs,
                     const Eigen::Vector2d& distorted, Eigen::Vector2d* x) {
  Eigen::Matrix2d jacobian;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::Vector2d residual = DistortWithJacobian(model, coeffs, *x, &jacobian) - distorted;
    if (residual.lpNorm<Eigen::Infinity>() < 1e-15) return true;
    const double det = jacobian(0, 0) * jacobian(1, 1) - jacobian(0, 1) * jacobian(1, 0);
    const Eigen::Vector2d update(
        (jacobian(1, 1) * residual.x() - jacobian(0, 1) * residual.y()) / det,
        (jacobian(0, 0) * residual.y() - jacobian(1, 0) * residual.x()) / det);
    if (!update.allFinite()) return false;
    *x -= update;
  }
  return (DistortWithJacobian(model, coeffs, *x, nullptr) - distorted).lpNorm<Eigen::Infinity>() <
         1e-12;
}

}  // namespace

Eigen::Vector2d Intrinsics::Undistort(const Eigen::Vector2d& distorted) const {
  if (!HasDistortion()) return distorted;
  // Newton's method starts at the distorted point, which is the exact answer for zero distortion
  // and close for the lenses cameras have.
  Eigen::Vector2d x = distorted;
  double denominator = 1;
  if (NewtonUndistort(model, coeffs, distorted, &x) &&
      RadialFactor(model, coeffs, x.squaredNorm(), &denominator) > 0 && denominator > 0) {
    return x;
  }
  // A strong lens (a rational one's pincushion) can send it past the radius where the lens folds
  // over, to a root on the far side or none. Start again from the radial part's inverse on the
  // lens's first branch: r f(r^2) grows from 0 until the fold; bisect r f(r^2) = |distorted|
  // there.
  const double target = distorted.norm();
  constexpr double kStep = 5e-3, kLargestRadius = 10;
  double low = 0, high = 0, g_low = 0;
  for (int step = 1; step * kStep <= kLargestRadius; ++step) {
    const double r = step * kStep;
    const double g = r * RadialFactor(model, coeffs, r * r, &denominator);
    if (!(denominator > 0) || !(g > g_low)) break;  // the fold or the pole: no ray beyond
    if (g >= target) {
      high = r;
      break;
    }
    low = r;
    g_low = g;
  }
  if (high == 0) return x;  // |distorted| is beyond the fold: no ray lands there
  for (int i = 0; i < 60; ++i) {
    const double middle = 0.5 * (low + high);
    (middle * RadialFactor(model, coeffs, middle * middle, &denominator) < target ? low : high) =
        middle;
  }
  x = distorted * (0.5 * (low + high) / target);
  NewtonUndistort(model, coeffs, distorted, &x);
  return x;
}

Eigen::Vector2d Intrinsics::Project(const Eigen::Vector3d& point_in_cam) const {
  if (!(point_in_cam.z() > 0)) {
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  const Eigen::Vector2d normalized = Distort(
      Eigen::Vector2d(point_in_cam.x() / point_in_cam.z(), point_in_cam.y() / point_in_cam.z()));
  return {normalized.x() * fx + cx, normalized.y() * fy + cy};
}

Eigen::Vector3d Intrinsics::Deproject(const Eigen::Vector2d& pixel, double z_m) const {
  const Eigen::Vector2d normalized =
      Undistort(Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy));
  return {normalized.x() * z_m, normalized.y() * z_m, z_m};
}

bool Intrinsics::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < height - 0.5;
}

bool Intrinsics::operator==(const Intrinsics& other) const {
  return width == other.width && height == other.height && fx == other.fx && fy == other.fy &&
         cx == other.cx && cy == other.cy && model == other.model && coeffs == other.coeffs;
}

double LensModelDifferencePx(const Intrinsics& reference, const Intrinsics& other) {
  if (!reference.HasDistortion() && !other.HasDistortion()) return 0;
  double largest = 0;
  constexpr int kSteps = 16;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const Eigen::Vector2d pixel((reference.width - 1) * i / double(kSteps),
                                  (reference.height - 1) * j / double(kSteps));
      const Eigen::Vector2d ray = reference.Deproject(pixel, 1.0).head<2>();
      const Eigen::Vector2d moved = other.Distort(ray);
      const Eigen::Vector2d there(moved.x() * reference.fx + reference.cx,
                                  moved.y() * reference.fy + reference.cy);
      largest = std::max(largest, (there - pixel).norm());
    }
  }
  return largest;
}

std::string MaterialPinholeDifferences(const Intrinsics& reference, const Intrinsics& other,
                                       const Eigen::Vector4d& sigma_px) {
  const double difference[4] = {other.fx - reference.fx, other.fy - reference.fy,
                                other.cx - reference.cx, other.cy - reference.cy};
  const double material[4] = {1e-3 * reference.fx, 1e-3 * reference.fy, 0.5, 0.5};
  const char* names[4] = {"fx", "fy", "cx", "cy"};
  std::ostringstream text;
  text.precision(3);
  for (int i = 0; i < 4; ++i) {
    const double sigma = std::isfinite(sigma_px[i]) && sigma_px[i] > 0 ? sigma_px[i] : 0;
    if (!(std::abs(difference[i]) > std::max(4 * sigma, material[i]))) continue;
    text << (text.tellp() > 0 ? ", " : "") << names[i] << " by " << std::showpos << difference[i]
         << std::noshowpos << " px";
    if (sigma > 0) text << " (" << std::abs(difference[i]) / sigma << " sigma)";
  }
  return text.str();
}

double MaterialLensDifferencePx(const Intrinsics& reference, const Intrinsics& other,
                                const std::array<double, 5>& coeff_sigma) {
  // Without any deviation known, only the size of the difference counts.
  bool measurable = std::all_of(coeff_sigma.begin(), coeff_sigma.end(),
                                [](double sigma) { return !(sigma > 0); });
  for (int i = 0; i < 5; ++i) {
    measurable |=
        coeff_sigma[i] > 0 && std::abs(other.coeffs[i] - reference.coeffs[i]) > 4 * coeff_sigma[i];
  }
  const double lens_px = LensModelDifferencePx(reference, other);
  return measurable && lens_px > 2 ? lens_px : 0;
}

std::string MaterialIntrinsicsDifferences(const Intrinsics& reference, const Intrinsics& other,
                                          const Eigen::Vector4d& sigma_px,
                                          const std::array<double, 5>& coeff_sigma) {
  std::string differences = MaterialPinholeDifferences(reference, other, sigma_px);
  const double lens_px = MaterialLensDifferencePx(reference, other, coeff_sigma);
  if (lens_px > 0) {
    std::ostringstream lens;
    lens.precision(2);
    lens << std::fixed << (differences.empty() ? "" : ", ") << "the lens by up to " << lens_px
         << " px";
    differences += lens.str();
  }
  return differences;
}

}  // namespace rgbdcal
