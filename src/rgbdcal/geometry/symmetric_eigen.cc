#include "rgbdcal/geometry/symmetric_eigen.h"

#include <Eigen/Eigenvalues>

namespace rgbdcal {
namespace {

template <int N>
SymmetricEigen<N> Decompose(const Eigen::Matrix<double, N, N>& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> solver(m);
  SymmetricEigen<N> result;
  result.ok = solver.info() == Eigen::Success;
  result.values = solver.eigenvalues();
  result.vectors = solver.eigenvectors();
  return result;
}

}  // namespace

SymmetricEigen<2> DecomposeSymmetric(const Eigen::Matrix2d& m) { return Decompose<2>(m); }
SymmetricEigen<4> DecomposeSymmetric(const Eigen::Matrix4d& m) { return Decompose<4>(m); }

}  // namespace rgbdcal
