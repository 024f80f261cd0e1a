#include "rgbdcal/calib/hand_eye.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/core/version.hpp>
#include <random>

#include "rgbdcal/calib/hand_eye_test_util.h"
#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

using testing::HandEyeProblem;
using testing::MakeHandEyeProblem;

// OpenCV's acceptance protocol for calibrateHandEye (its calib3d hand-eye test): 100 random trials
// of 10 poses; noise-free results exact to 1e-8 (rad, m); with noise on the target poses (0.002
// rad, 5 mm per axis) and on the robot poses (0.001 rad, 1 mm), every trial within 0.02 rad and
// 0.05 m. Run for both configurations. Our Horaud must pass every trial; OpenCV's methods'
// pass rates are printed for comparison.
class ProtocolTest : public ::testing::TestWithParam<HandEyeConfiguration> {};

TEST_P(ProtocolTest, HoraudPassesEveryTrial) {
  const HandEyeConfiguration configuration = GetParam();
  std::mt19937_64 rng(configuration == HandEyeConfiguration::kEyeInHand ? 24871 : 24897);
  HandEyeOptions options;
  options.configuration = configuration;
  const std::vector<HandEyeMethod> methods = AllHandEyeMethods();
  std::vector<int> exact(methods.size(), 0), within(methods.size(), 0);
  double worst_exact_rad = 0, worst_exact_m = 0, worst_noisy_rad = 0, worst_noisy_m = 0;
  constexpr int kTrials = 100;
  for (int trial = 0; trial < kTrials; ++trial) {
    const HandEyeProblem clean = MakeHandEyeProblem(rng, configuration, 10, /*noise=*/false);
    const HandEyeProblem noisy = MakeHandEyeProblem(rng, configuration, 10, /*noise=*/true);
    for (size_t m = 0; m < methods.size(); ++m) {
      const HandEyeResult a = SolveHandEye(clean.poses, methods[m], options);
      const HandEyeResult b = SolveHandEye(noisy.poses, methods[m], options);
      const double ra = RotationDistanceRad(a.x, clean.x), ta = TranslationDistance(a.x, clean.x);
      const double rb = RotationDistanceRad(b.x, noisy.x), tb = TranslationDistance(b.x, noisy.x);
      if (a.summary.success && ra <= 1e-8 && ta <= 1e-8) ++exact[m];
      if (b.summary.success && rb <= 0.02 && tb <= 0.05) ++within[m];
      if (methods[m] == HandEyeMethod::kHoraud) {
        ASSERT_TRUE(a.summary.success) << a.summary.message;
        ASSERT_TRUE(b.summary.success) << b.summary.message;
        EXPECT_THAT(a.x, Rigid3dNear(clean.x, 1e-8, 1e-8)) << "trial " << trial;
        EXPECT_THAT(b.x, Rigid3dNear(noisy.x, 0.02, 0.05)) << "trial " << trial;
        // Noise-free data are consistent: the AX = XB residuals vanish.
        EXPECT_LT(a.residuals.rotation_max_deg, 1e-6);
        EXPECT_LT(a.residuals.translation_max_mm, 1e-5);
        worst_exact_rad = std::max(worst_exact_rad, ra);
        worst_exact_m = std::max(worst_exact_m, ta);
        worst_noisy_rad = std::max(worst_noisy_rad, rb);
        worst_noisy_m = std::max(worst_noisy_m, tb);
      }
    }
  }
  std::printf("%s: horaud worst noise-free %.2e rad %.2e m, noisy %.2e rad %.2e m\n",
              HandEyeConfigurationName(configuration), worst_exact_rad, worst_exact_m,
              worst_noisy_rad, worst_noisy_m);
  for (size_t m = 0; m < methods.size(); ++m) {
    std::printf("  %-18s exact %3d/%d  noisy within 0.02 rad, 0.05 m %3d/%d\n",
                HandEyeMethodName(methods[m]), exact[m], kTrials, within[m], kTrials);
  }
}

INSTANTIATE_TEST_SUITE_P(Configurations, ProtocolTest,
                         ::testing::Values(HandEyeConfiguration::kEyeInHand,
                                           HandEyeConfiguration::kEyeToHand));

// Rotations over most of SO(3) make OpenCV 4.6 mix quaternion signs (opencv/opencv#24871): over
// 10 seeds per configuration its HORAUD is 180 deg off in some (seed 5 eye-in-hand among them) and
// its DANIILIDIS in most; our Horaud aligns the signs and is exact in every one.
TEST(HandEyeTest, HoraudIsExactWhereOpenCvHoraudMixesQuaternionSigns) {
  int opencv_horaud_wrong = 0, opencv_daniilidis_wrong = 0, cases = 0;
  for (HandEyeConfiguration configuration :
       {HandEyeConfiguration::kEyeInHand, HandEyeConfiguration::kEyeToHand}) {
    HandEyeOptions options;
    options.configuration = configuration;
    for (int seed = 0; seed < 10; ++seed) {
      std::mt19937_64 rng(seed);
      const HandEyeProblem problem = testing::MakeWideRotationProblem(rng, configuration, 10);
      const HandEyeResult ours = SolveHandEye(problem.poses, HandEyeMethod::kHoraud, options);
      ASSERT_TRUE(ours.summary.success) << ours.summary.message;
      EXPECT_THAT(ours.x, Rigid3dNear(problem.x, 1e-9, 1e-9)) << "seed " << seed;
      const HandEyeResult horaud =
          SolveHandEye(problem.poses, HandEyeMethod::kOpenCvHoraud, options);
      const HandEyeResult daniilidis =
          SolveHandEye(problem.poses, HandEyeMethod::kOpenCvDaniilidis, options);
      const bool horaud_wrong = RotationDistanceRad(horaud.x, problem.x) > DegToRad(1);
      opencv_horaud_wrong += horaud_wrong;
      opencv_daniilidis_wrong += RotationDistanceRad(daniilidis.x, problem.x) > DegToRad(1);
      ++cases;
      if (configuration == HandEyeConfiguration::kEyeInHand && seed == 5 && CV_VERSION_MAJOR == 4 &&
          CV_VERSION_MINOR <= 6) {
        // The documented failure of OpenCV 4.6 (a fixed OpenCV would be exact here).
        EXPECT_TRUE(horaud_wrong) << "OpenCV's HORAUD: " << horaud.x.ToString();
      }
    }
  }
  std::printf(
      "wide rotations: opencv_horaud wrong (> 1 deg) in %d/%d, opencv_daniilidis in %d/%d, "
      "ours in 0/%d\n",
      opencv_horaud_wrong, cases, opencv_daniilidis_wrong, cases, cases);
}

TEST(HandEyeTest, FailsWithFewerThanThreePoses) {
  std::mt19937_64 rng(1);
  HandEyeProblem problem = MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeInHand, 2, false);
  const HandEyeResult result = SolveHandEye(problem.poses, HandEyeMethod::kHoraud);
  EXPECT_FALSE(result.summary.success);
  EXPECT_THAT(result.summary.message, ::testing::HasSubstr("at least 3"));
}

TEST(HandEyeTest, WarnsAboutSingleAxisAndSmallRotations) {
  // Every pose rotates about the base z axis only.
  std::mt19937_64 rng(3);
  HandEyeProblem problem = MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeInHand, 6, false);
  const Rigid3d base_from_target =
      problem.poses[0].base_from_tcp * problem.x * problem.poses[0].cam_from_target;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    problem.poses[i].base_from_tcp =
        Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitZ())),
                Eigen::Vector3d(1, 0.1 * i, 0.5));
    problem.poses[i].cam_from_target =
        (problem.poses[i].base_from_tcp * problem.x).Inverse() * base_from_target;
  }
  std::vector<std::string> warnings = HandEyeMotionWarnings(problem.poses, {});
  EXPECT_THAT(warnings, ::testing::Contains(::testing::HasSubstr("well-separated")));
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    problem.poses[i].base_from_tcp.rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d(1, i, 0).normalized()));
    problem.poses[i].cam_from_target =
        (problem.poses[i].base_from_tcp * problem.x).Inverse() * base_from_target;
  }
  warnings = HandEyeMotionWarnings(problem.poses, {});
  EXPECT_THAT(warnings, ::testing::Contains(::testing::HasSubstr("small rotations")));
}

TEST(HandEyeTest, NamesThePoseThatDisagrees) {
  std::mt19937_64 rng(5);
  HandEyeProblem problem = MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeInHand, 12, false);
  for (size_t i = 0; i < problem.poses.size(); ++i) problem.poses[i].name = "p" + std::to_string(i);
  problem.poses[4].cam_from_target.translation += Eigen::Vector3d(0.03, 0, 0);
  const HandEyeResult result = SolveHandEye(problem.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(result.summary.success);
  const std::vector<std::string> warnings =
      HandEyeMotionWarnings(problem.poses, {}, &result.residuals);
  ASSERT_EQ(warnings.size(), 1u) << ::testing::PrintToString(warnings);
  EXPECT_THAT(warnings[0], ::testing::HasSubstr("pose p4 disagrees"));
}

TEST(HandEyeTest, NamesRoundTrip) {
  for (HandEyeMethod method : AllHandEyeMethods()) {
    EXPECT_EQ(ParseHandEyeMethod(HandEyeMethodName(method)), method);
  }
  EXPECT_EQ(ParseHandEyeConfiguration("eye_to_hand"), HandEyeConfiguration::kEyeToHand);
  EXPECT_FALSE(ParseHandEyeMethod("nope").has_value());
}

}  // namespace
}  // namespace rgbdcal
