#include "rgbdcal/geometry/rotation_averaging.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "rgbdcal/geometry/symmetric_eigen.h"

namespace rgbdcal {
namespace {

double WeightAt(const std::vector<double>& weights, size_t i) {
  return weights.empty() ? 1.0 : weights[i];
}

void CheckWeights(size_t count, const std::vector<double>& weights) {
  if (count == 0) throw std::invalid_argument("cannot average an empty set");
  if (!weights.empty() && weights.size() != count) {
    throw std::invalid_argument("weight count differs from item count");
  }
  double sum = 0;
  for (size_t i = 0; i < count; ++i) {
    const double w = WeightAt(weights, i);
    if (!std::isfinite(w) || w < 0) throw std::invalid_argument("weights must be finite and >= 0");
    sum += w;
  }
  if (!(sum > 0)) throw std::invalid_argument("weights must have a positive sum");
}

}  // namespace

Eigen::Quaterniond AverageRotations(const std::vector<Eigen::Quaterniond>& rotations,
                                    const std::vector<double>& weights) {
  CheckWeights(rotations.size(), weights);
  Eigen::Matrix4d accumulator = Eigen::Matrix4d::Zero();
  for (size_t i = 0; i < rotations.size(); ++i) {
    const Eigen::Vector4d q = rotations[i].normalized().coeffs();  // (x, y, z, w)
    accumulator += WeightAt(weights, i) * q * q.transpose();
  }
  // Eigenvalues come in increasing order; the largest one's vector is the average.
  const Eigen::Vector4d best = DecomposeSymmetric(accumulator).vectors.col(3);
  Eigen::Quaterniond average(best(3), best(0), best(1), best(2));
  if (average.w() < 0) average.coeffs() *= -1;
  return average.normalized();
}

Rigid3d AverageRigid3d(const std::vector<Rigid3d>& transforms, const std::vector<double>& weights) {
  CheckWeights(transforms.size(), weights);
  std::vector<Eigen::Quaterniond> rotations;
  rotations.reserve(transforms.size());
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double sum = 0;
  for (size_t i = 0; i < transforms.size(); ++i) {
    rotations.push_back(transforms[i].rotation);
    translation += WeightAt(weights, i) * transforms[i].translation;
    sum += WeightAt(weights, i);
  }
  return Rigid3d(AverageRotations(rotations, weights), translation / sum);
}

}  // namespace rgbdcal
