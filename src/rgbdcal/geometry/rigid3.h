// Rigid transforms between named frames.
//
// Convention (as in COLMAP): a Rigid3d named `b_from_a` maps a point expressed in frame a to frame
// b:
//   x_in_b = b_from_a * x_in_a = R * x_in_a + t.
// Composition reads right to left: base_from_cam = base_from_tcp * tcp_from_cam.
// Translations are in metres, rotations are unit quaternions (Eigen's Hamilton convention).
//
// Quaternion component order is always explicit at boundaries: ROS and RealSense files store
// (x, y, z, w); ABB robtargets store (w, x, y, z).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace rgbdcal {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation(rotation.normalized()), translation(translation) {}
  Rigid3d(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : rotation(Eigen::Quaterniond(rotation).normalized()), translation(translation) {}

  static Rigid3d Identity() { return Rigid3d(); }

  // From a 4x4 (or the top 3x4 rows of one). Throws std::invalid_argument unless the rotation block
  // is orthonormal with determinant +1 within `tolerance` and (for 4x4) the last row is (0 0 0 1);
  // user data is validated by the I/O layer, which names the file.
  static Rigid3d FromMatrix(const Eigen::Matrix4d& matrix, double tolerance = 1e-6);
  static Rigid3d FromMatrix(const Eigen::Matrix<double, 3, 4>& matrix, double tolerance = 1e-6);

  // From quaternion components in the stated order. The quaternion is normalised; throws
  // std::invalid_argument if any component is not finite or its norm is below 1e-12.
  static Rigid3d FromQuaternionXyzw(double x, double y, double z, double w,
                                    const Eigen::Vector3d& translation = Eigen::Vector3d::Zero());
  static Rigid3d FromQuaternionWxyz(double w, double x, double y, double z,
                                    const Eigen::Vector3d& translation = Eigen::Vector3d::Zero());

  // The paper's convention for fixed geometry (Eigen order, as its program writes
  // `Translation(t) * RotX(a) * RotY(b) * RotZ(c)`): translate, then rotate about the *moving*
  // X, then Y, then Z axes (an intrinsic X-Y-Z chain), i.e. R = Rx(a) * Ry(b) * Rz(c). Degrees.
  static Rigid3d FromTranslationEulerXyzDeg(const Eigen::Vector3d& translation, double rx_deg,
                                            double ry_deg, double rz_deg);

  Eigen::Matrix3d RotationMatrix() const { return rotation.toRotationMatrix(); }
  Eigen::Matrix4d ToMatrix() const;
  Eigen::Matrix<double, 3, 4> ToMatrix3x4() const;

  Rigid3d Inverse() const;

  // Rotation angle of this transform in radians, in [0, pi].
  double RotationAngleRad() const;

  // "t=[x y z] m q_xyzw=[x y z w]" for messages and logs.
  std::string ToString() const;
};

inline Eigen::Vector3d operator*(const Rigid3d& b_from_a, const Eigen::Vector3d& x_in_a) {
  return b_from_a.rotation * x_in_a + b_from_a.translation;
}

inline Rigid3d operator*(const Rigid3d& c_from_b, const Rigid3d& b_from_a) {
  Rigid3d c_from_a;
  c_from_a.rotation = (c_from_b.rotation * b_from_a.rotation).normalized();
  c_from_a.translation = c_from_b * b_from_a.translation;
  return c_from_a;
}

// Angle of the relative rotation between two transforms, radians in [0, pi]; q and -q are equal.
double RotationDistanceRad(const Rigid3d& a, const Rigid3d& b);
// Distance between the two translations, metres.
double TranslationDistance(const Rigid3d& a, const Rigid3d& b);

// The rotation by |r| rad about r / |r| (the rotation vector r); the identity for r = 0.
Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& r);

// The cross-product matrix: Skew(a) * b == a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// Angle between two rotations, radians in [0, pi]; q and -q are equal.
double AngularDistanceRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// True if the 3x3 block is orthonormal with det +1 (Frobenius norm of R^T R - I and |det - 1| below
// `tolerance`) and everything is finite.
bool IsRotationMatrix(const Eigen::Matrix3d& rotation, double tolerance = 1e-6);

constexpr double kPi = 3.14159265358979323846;
// Input positions and translations (robot poses, rig geometry, hand-eye pairs) farther than this
// from their origin are refused: finite but absurd values (1e308) would overflow later into NaN.
constexpr double kMaxInputDistanceM = 1e3;
constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }

}  // namespace rgbdcal
