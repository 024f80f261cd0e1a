// Eigen-decompositions of the small symmetric matrices the library fits with (a 2-D scatter's
// principal axes, the 4x4 quaternion problems of rotation averaging and hand-eye calibration).
// Eigen's SelfAdjointEigenSolver does the work; it is instantiated once, in this file's source,
// because its templates cost every file that used it ~20 s of compile time.
#pragma once

#include <Eigen/Core>

namespace rgbdcal {

template <int N>
struct SymmetricEigen {
  bool ok = false;                      // false: the iteration did not converge (e.g. a NaN input)
  Eigen::Matrix<double, N, 1> values;   // ascending
  Eigen::Matrix<double, N, N> vectors;  // unit eigenvectors, column i for values(i)
};

// `m` must be symmetric (only its lower triangle is read).
SymmetricEigen<2> DecomposeSymmetric(const Eigen::Matrix2d& m);
SymmetricEigen<4> DecomposeSymmetric(const Eigen::Matrix4d& m);

}  // namespace rgbdcal
