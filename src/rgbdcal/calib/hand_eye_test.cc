#include "rgbdcal/calib/hand_eye.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/core/version.hpp>
#include <random>

#include "rgbdcal/calib/hand_eye_refine.h"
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

// OpenCV's regression test for opencv/opencv#24871 (Calib3d_CalibrateHandEye.regression_24871 in
// modules/calib3d/test/test_calibration_hand_eye.cpp, added by PR #24897 after 4.6; the numbers
// below are its data, OpenCV test data, Apache-2.0): four exact eye-in-hand poses whose relative
// rotations are large enough for the quaternion sign to matter. Its gripper2base is our
// base_from_tcp, target2cam our cam_from_target, and the expected cam2gripper (tcp_from_cam) is
// the 4x4 below; OpenCV's test wants every method within 1e-12 (Frobenius norm of the rotation
// matrix difference and norm of the translation difference).
struct Regression24871 {
  std::vector<HandEyePose> poses;
  Rigid3d tcp_from_cam;
  Eigen::Matrix3d tcp_r_cam;
};

Regression24871 MakeRegression24871() {
  Regression24871 data;
  data.tcp_r_cam << 0, 0, -1,  //
      1, 0, 0,                 //
      0, -1, 0;
  data.tcp_from_cam = Rigid3d(data.tcp_r_cam, Eigen::Vector3d(0.1, 0.2, 0.3));
  const auto pose = [](const Eigen::Matrix3d& r_target2cam, const Eigen::Vector3d& t_target2cam,
                       const Eigen::Matrix3d& r_gripper2base,
                       const Eigen::Vector3d& t_gripper2base) {
    HandEyePose p;
    p.base_from_tcp = Rigid3d(r_gripper2base, t_gripper2base);
    p.cam_from_target = Rigid3d(r_target2cam, t_target2cam);
    return p;
  };
  Eigen::Matrix3d rb, ra;
  rb << 0.04964505493834381, 0.5136826827431226, 0.8565427426404346,  //
      -0.3923117691818854, 0.7987004864191318, -0.4562554205214679,   //
      -0.9184916136152514, -0.3133809733274676, 0.2411752915926112;
  ra << -0.4143743581399177, -0.6105088815982459, -0.6749613298595637,  //
      -0.1598851232573451, -0.6812625208693498, 0.71436554019614,       //
      -0.895952364066927, 0.4039310376145889, 0.1846864320259794;
  data.poses.push_back(pose(rb, {-1.588728904724121, 0.07843752950429916, -1.002813339233398}, ra,
                            {-1.249274406461827, -1.916570771580279, 2.005069553422765}));
  rb << -0.3048000068139332, 0.6971848192711539, 0.6488684640388026,   //
      -0.9377589344241749, -0.3387497187353627, -0.07652979135179161,  //
      0.1664486009369332, -0.6318084803439735, 0.7570422097951847;
  ra << 0.7262439860936567, -0.201662933718935, -0.6571923111439066,  //
      -0.4640017362244384, -0.8491808316335328, -0.2521791108852766,  //
      -0.5072199339965884, 0.4880819361030014, -0.7102844234575628;
  data.poses.push_back(pose(rb, {-1.906493663787842, -0.07281044125556946, 0.6088893413543701}, ra,
                            {-0.7375172846804027, -2.579760910816792, 1.336561572270101}));
  rb << -0.590234879685801, -0.7051138289845309, -0.3929850823848928,  //
      0.6017371069678565, -0.7088332765096816, 0.3680595606834615,     //
      -0.5380847896941907, -0.01923211603859842, 0.8426712792141644;
  ra << 0.2541996332132083, 0.6186461729765909, 0.7434106934499181,  //
      0.2194912986375709, 0.711701808961156, -0.6673111005698995,    //
      -0.9419161938817396, 0.3328024155303503, 0.04512688689130734;
  data.poses.push_back(pose(rb, {-0.9809040427207947, -0.2707894444465637, -0.2577074766159058}, ra,
                            {-1.040123533893404, -0.1303773962721222, 1.068029475621886}));
  rb << 0.7643667483125168, -0.08523002870239212, 0.63912386614923,  //
      -0.2583463792779588, 0.8676987164647345, 0.424683512464778,    //
      -0.5907627462764713, -0.489729292214425, 0.6412211770980741;
  ra << 0.116348305340805, -0.9917998080681939, 0.0528792261688552,  //
      -0.2760629007224059, 0.01884966191381591, 0.9609547154213178,  //
      -0.9540714578526358, -0.1264034452126562, -0.2716060057313114;
  data.poses.push_back(pose(rb, {-1.58987033367157, -1.924914002418518, -0.3109001517295837}, ra,
                            {-2.551899142554571, -2.986937398237611, 1.317613923218308}));
  return data;
}

// OpenCV's two error measures.
double RotationMatrixError(const Rigid3d& x, const Eigen::Matrix3d& expected) {
  return (x.RotationMatrix() - expected).norm();
}

TEST(HandEyeTest, OpenCvRegression24871IsExact) {
  const Regression24871 data = MakeRegression24871();
  const HandEyeResult ours = SolveHandEye(data.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(ours.summary.success) << ours.summary.message;
  const double ours_r = RotationMatrixError(ours.x, data.tcp_r_cam);
  const double ours_t = (ours.x.translation - data.tcp_from_cam.translation).norm();
  EXPECT_LT(ours_r, 1e-12);
  EXPECT_LT(ours_t, 1e-12);
  std::printf("regression_24871: %-18s rotation %.2e translation %.2e m\n", "horaud", ours_r,
              ours_t);
  // The pose refinement started from it stays exact.
  const HandEyeRefineResult refined = RefineHandEyePoses(data.poses, ours);
  ASSERT_TRUE(refined.summary.success) << refined.summary.message;
  EXPECT_LT(RotationMatrixError(refined.x, data.tcp_r_cam), 1e-12);
  EXPECT_LT((refined.x.translation - data.tcp_from_cam.translation).norm(), 1e-12);
  std::printf("regression_24871: %-18s rotation %.2e translation %.2e m\n", "refined (poses)",
              RotationMatrixError(refined.x, data.tcp_r_cam),
              (refined.x.translation - data.tcp_from_cam.translation).norm());
  // OpenCV's methods. PARK (rotation logarithms) and ANDREFF (a linear system in the rotation
  // matrix) never see a quaternion sign and are exact in any version; TSAI, HORAUD and DANIILIDIS
  // are exact only with the fix (printed here, OpenCV 4.6's HORAUD failure asserted below).
  for (HandEyeMethod method : AllHandEyeMethods()) {
    if (method == HandEyeMethod::kHoraud) continue;
    const HandEyeResult r = SolveHandEye(data.poses, method);
    const double r_error = RotationMatrixError(r.x, data.tcp_r_cam);
    const double t_error = (r.x.translation - data.tcp_from_cam.translation).norm();
    std::printf("regression_24871: %-18s rotation %.2e translation %.2e m (%.1f deg off)%s\n",
                HandEyeMethodName(method), r_error, t_error,
                RadToDeg(RotationDistanceRad(r.x, data.tcp_from_cam)),
                r.summary.success ? "" : " (failed)");
    if (method == HandEyeMethod::kOpenCvPark || method == HandEyeMethod::kOpenCvAndreff) {
      ASSERT_TRUE(r.summary.success) << r.summary.message;
      EXPECT_LT(r_error, 1e-12) << HandEyeMethodName(method);
      EXPECT_LT(t_error, 1e-12) << HandEyeMethodName(method);
    }
  }
}

TEST(HandEyeTest, OpenCvRegression24871DefeatsOpenCv46Horaud) {
  if (!(CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR <= 6)) {
    GTEST_SKIP() << "OpenCV " << CV_VERSION << " carries the fix of opencv/opencv#24871";
  }
  const Regression24871 data = MakeRegression24871();
  const HandEyeResult opencv = SolveHandEye(data.poses, HandEyeMethod::kOpenCvHoraud);
  const HandEyeResult ours = SolveHandEye(data.poses, HandEyeMethod::kHoraud);
  ASSERT_TRUE(ours.summary.success) << ours.summary.message;
  EXPECT_THAT(ours.x, Rigid3dNear(data.tcp_from_cam, 1e-12, 1e-12));
  // OpenCV 4.6's HORAUD mixes quaternion signs here and is far off (or fails outright).
  if (opencv.summary.success) {
    EXPECT_GT(RadToDeg(RotationDistanceRad(opencv.x, data.tcp_from_cam)), 90.0)
        << opencv.x.ToString();
    EXPECT_GT(TranslationDistance(opencv.x, data.tcp_from_cam), 0.1) << opencv.x.ToString();
  }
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
