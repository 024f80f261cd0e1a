#include "rgbdcal/calib/hand_eye_refine.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <limits>
#include <random>

#include "rgbdcal/calib/hand_eye_test_util.h"
#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

using testing::HandEyeProblem;
using testing::MakeHandEyeProblem;

// OpenCV's acceptance protocol (see hand_eye_test.cc) for the pose refinement started from our
// Horaud: noise-free exact to 1e-8, noisy within 0.02 rad and 0.05 m in every trial.
TEST(HandEyeRefineTest, PoseRefinementPassesOpenCvProtocol) {
  for (HandEyeConfiguration configuration :
       {HandEyeConfiguration::kEyeInHand, HandEyeConfiguration::kEyeToHand}) {
    std::mt19937_64 rng(configuration == HandEyeConfiguration::kEyeInHand ? 11 : 12);
    HandEyeOptions options;
    options.configuration = configuration;
    HandEyeRefineOptions refine;
    refine.configuration = configuration;
    refine.compute_covariance = false;
    double worst_rad = 0, worst_m = 0, closed_rad = 0, closed_m = 0;
    for (int trial = 0; trial < 100; ++trial) {
      const HandEyeProblem clean = MakeHandEyeProblem(rng, configuration, 10, false);
      const HandEyeProblem noisy = MakeHandEyeProblem(rng, configuration, 10, true);
      const HandEyeRefineResult a = RefineHandEyePoses(
          clean.poses, SolveHandEye(clean.poses, HandEyeMethod::kHoraud, options), refine);
      const HandEyeResult noisy_initial =
          SolveHandEye(noisy.poses, HandEyeMethod::kHoraud, options);
      const HandEyeRefineResult b = RefineHandEyePoses(noisy.poses, noisy_initial, refine);
      ASSERT_TRUE(a.summary.success) << a.summary.message;
      ASSERT_TRUE(b.summary.success) << b.summary.message;
      EXPECT_THAT(a.x, Rigid3dNear(clean.x, 1e-8, 1e-8)) << "trial " << trial;
      EXPECT_THAT(b.x, Rigid3dNear(noisy.x, 0.02, 0.05)) << "trial " << trial;
      worst_rad = std::max(worst_rad, RotationDistanceRad(b.x, noisy.x));
      worst_m = std::max(worst_m, TranslationDistance(b.x, noisy.x));
      closed_rad = std::max(closed_rad, RotationDistanceRad(noisy_initial.x, noisy.x));
      closed_m = std::max(closed_m, TranslationDistance(noisy_initial.x, noisy.x));
    }
    std::printf("%s noisy, worst of 100: refined %.2e rad %.2e m, horaud %.2e rad %.2e m\n",
                HandEyeConfigurationName(configuration), worst_rad, worst_m, closed_rad, closed_m);
  }
}

// Synthetic corners: a 13 x 8 grid of 20 mm seen by a pinhole camera on the flange in `num_poses`
// poses 0.6..0.9 m from the board, tilted up to ~40 deg and rolled by up to 80 deg (so the
// rotation axes differ), with Gaussian pixel noise; the target poses for the closed form are the
// exact ones perturbed by 2 mrad / 5 mm. With robot errors the reported base_from_tcp is the
// true one perturbed per axis (what the refinement's robot prior assumes). `lens`, when given, is
// the true camera's lens model; `aim_spread_m` moves the point each pose looks at by up to that
// much in the board's plane, so that the board is seen across the image, not only in its centre.
struct Lens {
  DistortionModel model = DistortionModel::kNone;
  std::array<double, kLensCoefficients> coeffs{};
};

struct CornerScene {
  Intrinsics intrinsics;
  Rigid3d tcp_from_cam;
  Rigid3d base_from_target;
  std::vector<HandEyePose> poses;
  std::vector<HandEyeCorners> corners;
};

CornerScene MakeCornerScene(std::mt19937_64& rng, int num_poses, double pixel_sigma_px,
                            double robot_sigma_m = 0, double robot_sigma_rad = 0,
                            const Lens& lens = {}, double aim_spread_m = 0) {
  CornerScene scene;
  Intrinsics& intrinsics = scene.intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = intrinsics.fy = 900;
  intrinsics.cx = 640;
  intrinsics.cy = 360;
  intrinsics.model = lens.model;
  intrinsics.coeffs = lens.coeffs;
  scene.tcp_from_cam = Rigid3d::FromTranslationEulerXyzDeg({-0.05, -0.044, 0.078}, 90.9, 1.2, 0.5);
  scene.base_from_target =
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX())),
              Eigen::Vector3d(1.2, 0.1, 0.0));
  std::vector<Eigen::Vector3d> grid;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 13; ++x) grid.emplace_back(0.02 * (x + 1), 0.02 * (y + 1), 0);
  const Eigen::Vector3d centre(0.14, 0.09, 0);
  std::normal_distribution<double> pixel_noise(0, pixel_sigma_px);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (int i = 0; i < num_poses; ++i) {
    const Eigen::Vector3d centre_in_base = scene.base_from_target * centre;
    const Eigen::Vector3d offset(0.5 * unit(rng), 0.5 * unit(rng), 0.6 + 0.15 * (unit(rng) + 1));
    const Eigen::Vector3d eye =
        centre_in_base + Eigen::Vector3d(offset.x(), offset.y(), offset.z());
    Eigen::Vector3d aim = centre_in_base;
    if (aim_spread_m > 0) {
      aim += scene.base_from_target.rotation *
             Eigen::Vector3d(aim_spread_m * unit(rng), aim_spread_m * unit(rng), 0);
    }
    const Eigen::Vector3d forward = (aim - eye).normalized();
    const Eigen::Vector3d level = forward.cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d right = Eigen::AngleAxisd(DegToRad(80) * unit(rng), forward) * level;
    const Eigen::Vector3d down = forward.cross(right);
    Eigen::Matrix3d base_r_cam;
    base_r_cam << right, down, forward;
    const Rigid3d base_from_cam(base_r_cam, eye);
    HandEyePose pose;
    pose.base_from_tcp = base_from_cam * scene.tcp_from_cam.Inverse();
    const Rigid3d cam_from_target = base_from_cam.Inverse() * scene.base_from_target;
    pose.cam_from_target = testing::Perturb(rng, cam_from_target, 0.002, 0.005);
    HandEyeCorners c;
    c.intrinsics = intrinsics;
    for (const Eigen::Vector3d& p : grid) {
      const Eigen::Vector2d pixel = intrinsics.Project(cam_from_target * p);
      c.pixels.push_back(pixel + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)));
      c.points_in_target.push_back(p);
    }
    if (robot_sigma_m > 0 || robot_sigma_rad > 0) {
      pose.base_from_tcp =
          testing::Perturb(rng, pose.base_from_tcp, robot_sigma_rad, robot_sigma_m);
    }
    scene.poses.push_back(pose);
    scene.corners.push_back(c);
  }
  return scene;
}

// 20 poses, 0.2 px pixel noise, exact robot poses. The refinement must land within 0.3 mm and
// 0.03 deg of the truth and report standard deviations that cover the error.
TEST(HandEyeRefineTest, ReprojectionRefinementRecoversTruth) {
  std::mt19937_64 rng(42);
  const CornerScene scene = MakeCornerScene(rng, 20, 0.2);
  const Rigid3d& tcp_from_cam = scene.tcp_from_cam;
  const std::vector<HandEyePose>& poses = scene.poses;
  const std::vector<HandEyeCorners>& corners = scene.corners;
  const HandEyeResult initial = SolveHandEye(poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(initial.summary.success);
  HandEyeRefineOptions options;
  options.estimate_robot_errors = false;  // the robot poses are exact here
  options.pixel_sigma_px = 0.2;
  const HandEyeRefineResult refined = RefineHandEyeReprojection(poses, corners, initial, options);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  EXPECT_THAT(refined.x, Rigid3dNear(tcp_from_cam, DegToRad(0.03), 0.0003));
  EXPECT_THAT(refined.fixed_from_target,
              Rigid3dNear(scene.base_from_target, DegToRad(0.03), 0.0005));
  // Per-corner 2-D RMS: sqrt(2) times the per-axis pixel noise.
  EXPECT_NEAR(refined.summary.reprojection_rms_px, 0.2 * std::sqrt(2.0), 0.03);
  EXPECT_TRUE(refined.summary.covariance_ok);
  const double error_mm = TranslationDistance(refined.x, tcp_from_cam) * 1e3;
  EXPECT_LT(error_mm, 5 * refined.translation_std_mm.norm());
  EXPECT_GT(refined.translation_std_mm.minCoeff(), 0);
  std::printf(
      "horaud %.3f mm %.4f deg -> refined %.4f mm %.5f deg; std [%.4f %.4f %.4f] mm "
      "[%.5f %.5f %.5f] deg, %.3f px\n",
      TranslationDistance(initial.x, tcp_from_cam) * 1e3,
      RadToDeg(RotationDistanceRad(initial.x, tcp_from_cam)), error_mm,
      RadToDeg(RotationDistanceRad(refined.x, tcp_from_cam)), refined.translation_std_mm.x(),
      refined.translation_std_mm.y(), refined.translation_std_mm.z(), refined.rotation_std_deg.x(),
      refined.rotation_std_deg.y(), refined.rotation_std_deg.z(),
      refined.summary.reprojection_rms_px);
}

// Depth residuals with exact observations: every corner's measured depth is the true colour-camera
// z times a depth scale of 1.012 (a D415 1.2 % long), the pixels exact, the robot exact. Started
// from a closed form on perturbed target poses, the refinement must recover X and the depth scale
// within 1e-6 (m, rad, relative); with the scale held at 1 the biased depths pull X off the truth.
TEST(HandEyeRefineTest, DepthResidualsRecoverTheTruthAndTheDepthScale) {
  std::mt19937_64 rng(7);
  CornerScene scene = MakeCornerScene(rng, 12, 1e-9);  // (a normal distribution needs sigma > 0)
  constexpr double kScale = 1.012;
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    const Rigid3d cam_from_target =
        (scene.poses[i].base_from_tcp * scene.tcp_from_cam).Inverse() * scene.base_from_target;
    HandEyeCorners& c = scene.corners[i];
    for (const Eigen::Vector3d& p : c.points_in_target) {
      c.depth_m.push_back(kScale * (cam_from_target * p).z());
    }
    c.depth_m[3] = std::numeric_limits<double>::quiet_NaN();  // a corner without depth
  }
  const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(initial.summary.success);
  HandEyeRefineOptions options;
  options.estimate_robot_errors = false;
  options.use_depth = true;
  const HandEyeRefineResult refined =
      RefineHandEyeReprojection(scene.poses, scene.corners, initial, options);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  EXPECT_THAT(refined.x, Rigid3dNear(scene.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_NEAR(refined.summary.depth_scale, kScale, 1e-6);
  EXPECT_EQ(refined.summary.depth_residuals, 12 * (13 * 8 - 1));
  EXPECT_LT(refined.summary.depth_rms_mm, 1e-3);
  // Robot errors estimated too (their priors at zero): still exact.
  options.estimate_robot_errors = true;
  const HandEyeRefineResult with_robot =
      RefineHandEyeReprojection(scene.poses, scene.corners, initial, options);
  ASSERT_TRUE(with_robot.summary.success);
  EXPECT_THAT(with_robot.x, Rigid3dNear(scene.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_NEAR(with_robot.summary.depth_scale, kScale, 1e-6);
  // The scale held at 1: the 1.2 % long depths now disagree with the pixels.
  options.estimate_robot_errors = false;
  options.estimate_depth_scale = false;
  const HandEyeRefineResult fixed =
      RefineHandEyeReprojection(scene.poses, scene.corners, initial, options);
  ASSERT_TRUE(fixed.summary.success);
  EXPECT_EQ(fixed.summary.depth_scale, 1.0);
  EXPECT_GT(fixed.summary.depth_rms_mm, 1.0);
  // A pose none of whose corners has a depth adds no depth residual (its robot correction is then
  // not in the problem and must not be touched; Ceres aborted on that before).
  for (double& z : scene.corners[1].depth_m) z = std::numeric_limits<double>::quiet_NaN();
  const HandEyeRefineResult no_depth_pose =
      RefineHandEyeReprojection(scene.poses, scene.corners, initial, options);
  ASSERT_TRUE(no_depth_pose.summary.success);
  EXPECT_EQ(no_depth_pose.summary.depth_residuals, 11 * (13 * 8 - 1));
  // Mismatched depth counts are a programming error.
  scene.corners[0].depth_m.pop_back();
  EXPECT_THROW(RefineHandEyeReprojection(scene.poses, scene.corners, initial, options),
               std::invalid_argument);
}

// Pixels and robot priors together (two noise levels): 0.05 px corners, the refinement told
// 0.2 px, and robot errors of 0.15 mm / 0.015 deg per axis as its prior states. Over 20 scenes,
// the errors of X divided by the reported sigmas (120 values; honest sigmas give an RMS near 1):
//  - reweight_pixels: the corner noise estimated from the residuals (within 10%) and the problem
//    solved with it: RMS 0.75..1.3, none beyond 4;
//  - the default (solved with the given 0.2 px, covariance with the estimated noise): a
//    suboptimal estimator with the optimal one's covariance, a little over-confident: RMS < 1.4;
//  - one overall a-posteriori factor (estimate_pixel_sigma off) shrinks the robot's share with
//    the pixels' and is over-confident: RMS > 2.
TEST(HandEyeRefineTest, StandardDeviationsWithRobotPriorsMatchTheErrors) {
  std::mt19937_64 rng(7);
  constexpr int kVariants = 3;  // reweighted, default, overall factor
  double sums[kVariants] = {0, 0, 0}, largest[kVariants] = {0, 0, 0};
  int n = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const CornerScene scene = MakeCornerScene(rng, 15, 0.05, 0.00015, DegToRad(0.015));
    const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
    ASSERT_TRUE(initial.summary.success);
    for (int v = 0; v < kVariants; ++v) {
      HandEyeRefineOptions options;
      options.pixel_sigma_px = 0.2;
      options.reweight_pixels = v == 0;
      options.estimate_pixel_sigma = v != 2;
      const HandEyeRefineResult r =
          RefineHandEyeReprojection(scene.poses, scene.corners, initial, options);
      ASSERT_TRUE(r.summary.success && r.summary.covariance_ok) << "trial " << trial;
      if (v == 0) {
        EXPECT_NEAR(r.summary.pixel_sigma_px, 0.05, 0.005) << "trial " << trial;
      }
      const Eigen::AngleAxisd rotation_error(r.x.rotation *
                                             scene.tcp_from_cam.rotation.conjugate());
      const Eigen::Vector3d rotation_deg =
          RadToDeg(1.0) * rotation_error.angle() * rotation_error.axis();
      const Eigen::Vector3d translation_mm =
          (r.x.translation - scene.tcp_from_cam.translation) * 1e3;
      const Eigen::Vector3d zr = rotation_deg.cwiseQuotient(r.rotation_std_deg);
      const Eigen::Vector3d zt = translation_mm.cwiseQuotient(r.translation_std_mm);
      sums[v] += zr.squaredNorm() + zt.squaredNorm();
      largest[v] =
          std::max(largest[v], std::max(zr.cwiseAbs().maxCoeff(), zt.cwiseAbs().maxCoeff()));
    }
    n += 6;
  }
  double rms[kVariants];
  for (int v = 0; v < kVariants; ++v) rms[v] = std::sqrt(sums[v] / n);
  std::printf(
      "normalised error RMS (largest): reweighted %.2f (%.2f), default %.2f (%.2f), overall "
      "factor %.2f (%.2f)\n",
      rms[0], largest[0], rms[1], largest[1], rms[2], largest[2]);
  EXPECT_GT(rms[0], 0.75);
  EXPECT_LT(rms[0], 1.3);
  EXPECT_LT(largest[0], 4.0);
  EXPECT_LT(rms[1], 1.4);
  EXPECT_GT(rms[2], 2.0);
}

// The corners of `scene` as a camera whose recorded intrinsics are off by a factory-calibration
// error: fx +0.5 %, fy -0.4 %, cx +2 px, cy -1.5 px (the pixels stay those of the true camera).
std::vector<HandEyeCorners> WithRecordedIntrinsicsOff(const CornerScene& scene) {
  std::vector<HandEyeCorners> corners = scene.corners;
  for (HandEyeCorners& c : corners) {
    c.intrinsics.fx *= 1.005;
    c.intrinsics.fy *= 0.996;
    c.intrinsics.cx += 2.0;
    c.intrinsics.cy -= 1.5;
  }
  return corners;
}

Eigen::Vector4d PinholeOf(const Intrinsics& intrinsics) {
  return {intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy};
}

// Exact corners seen through recorded intrinsics that are off: with the intrinsics estimated the
// refinement recovers the true ones (1e-4 px, 1e-7 of fx) and X (1e-6 m, rad); without, X is
// biased.
TEST(HandEyeRefineTest, EstimatedIntrinsicsRecoverTheTrueCameraFromExactCorners) {
  std::mt19937_64 rng(5);
  const CornerScene scene = MakeCornerScene(rng, 15, 1e-9);
  const std::vector<HandEyeCorners> corners = WithRecordedIntrinsicsOff(scene);
  const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(initial.summary.success);
  HandEyeRefineOptions options;
  options.estimate_robot_errors = false;
  options.estimate_intrinsics = true;
  const HandEyeRefineResult refined =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  ASSERT_TRUE(refined.color_intrinsics.has_value());
  EXPECT_LT(
      (PinholeOf(*refined.color_intrinsics) - PinholeOf(scene.intrinsics)).cwiseAbs().maxCoeff(),
      1e-4);
  EXPECT_EQ(refined.color_intrinsics->width, 1280);
  EXPECT_THAT(refined.x, Rigid3dNear(scene.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_LT(refined.summary.reprojection_rms_px, 1e-5);
  EXPECT_TRUE(refined.summary.covariance_ok);
  EXPECT_GT(refined.color_intrinsics_std.minCoeff(), 0);

  options.estimate_intrinsics = false;
  const HandEyeRefineResult biased =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(biased.summary.success);
  EXPECT_FALSE(biased.color_intrinsics.has_value());
  EXPECT_GT(TranslationDistance(biased.x, scene.tcp_from_cam), 5e-4);
  EXPECT_GT(biased.summary.reprojection_rms_px, 0.3);
  std::printf("recorded intrinsics off: X off by %.3f mm without estimating them, %.1e with\n",
              TranslationDistance(biased.x, scene.tcp_from_cam) * 1e3,
              TranslationDistance(refined.x, scene.tcp_from_cam) * 1e3);
}

// Noisy corners (0.1 px) and robot poses (0.15 mm, 0.015 deg per axis), 30 poses, 8 trials: the
// estimated fx, fy, cx, cy lie within their reported standard deviations as normal errors do
// (normalised RMS 0.6-1.5, none beyond 4.5).
TEST(HandEyeRefineTest, EstimatedIntrinsicsAreWithinTheirStandardDeviations) {
  std::mt19937_64 rng(9);
  double sum = 0, largest = 0;
  int n = 0;
  Eigen::Vector4d std_sum = Eigen::Vector4d::Zero();
  constexpr int kTrials = 8;
  for (int trial = 0; trial < kTrials; ++trial) {
    const CornerScene scene = MakeCornerScene(rng, 30, 0.1, 0.00015, DegToRad(0.015));
    const std::vector<HandEyeCorners> corners = WithRecordedIntrinsicsOff(scene);
    const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
    ASSERT_TRUE(initial.summary.success);
    HandEyeRefineOptions options;
    options.estimate_intrinsics = true;
    const HandEyeRefineResult r = RefineHandEyeReprojection(scene.poses, corners, initial, options);
    ASSERT_TRUE(r.summary.success && r.summary.covariance_ok) << "trial " << trial;
    const Eigen::Vector4d z = (PinholeOf(*r.color_intrinsics) - PinholeOf(scene.intrinsics))
                                  .cwiseQuotient(r.color_intrinsics_std);
    sum += z.squaredNorm();
    largest = std::max(largest, z.cwiseAbs().maxCoeff());
    std_sum += r.color_intrinsics_std;
    n += 4;
  }
  const double rms = std::sqrt(sum / n);
  std::printf(
      "intrinsics: normalised error RMS %.2f (largest %.2f); mean std fx %.3f fy %.3f "
      "cx %.3f cy %.3f px\n",
      rms, largest, std_sum[0] / kTrials, std_sum[1] / kTrials, std_sum[2] / kTrials,
      std_sum[3] / kTrials);
  EXPECT_GT(rms, 0.6);
  EXPECT_LT(rms, 1.5);
  EXPECT_LT(largest, 4.5);
}

TEST(HandEyeRefineTest, EstimatingIntrinsicsNeedsOneCamera) {
  std::mt19937_64 rng(3);
  const CornerScene scene = MakeCornerScene(rng, 6, 0.1);
  const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
  HandEyeRefineOptions options;
  options.estimate_intrinsics = true;
  std::vector<HandEyeCorners> corners = scene.corners;
  corners[2].intrinsics.fx += 1;
  EXPECT_THROW(RefineHandEyeReprojection(scene.poses, corners, initial, options),
               std::invalid_argument);
  corners = scene.corners;
  corners[3].intrinsics.model = DistortionModel::kBrownConrady;
  corners[3].intrinsics.coeffs[0] = 0.1;
  EXPECT_THROW(RefineHandEyeReprojection(scene.poses, corners, initial, options),
               std::invalid_argument);
  // The lens, alone, is not estimated.
  options.estimate_intrinsics = false;
  options.estimate_distortion = true;
  EXPECT_THROW(RefineHandEyeReprojection(scene.poses, scene.corners, initial, options),
               std::invalid_argument);
}

Eigen::Vector4d LensOf(const Intrinsics& intrinsics) {
  return {intrinsics.coeffs[0], intrinsics.coeffs[1], intrinsics.coeffs[2], intrinsics.coeffs[3]};
}

// A D455-like colour camera, whose stream states its lens (inverse Brown-Conrady, the coefficients
// one such unit reports), with the pinhole part off: the lens is held as recorded and the true
// pinhole part and X are recovered from exact corners as for a distortion-free camera.
TEST(HandEyeRefineTest, EstimatedIntrinsicsKeepARecordedLens) {
  std::mt19937_64 rng(5);
  const Lens lens{DistortionModel::kInverseBrownConrady,
                  {-0.0565, 0.0682, 0.00037, 0.00069, -0.0218}};
  const CornerScene scene = MakeCornerScene(rng, 15, 1e-9, 0, 0, lens, 0.25);
  const std::vector<HandEyeCorners> corners = WithRecordedIntrinsicsOff(scene);
  const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(initial.summary.success);
  HandEyeRefineOptions options;
  options.estimate_robot_errors = false;
  options.estimate_intrinsics = true;
  const HandEyeRefineResult refined =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  ASSERT_TRUE(refined.color_intrinsics.has_value());
  EXPECT_LT(
      (PinholeOf(*refined.color_intrinsics) - PinholeOf(scene.intrinsics)).cwiseAbs().maxCoeff(),
      1e-4);
  EXPECT_EQ(refined.color_intrinsics->model, DistortionModel::kInverseBrownConrady);
  EXPECT_EQ(refined.color_intrinsics->coeffs, lens.coeffs);
  EXPECT_THAT(refined.x, Rigid3dNear(scene.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_LT(refined.summary.reprojection_rms_px, 1e-5);
  EXPECT_EQ(refined.color_distortion_std, (std::array<double, 5>{}));
}

// A rational lens of an Azure Kinect's size, recorded with its k1, k2, p1, p2 off: the refinement
// with the distortion estimated recovers them from exact corners (1e-6) and X, and holds k3..k6 as
// recorded (which here are the truth); with the lens not estimated, the recorded one is kept whole.
TEST(HandEyeRefineTest, ARationalLensIsRefinedWithK3ToK6Held) {
  std::mt19937_64 rng(8);
  const Lens lens{DistortionModel::kRationalPolynomial,
                  {0.5157, -2.6167, 0.0007, -0.0002, 1.5485, 0.3964, -2.4426, 1.4748}};
  const CornerScene scene = MakeCornerScene(rng, 20, 1e-9, 0, 0, lens, 0.25);
  std::vector<HandEyeCorners> corners = WithRecordedIntrinsicsOff(scene);
  for (HandEyeCorners& c : corners) {
    c.intrinsics.coeffs[0] += 0.01;
    c.intrinsics.coeffs[1] -= 0.02;
    c.intrinsics.coeffs[2] += 0.0003;
    ASSERT_TRUE(c.intrinsics.IsValid());
  }
  const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(initial.summary.success);
  HandEyeRefineOptions options;
  options.estimate_robot_errors = false;
  options.estimate_intrinsics = true;
  options.estimate_distortion = true;
  const HandEyeRefineResult refined =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  const Intrinsics& k = *refined.color_intrinsics;
  EXPECT_EQ(k.model, DistortionModel::kRationalPolynomial);
  EXPECT_LT((LensOf(k) - LensOf(scene.intrinsics)).cwiseAbs().maxCoeff(), 1e-6);
  for (int i = 4; i < kLensCoefficients; ++i) EXPECT_EQ(k.coeffs[i], lens.coeffs[i]) << i;
  EXPECT_LT((PinholeOf(k) - PinholeOf(scene.intrinsics)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_THAT(refined.x, Rigid3dNear(scene.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_LT(refined.summary.reprojection_rms_px, 1e-5);
  EXPECT_TRUE(refined.summary.covariance_ok);
  for (int i = 0; i < 4; ++i) EXPECT_GT(refined.color_distortion_std[i], 0) << i;
  EXPECT_EQ(refined.color_distortion_std[4], 0);

  options.estimate_distortion = false;
  const HandEyeRefineResult held =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(held.summary.success);
  EXPECT_EQ(held.color_intrinsics->coeffs, corners.front().intrinsics.coeffs);
  // The recorded lens is off: the corners no longer fit (measured 0.04 px against 1e-5).
  EXPECT_GT(held.summary.reprojection_rms_px, 0.01);
}

// A lens the recording does not state (as the D415's colour stream states zero coefficients),
// here stronger than a D415's so that exact corners pin it down: with the distortion estimated
// too the refinement recovers the lens (1e-6), the pinhole part (1e-4 px) and X (1e-6 m, rad);
// with the pinhole part alone it cannot fit the corners, and X is off.
TEST(HandEyeRefineTest, EstimatedDistortionRecoversAnUnstatedLensFromExactCorners) {
  std::mt19937_64 rng(6);
  const Lens lens{DistortionModel::kBrownConrady, {0.08, -0.15, 0.0005, -0.0003, 0}};
  const CornerScene scene = MakeCornerScene(rng, 20, 1e-9, 0, 0, lens, 0.25);
  std::vector<HandEyeCorners> corners = WithRecordedIntrinsicsOff(scene);
  for (HandEyeCorners& c : corners) {
    c.intrinsics.model = DistortionModel::kNone;
    c.intrinsics.coeffs = {};
  }
  const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(initial.summary.success);
  HandEyeRefineOptions options;
  options.estimate_robot_errors = false;
  options.estimate_intrinsics = true;
  options.estimate_distortion = true;
  const HandEyeRefineResult refined =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  ASSERT_TRUE(refined.color_intrinsics.has_value());
  const Intrinsics& k = *refined.color_intrinsics;
  EXPECT_EQ(k.model, DistortionModel::kBrownConrady);
  EXPECT_LT((LensOf(k) - LensOf(scene.intrinsics)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(k.coeffs[4], 0);  // k3 held
  EXPECT_LT((PinholeOf(k) - PinholeOf(scene.intrinsics)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_THAT(refined.x, Rigid3dNear(scene.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_LT(refined.summary.reprojection_rms_px, 1e-5);
  EXPECT_TRUE(refined.summary.covariance_ok);
  for (int i = 0; i < 4; ++i) EXPECT_GT(refined.color_distortion_std[i], 0) << i;
  EXPECT_EQ(refined.color_distortion_std[4], 0);

  options.estimate_distortion = false;
  const HandEyeRefineResult pinhole =
      RefineHandEyeReprojection(scene.poses, corners, initial, options);
  ASSERT_TRUE(pinhole.summary.success);
  EXPECT_EQ(pinhole.color_intrinsics->model, DistortionModel::kNone);
  EXPECT_GT(pinhole.summary.reprojection_rms_px, 0.3);
  EXPECT_GT(TranslationDistance(pinhole.x, scene.tcp_from_cam), 1e-4);
  std::printf(
      "unstated lens: X off by %.3f mm with the pinhole part estimated, %.1e with the lens; "
      "reprojection %.3f px against %.1e\n",
      TranslationDistance(pinhole.x, scene.tcp_from_cam) * 1e3,
      TranslationDistance(refined.x, scene.tcp_from_cam) * 1e3, pinhole.summary.reprojection_rms_px,
      refined.summary.reprojection_rms_px);
}

// Noisy corners (0.1 px) and robot poses, 30 poses, 8 trials, a D415-sized unstated lens (about
// 1 px at the image's corners): the estimated k1, k2, p1, p2 and pinhole part lie within their
// reported standard deviations as normal errors do (normalised RMS 0.6-1.5, none beyond 4.5).
TEST(HandEyeRefineTest, EstimatedDistortionIsWithinItsStandardDeviations) {
  std::mt19937_64 rng(10);
  const Lens lens{DistortionModel::kBrownConrady, {0.004, -0.006, 0.0002, -0.0001, 0}};
  double sum = 0, largest = 0;
  int n = 0;
  constexpr int kTrials = 8;
  for (int trial = 0; trial < kTrials; ++trial) {
    const CornerScene scene = MakeCornerScene(rng, 30, 0.1, 0.00015, DegToRad(0.015), lens, 0.25);
    std::vector<HandEyeCorners> corners = WithRecordedIntrinsicsOff(scene);
    for (HandEyeCorners& c : corners) c.intrinsics.coeffs = {};
    const HandEyeResult initial = SolveHandEye(scene.poses, HandEyeMethod::kHoraud);
    ASSERT_TRUE(initial.summary.success);
    HandEyeRefineOptions options;
    options.estimate_intrinsics = true;
    options.estimate_distortion = true;
    const HandEyeRefineResult r = RefineHandEyeReprojection(scene.poses, corners, initial, options);
    ASSERT_TRUE(r.summary.success && r.summary.covariance_ok) << "trial " << trial;
    const Intrinsics& k = *r.color_intrinsics;
    Eigen::Matrix<double, 8, 1> error, sigma;
    error << PinholeOf(k) - PinholeOf(scene.intrinsics), LensOf(k) - LensOf(scene.intrinsics);
    sigma << r.color_intrinsics_std, r.color_distortion_std[0], r.color_distortion_std[1],
        r.color_distortion_std[2], r.color_distortion_std[3];
    const Eigen::Matrix<double, 8, 1> z = error.cwiseQuotient(sigma);
    sum += z.squaredNorm();
    largest = std::max(largest, z.cwiseAbs().maxCoeff());
    n += 8;
  }
  const double rms = std::sqrt(sum / n);
  std::printf("intrinsics and lens: normalised error RMS %.2f (largest %.2f)\n", rms, largest);
  EXPECT_GT(rms, 0.6);
  EXPECT_LT(rms, 1.5);
  EXPECT_LT(largest, 4.5);
}

TEST(HandEyeRefineTest, FailsWithTooFewPosesAndRejectsBadSizes) {
  std::mt19937_64 rng(2);
  const HandEyeProblem problem =
      MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeInHand, 5, false);
  const HandEyeResult initial = SolveHandEye(problem.poses, HandEyeMethod::kHoraud);
  std::vector<HandEyeCorners> corners(problem.poses.size());  // no corners at all
  EXPECT_FALSE(RefineHandEyeReprojection(problem.poses, corners, initial).summary.success);
  corners.pop_back();
  EXPECT_THROW(RefineHandEyeReprojection(problem.poses, corners, initial), std::invalid_argument);
  const std::vector<HandEyePose> two(problem.poses.begin(), problem.poses.begin() + 2);
  EXPECT_FALSE(RefineHandEyePoses(two, initial).summary.success);
}

}  // namespace
}  // namespace rgbdcal
