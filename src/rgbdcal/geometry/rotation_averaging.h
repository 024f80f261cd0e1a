// Averaging of rotations and rigid transforms.
//
// The rotation average is the quaternion eigenvector method (Markley, Cheng, Crassidis, Oshman,
// "Averaging Quaternions", J. Guidance, Control, and Dynamics 30(4), 2007): the unit quaternion q
// maximising sum_i w_i (q . q_i)^2, i.e. the eigenvector of M = sum_i w_i q_i q_i^T with the
// largest eigenvalue. It is the weighted mean that minimises the chordal (Frobenius) distance of
// the rotation matrices, and it is insensitive to the sign of each q_i.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

// `weights` empty (all ones) or one non-negative finite weight per rotation with a positive sum.
// Throws std::invalid_argument on an empty input or bad weights. The result has w >= 0.
Eigen::Quaterniond AverageRotations(const std::vector<Eigen::Quaterniond>& rotations,
                                    const std::vector<double>& weights = {});

// Rotation by AverageRotations, translation by the weighted arithmetic mean.
Rigid3d AverageRigid3d(const std::vector<Rigid3d>& transforms,
                       const std::vector<double>& weights = {});

}  // namespace rgbdcal
