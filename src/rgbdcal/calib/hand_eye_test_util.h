// Synthetic hand-eye problems for tests (after OpenCV's calib3d hand-eye test protocol): random
// X, a random fixed target, random robot poses, optional Gaussian noise on both pose streams.
#pragma once

#include <random>

#include "rgbdcal/calib/hand_eye.h"

namespace rgbdcal::testing {

struct HandEyeProblem {
  std::vector<HandEyePose> poses;
  Rigid3d x;                  // the true tcp_from_cam or base_from_cam
  Rigid3d fixed_from_target;  // the true base_from_target or tcp_from_target
};

// A rotation by theta in [min, max] rad (random sign) about an axis drawn uniformly in the cube
// [-1, 1]^3 and scaled by its length (so the angle is theta * |axis|, as OpenCV's protocol), and a
// translation with components of magnitude in [min_t, max_t] m and random signs.
inline Rigid3d RandomPose(std::mt19937_64& rng, double min_theta, double max_theta, double min_t,
                          double max_t) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> theta(min_theta, max_theta);
  std::uniform_real_distribution<double> t(min_t, max_t);
  const Eigen::Vector3d axis(unit(rng), unit(rng), unit(rng));
  const double angle = theta(rng) * (unit(rng) < 0 ? -1 : 1);
  const Eigen::Vector3d rvec = angle * axis;
  Eigen::Vector3d translation;
  for (int k = 0; k < 3; ++k) translation(k) = t(rng) * (unit(rng) < 0 ? -1 : 1);
  const double norm = rvec.norm();
  const Eigen::Quaterniond q(norm > 0 ? Eigen::AngleAxisd(norm, rvec / norm)
                                      : Eigen::AngleAxisd::Identity());
  return Rigid3d(q, translation);
}

// Adds N(0, sigma_rad) to each rotation-vector component (as a left perturbation) and
// N(0, sigma_m) to each translation component.
inline Rigid3d Perturb(std::mt19937_64& rng, const Rigid3d& pose, double sigma_rad,
                       double sigma_m) {
  std::normal_distribution<double> r(0, sigma_rad), t(0, sigma_m);
  const Eigen::Vector3d rvec(r(rng), r(rng), r(rng));
  const double norm = rvec.norm();
  const Eigen::Quaterniond dq(norm > 0 ? Eigen::AngleAxisd(norm, rvec / norm)
                                       : Eigen::AngleAxisd::Identity());
  return Rigid3d(dq * pose.rotation, pose.translation + Eigen::Vector3d(t(rng), t(rng), t(rng)));
}

// The protocol: X with 10..50 deg and 0.05..0.5 m, the fixed target 5..85 deg and 0.5..3.5 m,
// robot poses 5..45 deg and 0.5..1.5 m; noise 0.002 rad / 5 mm on cam_from_target and
// 0.001 rad / 1 mm on base_from_tcp.
inline HandEyeProblem MakeHandEyeProblem(std::mt19937_64& rng, HandEyeConfiguration configuration,
                                         int num_poses, bool noise) {
  HandEyeProblem problem;
  problem.x = RandomPose(rng, DegToRad(10), DegToRad(50), 0.05, 0.5);
  problem.fixed_from_target = RandomPose(rng, DegToRad(5), DegToRad(85), 0.5, 3.5);
  for (int i = 0; i < num_poses; ++i) {
    HandEyePose pose;
    pose.base_from_tcp = RandomPose(rng, DegToRad(5), DegToRad(45), 0.5, 1.5);
    const Rigid3d a = HandEyeA(pose, configuration);
    pose.cam_from_target = (a * problem.x).Inverse() * problem.fixed_from_target;
    if (noise) {
      pose.cam_from_target = Perturb(rng, pose.cam_from_target, 0.002, 0.005);
      pose.base_from_tcp = Perturb(rng, pose.base_from_tcp, 0.001, 0.001);
    }
    problem.poses.push_back(pose);
  }
  return problem;
}

// Noise-free poses with rotations over most of SO(3): X 0.5..3 rad, the target 0.1..3 rad,
// robot poses 0.1..3.1 rad (angles scaled by the axis length as above), translations 0.3..1.5 m.
// Relative rotations beyond 90 deg are common, which is where quaternion signs matter.
inline HandEyeProblem MakeWideRotationProblem(std::mt19937_64& rng,
                                              HandEyeConfiguration configuration, int num_poses) {
  HandEyeProblem problem;
  problem.x = RandomPose(rng, 0.5, 3.0, 0.05, 0.5);
  problem.fixed_from_target = RandomPose(rng, 0.1, 3.0, 0.5, 2.0);
  for (int i = 0; i < num_poses; ++i) {
    HandEyePose pose;
    pose.base_from_tcp = RandomPose(rng, 0.1, 3.1, 0.3, 1.5);
    pose.cam_from_target =
        (HandEyeA(pose, configuration) * problem.x).Inverse() * problem.fixed_from_target;
    problem.poses.push_back(pose);
  }
  return problem;
}

}  // namespace rgbdcal::testing
