// Camera intrinsics and lens models, with the semantics of the RealSense SDK (rs2_intrinsics,
// rs2_project_point_to_pixel, rs2_deproject_pixel_to_point; docs: realsense.md A.8 and B).
//
// Pixel convention: the centre of pixel (u, v) is at (u, v); the pixel covers [u-0.5, u+0.5].
// u grows to the right (columns), v downwards (rows). Camera frame: x right, y down, z forward.
//
// Models (coefficients k1, k2, p1, p2, k3 as RealSense stores them, coeffs[0..4]); with x = X/Z,
// y = Y/Z, r2 = x^2 + y^2 and f = 1 + k1 r2 + k2 r2^2 + k3 r2^3:
//  - kNone: pinhole, u = fx x + cx.
//  - kBrownConrady: x_d = x f + 2 p1 x y + p2 (r2 + 2 x^2), y_d = y f + 2 p2 x y + p1 (r2 + 2 y^2).
//    D400 depth and infrared streams use it with all-zero coefficients (they are rectified).
//  - kModifiedBrownConrady and kInverseBrownConrady: the tangential terms act on the radially
//  scaled
//    (x f, y f), with r2 still from the undistorted point. D400 colour uses kInverseBrownConrady.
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
};

// Our spelling in JSON and on the command line: none, brown_conrady, modified_brown_conrady,
// inverse_brown_conrady.
std::string_view DistortionModelName(DistortionModel model);
// The RealSense SDK's spelling in camera_info (rs2_distortion_to_string): "None", "Brown Conrady",
// "Modified Brown Conrady", "Inverse Brown Conrady".
std::string_view RealSenseDistortionName(DistortionModel model);
// Accepts either spelling; nullopt for anything else.
std::optional<DistortionModel> ParseDistortionModel(std::string_view name);

struct Intrinsics {
  int width = 0;   // pixels
  int height = 0;  // pixels
  double fx = 0;   // focal lengths, pixels
  double fy = 0;
  double cx = 0;  // principal point, pixels (RealSense ppx, ppy)
  double cy = 0;
  DistortionModel model = DistortionModel::kNone;
  std::array<double, 5> coeffs{};  // k1, k2, p1, p2, k3

  // True if the values describe a usable camera; otherwise false and, if `why` is given, the
  // reason.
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

}  // namespace rgbdcal
