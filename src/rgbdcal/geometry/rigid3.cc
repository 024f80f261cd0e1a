#include "rgbdcal/geometry/rigid3.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rgbdcal {
namespace {

Eigen::Quaterniond CheckedQuaternion(double w, double x, double y, double z) {
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    throw std::invalid_argument("quaternion has a non-finite component");
  }
  const Eigen::Quaterniond q(w, x, y, z);
  if (q.norm() < 1e-12) throw std::invalid_argument("quaternion has zero norm");
  return q.normalized();
}

}  // namespace

bool IsRotationMatrix(const Eigen::Matrix3d& rotation, double tolerance) {
  if (!rotation.allFinite()) return false;
  const double orthogonality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
  return orthogonality <= tolerance && std::abs(rotation.determinant() - 1.0) <= tolerance;
}

Rigid3d Rigid3d::FromMatrix(const Eigen::Matrix<double, 3, 4>& matrix, double tolerance) {
  if (!matrix.allFinite()) throw std::invalid_argument("transform has a non-finite entry");
  const Eigen::Matrix3d rotation = matrix.leftCols<3>();
  if (!IsRotationMatrix(rotation, tolerance)) {
    std::ostringstream message;
    message << "rotation block is not a rotation (|R^T R - I| = "
            << (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm()
            << ", det = " << rotation.determinant() << ")";
    throw std::invalid_argument(message.str());
  }
  return Rigid3d(rotation, matrix.col(3));
}

Rigid3d Rigid3d::FromMatrix(const Eigen::Matrix4d& matrix, double tolerance) {
  if (!matrix.allFinite()) throw std::invalid_argument("transform has a non-finite entry");
  if ((matrix.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > tolerance) {
    throw std::invalid_argument("last row of a rigid 4x4 transform must be [0 0 0 1]");
  }
  return FromMatrix(Eigen::Matrix<double, 3, 4>(matrix.topRows<3>()), tolerance);
}

Rigid3d Rigid3d::FromQuaternionXyzw(double x, double y, double z, double w,
                                    const Eigen::Vector3d& translation) {
  return Rigid3d(CheckedQuaternion(w, x, y, z), translation);
}

Rigid3d Rigid3d::FromQuaternionWxyz(double w, double x, double y, double z,
                                    const Eigen::Vector3d& translation) {
  return Rigid3d(CheckedQuaternion(w, x, y, z), translation);
}

Rigid3d Rigid3d::FromTranslationEulerXyzDeg(const Eigen::Vector3d& translation, double rx_deg,
                                            double ry_deg, double rz_deg) {
  const Eigen::Quaterniond rotation =
      Eigen::AngleAxisd(DegToRad(rx_deg), Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(DegToRad(ry_deg), Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(DegToRad(rz_deg), Eigen::Vector3d::UnitZ());
  return Rigid3d(rotation, translation);
}

Eigen::Matrix4d Rigid3d::ToMatrix() const {
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix.topLeftCorner<3, 3>() = RotationMatrix();
  matrix.topRightCorner<3, 1>() = translation;
  return matrix;
}

Eigen::Matrix<double, 3, 4> Rigid3d::ToMatrix3x4() const { return ToMatrix().topRows<3>(); }

Rigid3d Rigid3d::Inverse() const {
  Rigid3d a_from_b;
  a_from_b.rotation = rotation.conjugate();
  a_from_b.translation = -(a_from_b.rotation * translation);
  return a_from_b;
}

double Rigid3d::RotationAngleRad() const {
  return AngularDistanceRad(rotation, Eigen::Quaterniond::Identity());
}

std::string Rigid3d::ToString() const {
  std::ostringstream text;
  text.precision(9);
  text << "t=[" << translation.x() << " " << translation.y() << " " << translation.z()
       << "] m q_xyzw=[" << rotation.x() << " " << rotation.y() << " " << rotation.z() << " "
       << rotation.w() << "]";
  return text.str();
}

Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  return angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle))
                   : Eigen::Quaterniond::Identity();
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

double AngularDistanceRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  // |<a,b>| makes q and -q equal; atan2 of the vector and scalar parts of the relative rotation is
  // accurate for tiny angles, where acos of a dot product loses half the digits.
  const Eigen::Quaterniond relative = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(relative.vec().norm(), std::abs(relative.w()));
}

double RotationDistanceRad(const Rigid3d& a, const Rigid3d& b) {
  return AngularDistanceRad(a.rotation, b.rotation);
}

double TranslationDistance(const Rigid3d& a, const Rigid3d& b) {
  return (a.translation - b.translation).norm();
}

}  // namespace rgbdcal
