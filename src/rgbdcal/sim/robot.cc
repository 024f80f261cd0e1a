#include "rgbdcal/sim/robot.h"

#include "rgbdcal/util/error.h"

namespace rgbdcal::sim {

Rigid3d RandomPerturbation(double sigma_m, double sigma_deg, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  // One draw per statement: the order in which a constructor's arguments are evaluated is
  // unspecified (GCC goes right to left, clang left to right), and the same seed must give the
  // same files whatever the compiler. z, y, x: the order the GCC builds always drew them in.
  Eigen::Vector3d translation, rotation_vector;
  for (int k = 2; k >= 0; --k) translation(k) = sigma_m * normal(rng);
  for (int k = 2; k >= 0; --k) rotation_vector(k) = DegToRad(sigma_deg) * normal(rng);
  return Rigid3d(QuaternionFromRotationVector(rotation_vector), translation);
}

std::vector<std::vector<Rigid3d>> SimulateVisits(const std::vector<Rigid3d>& nominal, int visits,
                                                 const RobotErrorOptions& options,
                                                 std::mt19937_64& rng) {
  THROW_CHECK(options.Check());
  THROW_CHECK(visits >= 0);
  std::vector<Rigid3d> accuracy;
  for (size_t i = 0; i < nominal.size(); ++i) {
    accuracy.push_back(
        RandomPerturbation(options.accuracy_sigma_m, options.accuracy_sigma_deg, rng));
  }
  std::vector<std::vector<Rigid3d>> result(static_cast<size_t>(visits));
  for (auto& visit : result) {
    for (size_t i = 0; i < nominal.size(); ++i) {
      visit.push_back(
          nominal[i] * accuracy[i] *
          RandomPerturbation(options.repeatability_sigma_m, options.repeatability_sigma_deg, rng));
    }
  }
  return result;
}

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();  // looking straight along `up`
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // right-handed: x cross y = z
  Eigen::Matrix3d base_from_cam_rotation;
  base_from_cam_rotation << x, y, z;
  return Rigid3d(base_from_cam_rotation, eye);
}

}  // namespace rgbdcal::sim
