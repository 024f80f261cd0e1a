#include "rgbdcal/calib/hand_eye.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>
#include <stdexcept>

#include "rgbdcal/geometry/rotation_averaging.h"
#include "rgbdcal/geometry/symmetric_eigen.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/statistics.h"

namespace rgbdcal {
namespace {

using Matrix4 = Eigen::Matrix4d;

// Left and right multiplication matrices of a quaternion, components ordered (w, x, y, z):
// p * q = Left(p) q = Right(q) p.
Matrix4 Left(const Eigen::Quaterniond& p) {
  Matrix4 m;
  m << p.w(), -p.x(), -p.y(), -p.z(),  //
      p.x(), p.w(), -p.z(), p.y(),     //
      p.y(), p.z(), p.w(), -p.x(),     //
      p.z(), -p.y(), p.x(), p.w();
  return m;
}
Matrix4 Right(const Eigen::Quaterniond& q) {
  Matrix4 m;
  m << q.w(), -q.x(), -q.y(), -q.z(),  //
      q.x(), q.w(), q.z(), -q.y(),     //
      q.y(), -q.z(), q.w(), q.x(),     //
      q.z(), q.y(), -q.x(), q.w();
  return m;
}

Eigen::Quaterniond Canonical(const Eigen::Quaterniond& q) {
  return q.w() < 0 ? Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

bool IsFinite(const Rigid3d& t) {
  return t.rotation.coeffs().allFinite() && t.translation.allFinite();
}

struct Motion {
  Rigid3d a;  // A_j^-1 A_i
  Rigid3d b;  // B_j B_i^-1
};

std::vector<Motion> RelativeMotions(const std::vector<HandEyePose>& poses,
                                    HandEyeConfiguration configuration) {
  std::vector<Rigid3d> as, bs;
  for (const HandEyePose& pose : poses) {
    as.push_back(HandEyeA(pose, configuration));
    bs.push_back(pose.cam_from_target);
  }
  std::vector<Motion> motions;
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 1; j < poses.size(); ++j) {
      motions.push_back({as[j].Inverse() * as[i], bs[j] * bs[i].Inverse()});
    }
  }
  return motions;
}

// Horaud & Dornaika (1995): rotation from the quaternion eigenproblem, translation by linear
// least squares, both over every pose pair.
bool SolveHoraud(const std::vector<HandEyePose>& poses, const HandEyeOptions& options, Rigid3d* x,
                 std::string* message) {
  const std::vector<Motion> motions = RelativeMotions(poses, options.configuration);
  const double max_w = std::cos(DegToRad(options.max_rotation_deg) / 2);
  Matrix4 normal = Matrix4::Zero();
  int used = 0;
  for (const Motion& m : motions) {
    const Eigen::Quaterniond a = Canonical(m.a.rotation);
    const Eigen::Quaterniond b = Canonical(m.b.rotation);
    if (a.w() < max_w || b.w() < max_w) continue;  // near 180 deg: sign of w is noise
    const Matrix4 d = Left(a) - Right(b);
    normal += d.transpose() * d;
    ++used;
  }
  if (used < 2) {
    *message = "fewer than two usable pose pairs for the rotation";
    return false;
  }
  const SymmetricEigen<4> eigen = DecomposeSymmetric(normal);
  if (!eigen.ok) {
    *message = "the rotation eigenproblem did not converge";
    return false;
  }
  const Eigen::Vector4d q = eigen.vectors.col(0);  // smallest eigenvalue
  const Eigen::Quaterniond rotation = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
  const Eigen::Matrix3d r_x = rotation.toRotationMatrix();

  Eigen::MatrixXd lhs(3 * motions.size(), 3);
  Eigen::VectorXd rhs(3 * motions.size());
  for (size_t k = 0; k < motions.size(); ++k) {
    lhs.middleRows<3>(3 * k) = motions[k].a.RotationMatrix() - Eigen::Matrix3d::Identity();
    rhs.segment<3>(3 * k) = r_x * motions[k].b.translation - motions[k].a.translation;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(lhs, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector3d singular = svd.singularValues();
  if (!(singular(2) > 1e-9 * std::max(1.0, singular(0)))) {
    *message = "the translation is unobservable (all rotations about one axis)";
    return false;
  }
  *x = Rigid3d(rotation, svd.solve(rhs));
  return true;
}

int OpenCvMethod(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kOpenCvTsai:
      return cv::CALIB_HAND_EYE_TSAI;
    case HandEyeMethod::kOpenCvPark:
      return cv::CALIB_HAND_EYE_PARK;
    case HandEyeMethod::kOpenCvHoraud:
      return cv::CALIB_HAND_EYE_HORAUD;
    case HandEyeMethod::kOpenCvAndreff:
      return cv::CALIB_HAND_EYE_ANDREFF;
    case HandEyeMethod::kOpenCvDaniilidis:
      return cv::CALIB_HAND_EYE_DANIILIDIS;
    case HandEyeMethod::kHoraud:
      break;
  }
  throw std::logic_error("not an OpenCV hand-eye method");
}

// calibrateHandEye's "gripper2base" is our A_i (base_from_tcp, or tcp_from_base for eye-to-hand),
// "target2cam" is cam_from_target, and "cam2gripper" is X.
bool SolveOpenCv(const std::vector<HandEyePose>& poses, HandEyeMethod method,
                 const HandEyeOptions& options, Rigid3d* x, std::string* message) {
  std::vector<cv::Mat> r_a, t_a, r_b, t_b;
  // Fresh matrices per call: eigen2cv writes into an existing buffer of the right size.
  const auto to_mat = [](const auto& m) {
    cv::Mat mat;
    cv::eigen2cv(m, mat);
    return mat;
  };
  for (const HandEyePose& pose : poses) {
    const Rigid3d a = HandEyeA(pose, options.configuration);
    r_a.push_back(to_mat(Eigen::Matrix3d(a.RotationMatrix())));
    t_a.push_back(to_mat(Eigen::Vector3d(a.translation)));
    r_b.push_back(to_mat(Eigen::Matrix3d(pose.cam_from_target.RotationMatrix())));
    t_b.push_back(to_mat(Eigen::Vector3d(pose.cam_from_target.translation)));
  }
  cv::Mat r_x, t_x;
  try {
    cv::calibrateHandEye(r_a, t_a, r_b, t_b, r_x, t_x,
                         static_cast<cv::HandEyeCalibrationMethod>(OpenCvMethod(method)));
  } catch (const cv::Exception& e) {
    *message = std::string("OpenCV calibrateHandEye failed: ") + e.what();
    return false;
  }
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  cv::cv2eigen(r_x, rotation);
  cv::cv2eigen(t_x, translation);
  if (!rotation.allFinite() || !translation.allFinite()) {
    *message = "OpenCV calibrateHandEye returned non-finite values";
    return false;
  }
  // Re-orthonormalise (OpenCV's rotation can be slightly off SO(3)).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    *message = "OpenCV calibrateHandEye returned a reflection";
    return false;
  }
  *x = Rigid3d(r, translation);
  return true;
}

}  // namespace

const char* HandEyeConfigurationName(HandEyeConfiguration configuration) {
  return configuration == HandEyeConfiguration::kEyeInHand ? "eye_in_hand" : "eye_to_hand";
}

std::optional<HandEyeConfiguration> ParseHandEyeConfiguration(const std::string& name) {
  if (name == "eye_in_hand") return HandEyeConfiguration::kEyeInHand;
  if (name == "eye_to_hand") return HandEyeConfiguration::kEyeToHand;
  return std::nullopt;
}

const char* HandEyeResultName(HandEyeConfiguration configuration) {
  return configuration == HandEyeConfiguration::kEyeInHand ? "tcp_from_cam" : "base_from_cam";
}

const char* HandEyeMethodName(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kHoraud:
      return "horaud";
    case HandEyeMethod::kOpenCvTsai:
      return "opencv_tsai";
    case HandEyeMethod::kOpenCvPark:
      return "opencv_park";
    case HandEyeMethod::kOpenCvHoraud:
      return "opencv_horaud";
    case HandEyeMethod::kOpenCvAndreff:
      return "opencv_andreff";
    case HandEyeMethod::kOpenCvDaniilidis:
      return "opencv_daniilidis";
  }
  return "?";
}

std::optional<HandEyeMethod> ParseHandEyeMethod(const std::string& name) {
  for (HandEyeMethod method : AllHandEyeMethods()) {
    if (name == HandEyeMethodName(method)) return method;
  }
  return std::nullopt;
}

std::vector<HandEyeMethod> AllHandEyeMethods() {
  return {HandEyeMethod::kHoraud,        HandEyeMethod::kOpenCvTsai,
          HandEyeMethod::kOpenCvPark,    HandEyeMethod::kOpenCvHoraud,
          HandEyeMethod::kOpenCvAndreff, HandEyeMethod::kOpenCvDaniilidis};
}

bool HandEyeOptions::Check() const {
  return small_rotation_deg >= 0 && min_axis_separation_deg >= 0 && max_rotation_deg > 0 &&
         max_rotation_deg <= 180 && outlier_factor > 0 && outlier_min_rotation_deg >= 0 &&
         outlier_min_translation_mm >= 0 && implausible_translation_rms_mm > 0 &&
         implausible_rotation_rms_deg > 0;
}

Rigid3d HandEyeA(const HandEyePose& pose, HandEyeConfiguration configuration) {
  return configuration == HandEyeConfiguration::kEyeInHand ? pose.base_from_tcp
                                                           : pose.base_from_tcp.Inverse();
}

HandEyeResiduals ComputeHandEyeResiduals(const std::vector<HandEyePose>& poses, const Rigid3d& x,
                                         HandEyeConfiguration configuration,
                                         Rigid3d* fixed_from_target) {
  THROW_CHECK(poses.size() >= 2) << "need at least two poses";
  HandEyeResiduals residuals;
  double sum_r = 0, sum_t = 0;
  for (const Motion& m : RelativeMotions(poses, configuration)) {
    const Rigid3d error = (m.a * x).Inverse() * (x * m.b);
    const double r = RadToDeg(error.RotationAngleRad());
    const double t = error.translation.norm() * 1e3;
    sum_r += r * r;
    sum_t += t * t;
    residuals.rotation_max_deg = std::max(residuals.rotation_max_deg, r);
    residuals.translation_max_mm = std::max(residuals.translation_max_mm, t);
    ++residuals.pairs;
  }
  residuals.rotation_rms_deg = std::sqrt(sum_r / residuals.pairs);
  residuals.translation_rms_mm = std::sqrt(sum_t / residuals.pairs);

  std::vector<Rigid3d> fixed;
  for (const HandEyePose& pose : poses) {
    fixed.push_back(HandEyeA(pose, configuration) * x * pose.cam_from_target);
  }
  const Rigid3d average = AverageRigid3d(fixed);
  for (const Rigid3d& f : fixed) {
    residuals.pose_rotation_deg.push_back(RadToDeg(RotationDistanceRad(f, average)));
    residuals.pose_translation_mm.push_back(TranslationDistance(f, average) * 1e3);
  }
  if (fixed_from_target) *fixed_from_target = average;
  return residuals;
}

HandEyeResult SolveHandEye(const std::vector<HandEyePose>& poses, HandEyeMethod method,
                           const HandEyeOptions& options) {
  if (!options.Check()) throw std::invalid_argument("HandEyeOptions: invalid values");
  const auto start = std::chrono::steady_clock::now();
  HandEyeResult result;
  result.summary.method = method;
  result.summary.poses = static_cast<int>(poses.size());
  if (poses.size() < 3) {
    result.summary.message = "need at least 3 poses, got " + std::to_string(poses.size());
    return result;
  }
  for (const HandEyePose& pose : poses) {
    if (!IsFinite(pose.base_from_tcp) || !IsFinite(pose.cam_from_target)) {
      result.summary.message = "a pose is not finite";
      return result;
    }
  }
  const bool solved = method == HandEyeMethod::kHoraud
                          ? SolveHoraud(poses, options, &result.x, &result.summary.message)
                          : SolveOpenCv(poses, method, options, &result.x, &result.summary.message);
  if (solved) {
    result.residuals =
        ComputeHandEyeResiduals(poses, result.x, options.configuration, &result.fixed_from_target);
    result.summary.success = true;
  }
  result.summary.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::vector<std::string> HandEyeMotionWarnings(const std::vector<HandEyePose>& poses,
                                               const HandEyeOptions& options,
                                               const HandEyeResiduals* residuals) {
  std::vector<std::string> warnings;
  if (poses.size() < 3) {
    warnings.push_back("only " + std::to_string(poses.size()) + " poses; at least 3 are needed");
    return warnings;
  }
  // Rotation axes of the robot's relative motions (as lines: axis and -axis are the same).
  std::vector<Eigen::Vector3d> axes;
  double largest_deg = 0;
  for (const Motion& m : RelativeMotions(poses, options.configuration)) {
    const Eigen::AngleAxisd angle_axis(m.a.rotation);
    const double angle_deg = RadToDeg(std::abs(angle_axis.angle()));
    largest_deg = std::max(largest_deg, std::min(angle_deg, 360 - angle_deg));
    if (angle_deg > options.small_rotation_deg) axes.push_back(angle_axis.axis());
  }
  if (largest_deg <= options.small_rotation_deg) {
    std::ostringstream out;
    out << "small rotations: no pair of poses rotates more than " << options.small_rotation_deg
        << " deg (largest " << largest_deg << " deg); the rotation is poorly determined";
    warnings.push_back(out.str());
  }
  double separation_deg = 0;
  for (size_t i = 0; i < axes.size(); ++i) {
    for (size_t j = i + 1; j < axes.size(); ++j) {
      const double c = std::min(1.0, std::abs(axes[i].dot(axes[j])));
      separation_deg = std::max(separation_deg, RadToDeg(std::acos(c)));
    }
  }
  if (separation_deg < options.min_axis_separation_deg) {
    std::ostringstream out;
    out << "fewer than two well-separated rotation axes (largest separation " << separation_deg
        << " deg, want >= " << options.min_axis_separation_deg
        << "): the solution is not unique; rotate the robot about different axes";
    warnings.push_back(out.str());
  }
  if (residuals && residuals->pose_rotation_deg.size() == poses.size()) {
    // (None: 0, so that nothing is an outlier.)
    const double median_r =
        residuals->pose_rotation_deg.empty() ? 0 : Median(residuals->pose_rotation_deg);
    const double median_t =
        residuals->pose_translation_mm.empty() ? 0 : Median(residuals->pose_translation_mm);
    for (size_t i = 0; i < poses.size(); ++i) {
      const double r = residuals->pose_rotation_deg[i];
      const double t = residuals->pose_translation_mm[i];
      const bool bad_r =
          r > options.outlier_factor * median_r && r > options.outlier_min_rotation_deg;
      const bool bad_t =
          t > options.outlier_factor * median_t && t > options.outlier_min_translation_mm;
      if (bad_r || bad_t) {
        std::ostringstream out;
        out << "pose " << (poses[i].name.empty() ? std::to_string(i) : poses[i].name)
            << " disagrees with the rest: " << r << " deg, " << t << " mm from the average (median "
            << median_r << " deg, " << median_t << " mm)";
        warnings.push_back(out.str());
      }
    }
  }
  return warnings;
}

}  // namespace rgbdcal
