// How a real arm's reported pose differs from where its tool actually is (ABB IRB 4600-40/2.55:
// position repeatability 0.06 mm, path repeatability 0.28 mm, absolute accuracy ~1 mm; paper §2,
// hardware).
//
// Model. A pose is taught once (the nominal robtarget the controller reports every time). Each
// visit:
//   base_from_tcp_true = base_from_tcp_nominal * accuracy_error(pose) * repeat_error(visit)
// - accuracy_error: fixed per taught pose (kinematic calibration and compliance errors repeat when
// the
//   arm returns to the same joint configuration), N(0, accuracy_sigma) per axis in translation and
//   rotation;
// - repeat_error: fresh on every visit, N(0, repeatability_sigma) per axis.
// The controller reports the nominal pose, printed to 0.01 mm / 1e-6 in the file.
#pragma once

#include <random>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal::sim {

struct RobotErrorOptions {
  double accuracy_sigma_m = 0.00015;       // per axis: ~0.26 mm 3-D, a well-calibrated arm
  double accuracy_sigma_deg = 0.015;       // per axis
  double repeatability_sigma_m = 0.00002;  // per axis: 0.06 mm = ~3 sigma of the 3-D spread
  double repeatability_sigma_deg = 0.001;

  bool Check() const;
};

// A simulated error's sigma is at most 10 cm or 10 deg (NaN is not): no error of the cell comes
// near, and a typo (1e300) must not become NaN poses.
inline bool PlausibleSigmaM(double sigma_m) { return sigma_m >= 0 && sigma_m <= 0.1; }
inline bool PlausibleSigmaDeg(double sigma_deg) { return sigma_deg >= 0 && sigma_deg <= 10; }

inline bool RobotErrorOptions::Check() const {
  return PlausibleSigmaM(accuracy_sigma_m) && PlausibleSigmaDeg(accuracy_sigma_deg) &&
         PlausibleSigmaM(repeatability_sigma_m) && PlausibleSigmaDeg(repeatability_sigma_deg);
}

// A random rigid perturbation with per-axis sigmas (translation metres, rotation degrees).
Rigid3d RandomPerturbation(double sigma_m, double sigma_deg, std::mt19937_64& rng);

// The true TCP poses of `visits` visits to each of the nominal poses: result[visit][pose].
std::vector<std::vector<Rigid3d>> SimulateVisits(const std::vector<Rigid3d>& base_from_tcp_nominal,
                                                 int visits, const RobotErrorOptions& options,
                                                 std::mt19937_64& rng);

// base_from_cam looking from `eye_in_base` at `target_in_base`: camera z towards the target, camera
// x horizontal (perpendicular to `up_in_base`), camera y completing a right-handed frame (pointing
// "down" in the image, as in OpenCV and RealSense).
Rigid3d LookAt(const Eigen::Vector3d& eye_in_base, const Eigen::Vector3d& target_in_base,
               const Eigen::Vector3d& up_in_base = Eigen::Vector3d::UnitZ());

}  // namespace rgbdcal::sim
