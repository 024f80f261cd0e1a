#include "rgbdcal/pipeline/hand_eye_dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "rgbdcal/calib/hand_eye_test_util.h"
#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string MatrixText(const Rigid3d& t) {
  const Eigen::Matrix4d m = t.ToMatrix();
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (int r = 0; r < 4; ++r) {
    out << (r ? "," : "") << "[";
    for (int c = 0; c < 4; ++c) out << (c ? "," : "") << m(r, c);
    out << "]";
  }
  return out.str() + "]";
}

std::string PairsText(const std::vector<HandEyePose>& poses, const std::string& configuration) {
  std::string text = "{\"configuration\": \"" + configuration + "\", \"pairs\": [";
  for (size_t i = 0; i < poses.size(); ++i) {
    text += std::string(i ? "," : "") +
            "{\"base_from_tcp\": " + MatrixText(poses[i].base_from_tcp) +
            ", \"cam_from_target\": " + MatrixText(poses[i].cam_from_target) + "}";
  }
  return text + "]}";
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseHandEyePairsJson(text, "pairs.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(HandEyePairsTest, ReadsPairsAndCalibrates) {
  std::mt19937_64 rng(9);
  const testing::HandEyeProblem problem =
      testing::MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeToHand, 8, false);
  const HandEyeData data =
      ParseHandEyePairsJson(PairsText(problem.poses, "eye_to_hand"), "pairs.json");
  EXPECT_EQ(data.configuration, HandEyeConfiguration::kEyeToHand);
  ASSERT_EQ(data.Poses().size(), 8u);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const HandEyeCalibration calibration = CalibrateHandEye(data, options);
  ASSERT_GE(calibration.best, 0);
  EXPECT_THAT(calibration.methods[0].x, Rigid3dNear(problem.x, 1e-9, 1e-9));
  ASSERT_TRUE(calibration.refined && calibration.refined->summary.success);
  EXPECT_THAT(calibration.refined->x, Rigid3dNear(problem.x, 1e-8, 1e-8));
  const nlohmann::json json = HandEyeCalibrationToJson(calibration, data);
  EXPECT_EQ(json["configuration"], "eye_to_hand");
  EXPECT_EQ(json["poses"], 8);
  EXPECT_TRUE(json["methods"]["horaud"].contains("base_from_cam"));
  EXPECT_TRUE(json["methods"]["refined"].contains("translation_std_mm"));
  EXPECT_TRUE(json["methods"].contains("tsai"));
  const std::string yaml = HandEyeCalibrationToYaml(calibration, data);
  EXPECT_THAT(yaml, HasSubstr("base_from_cam: {translation: ["));
}

// A result that does not fit its poses is called out even when only one method ran: here the
// robot's positions are read a thousand times too small (millimetres taken for metres).
TEST(HandEyePairsTest, AResultThatFitsThePosesBadlyIsWarnedAbout) {
  std::mt19937_64 rng(9);
  testing::HandEyeProblem problem =
      testing::MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeInHand, 10, false);
  auto warned = [](const HandEyeCalibration& calibration) {
    for (const std::string& w : calibration.warnings) {
      if (w.find("fits the poses badly") != std::string::npos) return w;
    }
    return std::string();
  };
  HandEyeCalibrationOptions one;
  one.methods = {HandEyeMethod::kHoraud};
  const HandEyeData exact =
      ParseHandEyePairsJson(PairsText(problem.poses, "eye_in_hand"), "pairs.json");
  EXPECT_EQ(warned(CalibrateHandEye(exact, one)), "");
  EXPECT_EQ(warned(CalibrateHandEye(exact)), "");
  for (HandEyePose& pose : problem.poses) pose.base_from_tcp.translation *= 1e-3;
  const HandEyeData shrunk =
      ParseHandEyePairsJson(PairsText(problem.poses, "eye_in_hand"), "pairs.json");
  const HandEyeCalibration alone = CalibrateHandEye(shrunk, one);
  ASSERT_GE(alone.best, 0);
  ASSERT_GT(alone.methods[0].residuals.translation_rms_mm, 10.0);
  EXPECT_THAT(warned(alone), HasSubstr("horaud fits the poses badly (AX=XB rms "));
  EXPECT_THAT(warned(alone), HasSubstr("--method all"));
  EXPECT_THAT(warned(CalibrateHandEye(shrunk)), HasSubstr("fits the poses badly"));
}

TEST(HandEyePairsTest, BadInputNamesTheProblem) {
  std::mt19937_64 rng(10);
  const testing::HandEyeProblem problem =
      testing::MakeHandEyeProblem(rng, HandEyeConfiguration::kEyeInHand, 4, false);
  const std::string good = PairsText(problem.poses, "eye_in_hand");
  EXPECT_EQ(ErrorOf(good), "no error");
  const std::vector<HandEyePose> two(problem.poses.begin(), problem.poses.begin() + 2);
  EXPECT_THAT(ErrorOf(PairsText(two, "eye_in_hand")), HasSubstr("at least 3 poses, got 2"));
  EXPECT_THAT(ErrorOf(PairsText(problem.poses, "hand_in_eye")), HasSubstr("configuration"));
  EXPECT_THAT(ErrorOf("{not json"), HasSubstr("invalid JSON"));
  // NaN is not JSON; Infinity neither; a huge number overflows to Inf.
  std::string nan = good;
  nan.replace(nan.find("[[") + 2, 1, "NaN,");
  EXPECT_THAT(ErrorOf(nan), HasSubstr("pairs.json"));
  std::string inf = good;
  inf.replace(inf.find("[[") + 2, 0, "1e999,");
  EXPECT_THAT(ErrorOf(inf), ::testing::AnyOf(HasSubstr("not finite"), HasSubstr("4 numbers"),
                                             HasSubstr("invalid JSON")));
  HandEyePose scaled = problem.poses[1];
  std::vector<HandEyePose> bad = problem.poses;
  std::string text = PairsText(bad, "eye_in_hand");
  // Scale pair 1's cam_from_target rotation: not rigid.
  Eigen::Matrix4d m = scaled.cam_from_target.ToMatrix();
  m.topLeftCorner<3, 3>() *= 1.01;
  std::ostringstream scaled_text;
  scaled_text.precision(17);
  scaled_text << "[";
  for (int r = 0; r < 4; ++r) {
    scaled_text << (r ? "," : "") << "[" << m(r, 0) << "," << m(r, 1) << "," << m(r, 2) << ","
                << m(r, 3) << "]";
  }
  scaled_text << "]";
  const std::string original = MatrixText(problem.poses[1].cam_from_target);
  text.replace(text.find(original), original.size(), scaled_text.str());
  EXPECT_THAT(ErrorOf(text), HasSubstr("pairs[1].cam_from_target: not a rigid transform"));
  // Finite but absurd: it would overflow the solvers (1e308 made the refinement print Ceres'
  // complaints and write a result of 1e306 m).
  std::vector<HandEyePose> far = problem.poses;
  far[2].base_from_tcp.translation.x() = 1e308;
  EXPECT_THAT(ErrorOf(PairsText(far, "eye_in_hand")),
              HasSubstr("pairs[2].base_from_tcp: the translation is beyond 1 km"));
  // Parallel lists of different lengths.
  const std::string a = MatrixText(problem.poses[0].base_from_tcp);
  const std::string b = MatrixText(problem.poses[0].cam_from_target);
  EXPECT_THAT(ErrorOf("{\"configuration\": \"eye_in_hand\", \"base_from_tcp\": [" + a + "," + a +
                      "," + a + "], \"cam_from_target\": [" + b + "," + b + "]}"),
              HasSubstr("mismatched counts: 3 base_from_tcp but 2 cam_from_target"));
  EXPECT_THAT(
      ErrorOf("{\"configuration\": \"eye_in_hand\", \"pairs\": [{\"base_from_tcp\": " + a + "}]}"),
      HasSubstr("pairs[0]: needs"));
  EXPECT_THAT(ErrorOf("{\"configuration\": \"eye_in_hand\", \"pairs\": [{\"base_from_tcp\": [[1]], "
                      "\"cam_from_target\": " +
                      b + "}, 1, 2]}"),
              HasSubstr("pairs[1]: needs"));
}

// The simulated hand-eye scenario at default noise, 30 poses, 1280x720, one frame per recording
// (the last frame is used; one keeps the simulation short). The refined tcp_from_cam must be
// within 0.3 mm and 0.03 deg of the truth and no worse than the best closed form, the one the
// pipeline picks by AX = XB residuals (and starts the refinement from); every method's error is
// printed (a closed form can be luckier than the refinement in one coordinate).
TEST(HandEyeDatasetTest, SimulatedScenario) {
  const fs::path dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_dataset_test";
  fs::remove_all(dir);
  sim::SimulateOptions simulate;
  simulate.scenario.scenario = "handeye";
  simulate.scenario.handeye_poses = 30;
  simulate.scenario.width = 1280;
  simulate.scenario.height = 720;
  simulate.frames = 1;
  simulate.progress.enabled = false;
  sim::SimulateDataset(simulate, dir);

  std::ifstream truth_file(dir / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(truth_file);
  const Rigid3d tcp_from_cam =
      RigidFromJson(truth["tcp_from_cam"], dir / "truth.json", "tcp_from_cam");

  const HandEyeData data = ReadHandEyeDataset(dir);
  ASSERT_GE(data.Poses().size(), 25u);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const HandEyeCalibration calibration = CalibrateHandEye(data, options);
  ASSERT_GE(calibration.best, 0);
  ASSERT_TRUE(calibration.refined && calibration.refined->summary.success)
      << calibration.refined->summary.message;
  double best_mm = 1e9, best_deg = 1e9;
  for (const HandEyeResult& r : calibration.methods) {
    const double mm = TranslationDistance(r.x, tcp_from_cam) * 1e3;
    const double deg = RadToDeg(RotationDistanceRad(r.x, tcp_from_cam));
    std::printf("  %-14s %8.3f mm %8.4f deg  (AX=XB rms %.3f mm %.4f deg)\n",
                HandEyeMethodKey(r.summary.method), mm, deg, r.residuals.translation_rms_mm,
                r.residuals.rotation_rms_deg);
    if (r.summary.success) {
      best_mm = std::min(best_mm, mm);
      best_deg = std::min(best_deg, deg);
    }
  }
  const HandEyeRefineResult& refined = *calibration.refined;
  const double mm = TranslationDistance(refined.x, tcp_from_cam) * 1e3;
  const double deg = RadToDeg(RotationDistanceRad(refined.x, tcp_from_cam));
  std::printf("  %-14s %8.3f mm %8.4f deg  (%.3f px; std %.3f %.3f %.3f mm, %.4f %.4f %.4f deg)\n",
              "refined", mm, deg, refined.summary.reprojection_rms_px,
              refined.translation_std_mm.x(), refined.translation_std_mm.y(),
              refined.translation_std_mm.z(), refined.rotation_std_deg.x(),
              refined.rotation_std_deg.y(), refined.rotation_std_deg.z());
  for (const std::string& w : calibration.warnings) std::printf("  warning: %s\n", w.c_str());
  if (std::getenv("RGBDCAL_HANDEYE_DEBUG")) {
    HandEyeData exact = data;
    for (HandEyeView& v : exact.views) {
      for (const auto& tv : truth["views"]) {
        if (tv["file"] == v.name)
          v.pose.base_from_tcp = RigidFromJson(tv["base_from_tcp"], "t", "b");
      }
    }
    const HandEyeCalibration c2 = CalibrateHandEye(exact, options);
    std::printf("  exact robot: horaud %.3f mm, refined %.3f mm %.4f deg %.3f px\n",
                TranslationDistance(c2.methods[0].x, tcp_from_cam) * 1e3,
                TranslationDistance(c2.refined->x, tcp_from_cam) * 1e3,
                RadToDeg(RotationDistanceRad(c2.refined->x, tcp_from_cam)),
                c2.refined->summary.final_rms);
  }
  EXPECT_LT(mm, 0.3);
  EXPECT_LT(deg, 0.03);
  const HandEyeResult& best = calibration.methods[static_cast<size_t>(calibration.best)];
  EXPECT_LE(mm, TranslationDistance(best.x, tcp_from_cam) * 1e3);
  EXPECT_LE(deg, RadToDeg(RotationDistanceRad(best.x, tcp_from_cam)));
  std::printf("  best closed form by residuals: %s; best by truth %.3f mm, %.4f deg\n",
              HandEyeMethodKey(best.summary.method), best_mm, best_deg);

  // A dataset's rgbdcal.yaml can name the written result instead of holding tcp_from_cam.
  WriteFileAtomically(dir / "handeye.yaml", HandEyeCalibrationToYaml(calibration, data));
  std::ifstream config_in(dir / "rgbdcal.yaml");
  std::string config_text, line;
  while (std::getline(config_in, line)) {
    if (line.rfind("tcp_from_cam:", 0) != 0) config_text += line + "\n";
  }
  config_in.close();
  WriteFileAtomically(dir / "rgbdcal.yaml", config_text + "tcp_from_cam: handeye.yaml\n");
  const DatasetConfig config = ReadDatasetConfig(dir);
  ASSERT_TRUE(config.tcp_from_cam.has_value());
  EXPECT_LT(TranslationDistance(*config.tcp_from_cam, refined.x), 1e-12);
  EXPECT_LT(RotationDistanceRad(*config.tcp_from_cam, refined.x), 1e-12);
  EXPECT_EQ(config.tcp_from_cam_file, dir / "handeye.yaml");
  // The budget's hand-eye sigmas: as rgbdcal.yaml states them (the simulator's), else the result's
  // own deviations (its largest axis).
  ASSERT_TRUE(config.uncertainty.handeye_m.has_value());
  EXPECT_DOUBLE_EQ(*config.uncertainty.handeye_m, 0.0004);
  std::string unstated;
  for (std::istringstream lines(config_text); std::getline(lines, line);) {
    if (line.rfind("uncertainty:", 0) != 0) unstated += line + "\n";
  }
  WriteFileAtomically(dir / "rgbdcal.yaml", unstated + "tcp_from_cam: handeye.yaml\n");
  const DatasetConfig from_result = ReadDatasetConfig(dir);
  ASSERT_TRUE(from_result.uncertainty.handeye_m && from_result.uncertainty.handeye_deg);
  EXPECT_DOUBLE_EQ(*from_result.uncertainty.handeye_m,
                   1e-3 * refined.translation_std_mm.maxCoeff());
  EXPECT_DOUBLE_EQ(*from_result.uncertainty.handeye_deg, refined.rotation_std_deg.maxCoeff());
  // A result without tcp_from_cam (eye-to-hand gives base_from_cam) or a missing one: errors.
  WriteFileAtomically(dir / "handeye.yaml", "configuration: eye_to_hand\nbase_from_cam: {}\n");
  EXPECT_THAT([&] { ReadDatasetConfig(dir); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("has no top-level tcp_from_cam")));
  fs::remove(dir / "handeye.yaml");
  EXPECT_THAT([&] { ReadDatasetConfig(dir); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("which is not a file")));
  fs::remove_all(dir);
}

// The refinement's robot-error priors follow the accuracy rgbdcal.yaml states. With an arm of 1 mm
// and 0.1 deg per axis (a cobot's class) the default prior (0.15 mm, 0.015 deg) trusts the poses
// too much: its standard deviations come out about 6x too small. Measured on seeds 1-4 (error over
// its standard deviation, norms): stated 1.64, 1.41, 1.21, 0.46; default 6.19, 8.61, 6.24, 5.66;
// the errors themselves are alike (mean 0.64 mm either way). The bundle takes these deviations as
// its hand-eye prior, so honest ones matter downstream.
TEST(HandEyeDatasetTest, TheStatedRobotAccuracyGivesHonestDeviations) {
  const fs::path dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_budget_test";
  fs::remove_all(dir);
  sim::SimulateOptions simulate;
  simulate.scenario.scenario = "handeye";
  simulate.scenario.robot.accuracy_sigma_m = 0.001;
  simulate.scenario.robot.accuracy_sigma_deg = 0.1;
  simulate.frames = 1;
  simulate.progress.enabled = false;
  sim::SimulateDataset(simulate, dir);
  std::ifstream truth_file(dir / "truth.json");
  const Rigid3d tcp_from_cam = RigidFromJson(nlohmann::json::parse(truth_file)["tcp_from_cam"],
                                             "truth.json", "tcp_from_cam");
  HandEyeCalibrationOptions options;
  options.refine = true;
  const auto calibrate = [&] {
    const HandEyeData data = ReadHandEyeDataset(dir);
    const HandEyeCalibration calibration = CalibrateHandEye(data, options);
    EXPECT_TRUE(calibration.refined && calibration.refined->summary.success);
    const HandEyeRefineResult& refined = *calibration.refined;
    const double error_mm = TranslationDistance(refined.x, tcp_from_cam) * 1e3;
    const double z = error_mm / refined.translation_std_mm.norm();
    EXPECT_DOUBLE_EQ(calibration.robot_prior_mm, data.robot_accuracy_m ? 1.0 : 0.15);
    EXPECT_DOUBLE_EQ(HandEyeCalibrationToJson(
                         calibration, data)["methods"]["refined"]["robot_prior"]["rotation_deg"]
                         .get<double>(),
                     data.robot_accuracy_m ? 0.1 : 0.015);
    std::printf("  robot accuracy %s: error %.3f mm, std %.3f mm, error / std %.2f\n",
                data.robot_accuracy_m ? "stated" : "default", error_mm,
                refined.translation_std_mm.norm(), z);
    return std::make_pair(data.robot_accuracy_m, z);
  };
  const auto [stated_m, stated_z] = calibrate();
  ASSERT_TRUE(stated_m.has_value());
  EXPECT_DOUBLE_EQ(*stated_m, 0.001);
  // The same folder with the uncertainty line left out.
  std::ifstream in(dir / "rgbdcal.yaml");
  std::string yaml;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("uncertainty:", 0) != 0) yaml += line + "\n";
  }
  in.close();
  WriteFileAtomically(dir / "rgbdcal.yaml", yaml);
  const auto [default_m, default_z] = calibrate();
  EXPECT_FALSE(default_m.has_value());
  EXPECT_LT(stated_z, 2.5);
  EXPECT_GT(default_z, 3.0);
  fs::remove_all(dir);
}

// Seed 3's hand-eye sequence, 20 poses at 848x480, one frame each, quietly.
sim::SimulateOptions SmallHandEyeSequence() {
  sim::SimulateOptions simulate;
  simulate.scenario.scenario = "handeye";
  simulate.scenario.seed = 3;
  simulate.scenario.handeye_poses = 20;
  simulate.scenario.width = 848;
  simulate.scenario.height = 480;
  simulate.frames = 1;
  simulate.progress.enabled = false;
  return simulate;
}

// A unit whose recorded colour intrinsics are off (the simulator's factory-calibration error,
// 0.5 % focal and 2 px principal point sigmas, colour only; seed 3 draws fx -0.6 %, fy +0.6 %,
// cx -1.7 px, cy +0.6 px at 848x480): the closed forms then fit the poses badly and the refined
// X is off by millimetres. With --intrinsics the refinement finds the true fx, fy, cx, cy (within
// four of its standard deviations and 0.5 px) and X within 0.3 mm; the written result, named by
// rgbdcal.yaml's color_intrinsics, replaces the recordings' intrinsics when the folder is read.
TEST(HandEyeDatasetTest, TheColourIntrinsicsAreEstimatedWhenTheFactoryCalibrationIsOff) {
  const fs::path dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_intrinsics_test";
  fs::remove_all(dir);
  sim::SimulateOptions simulate = SmallHandEyeSequence();
  simulate.scenario.calibration_focal_sigma = 0.005;
  simulate.scenario.calibration_center_sigma_px = 2;
  simulate.scenario.calibration_streams = "color";
  sim::SimulateDataset(simulate, dir);
  std::ifstream truth_file(dir / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(truth_file);
  const Rigid3d tcp_from_cam = RigidFromJson(truth["tcp_from_cam"], "truth.json", "tcp_from_cam");
  const Intrinsics true_color =
      IntrinsicsFromJson(truth["intrinsics"]["color"], "truth.json", "intrinsics.color");
  const Intrinsics recorded =
      IntrinsicsFromJson(truth["intrinsics"]["recorded_color"], "truth.json", "recorded_color");
  const Eigen::Vector4d truth_k(true_color.fx, true_color.fy, true_color.cx, true_color.cy);
  const Eigen::Vector4d recorded_k(recorded.fx, recorded.fy, recorded.cx, recorded.cy);
  ASSERT_GT((recorded_k - truth_k).cwiseAbs().maxCoeff(), 1.0);  // the unit is off

  const HandEyeData data = ReadHandEyeDataset(dir);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const HandEyeCalibration plain = CalibrateHandEye(data, options);
  ASSERT_TRUE(plain.refined && plain.refined->summary.success);
  EXPECT_FALSE(plain.refined->color_intrinsics.has_value());
  options.refine_options.estimate_intrinsics = true;
  const HandEyeCalibration calibration = CalibrateHandEye(data, options);
  ASSERT_TRUE(calibration.refined && calibration.refined->summary.success);
  const HandEyeRefineResult& refined = *calibration.refined;
  ASSERT_TRUE(refined.color_intrinsics.has_value());
  const Intrinsics& k = *refined.color_intrinsics;
  const Eigen::Vector4d error = Eigen::Vector4d(k.fx, k.fy, k.cx, k.cy) - truth_k;
  const double plain_mm = TranslationDistance(plain.refined->x, tcp_from_cam) * 1e3;
  const double mm = TranslationDistance(refined.x, tcp_from_cam) * 1e3;
  std::printf(
      "  recorded intrinsics off by [%.2f %.2f %.2f %.2f] px: X off %.3f mm; estimated: off by "
      "[%.3f %.3f %.3f %.3f] px (std [%.3f %.3f %.3f %.3f]), X off %.3f mm %.4f deg\n",
      recorded_k[0] - truth_k[0], recorded_k[1] - truth_k[1], recorded_k[2] - truth_k[2],
      recorded_k[3] - truth_k[3], plain_mm, error[0], error[1], error[2], error[3],
      refined.color_intrinsics_std[0], refined.color_intrinsics_std[1],
      refined.color_intrinsics_std[2], refined.color_intrinsics_std[3], mm,
      RadToDeg(RotationDistanceRad(refined.x, tcp_from_cam)));
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(error[i]), 4 * refined.color_intrinsics_std[i]) << i;
    EXPECT_LT(std::abs(error[i]), 0.5) << i;
  }
  EXPECT_GT(plain_mm, 1.0);
  EXPECT_LT(mm, 0.3);
  EXPECT_LT(RadToDeg(RotationDistanceRad(refined.x, tcp_from_cam)), 0.03);
  EXPECT_THAT(plain.warnings,
              ::testing::Contains(HasSubstr("and the colour intrinsics (--refine --intrinsics")));
  EXPECT_THAT(calibration.warnings,
              ::testing::Contains(HasSubstr(
                  "the recordings' colour intrinsics differ from the estimated ones: fx by -3.")));
  const nlohmann::json json = HandEyeCalibrationToJson(calibration, data);
  EXPECT_DOUBLE_EQ(json["methods"]["refined"]["color_intrinsics"]["fx"].get<double>(), k.fx);
  EXPECT_DOUBLE_EQ(json["methods"]["refined"]["recorded_color_intrinsics"]["cx"].get<double>(),
                   recorded.cx);
  EXPECT_GT(json["methods"]["refined"]["color_intrinsics_std_px"]["cy"].get<double>(), 0);

  // The result named by rgbdcal.yaml: its intrinsics replace the recordings'.
  WriteFileAtomically(dir / "handeye.yaml", HandEyeCalibrationToYaml(calibration, data));
  {
    std::ofstream config(dir / "rgbdcal.yaml", std::ios::app);
    config << "color_intrinsics: handeye.yaml\n";
  }
  const DatasetConfig config = ReadDatasetConfig(dir);
  ASSERT_TRUE(config.color_intrinsics.has_value());
  EXPECT_EQ(config.color_intrinsics_file, dir / "handeye.yaml");
  EXPECT_DOUBLE_EQ(config.color_intrinsics->fx, k.fx);
  EXPECT_DOUBLE_EQ(config.color_intrinsics->cy, k.cy);
  EXPECT_EQ(config.color_intrinsics->width, 848);
  const HandEyeData restated = ReadHandEyeDataset(dir);
  for (const HandEyeCorners& c : restated.Corners()) EXPECT_DOUBLE_EQ(c.intrinsics.cx, k.cx);
  // Re-read with them, the plain refinement needs no intrinsics of its own.
  options.refine_options.estimate_intrinsics = false;
  const HandEyeCalibration again = CalibrateHandEye(restated, options);
  ASSERT_TRUE(again.refined && again.refined->summary.success);
  EXPECT_LT(TranslationDistance(again.refined->x, tcp_from_cam) * 1e3, 0.3);
  // Views of different intrinsics (a focal length, or a lens): an error naming the folder.
  options.refine_options.estimate_intrinsics = true;
  HandEyeData distorted = restated;
  distorted.views[0].corners.intrinsics.model = DistortionModel::kBrownConrady;
  distorted.views[0].corners.intrinsics.coeffs[0] = 0.05;
  EXPECT_THAT([&] { CalibrateHandEye(distorted, options); },
              ::testing::ThrowsMessage<InputError>(HasSubstr(
                  "rgbdcal_handeye_intrinsics_test: the views state different colour intrinsics")));
  HandEyeData mixed = restated;
  mixed.views[1].corners.intrinsics.fx += 1;
  EXPECT_THAT([&] { CalibrateHandEye(mixed, options); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("different colour intrinsics")));
  fs::remove_all(dir);
}

// Whether the refined model fits (calib/model_fit.h): a unit whose colour intrinsics are only
// slightly off (0.1 % focal and 0.5 px sigmas) fits the poses well enough that the closed forms
// raise nothing, but its corners reproject worse than each pose alone fits them, and the refinement
// says so and how to mend it; with --intrinsics, and on the exact unit, nothing is refuted.
TEST(HandEyeDatasetTest, TheModelFitSaysWhenTheIntrinsicsAreSlightlyOff) {
  const fs::path exact_dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_fit_exact";
  const fs::path off_dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_fit_off";
  fs::remove_all(exact_dir);
  fs::remove_all(off_dir);
  sim::SimulateOptions simulate = SmallHandEyeSequence();
  sim::SimulateDataset(simulate, exact_dir);
  simulate.scenario.calibration_focal_sigma = 0.001;
  simulate.scenario.calibration_center_sigma_px = 0.5;
  simulate.scenario.calibration_streams = "color";
  sim::SimulateDataset(simulate, off_dir);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const auto fit_of = [&](const fs::path& dir) {
    const HandEyeData data = ReadHandEyeDataset(dir);
    HandEyeCalibration calibration = CalibrateHandEye(data, options);
    EXPECT_TRUE(calibration.model_fit.has_value());
    const nlohmann::json json = HandEyeCalibrationToJson(calibration, data);
    EXPECT_EQ(json["methods"]["refined"]["model_fit"]["refuted"].get<bool>(),
              calibration.model_fit && calibration.model_fit->refuted);
    return calibration;
  };
  const auto said = [](const HandEyeCalibration& calibration) {
    for (const std::string& warning : calibration.warnings) {
      if (warning.rfind("the refined model does not fit the data", 0) == 0) return warning;
    }
    return std::string();
  };
  const HandEyeCalibration exact = fit_of(exact_dir);
  ASSERT_TRUE(exact.model_fit && exact.model_fit->tested) << exact.model_fit->untested_why;
  // 20 poses: 6 parameters of their own each, robot corrections of 6 each, X and Y.
  EXPECT_EQ(exact.model_fit->dof, 6 * 20 + 6 * 20 - (12 + 6 * 20));
  EXPECT_FALSE(exact.model_fit->refuted);
  EXPECT_EQ(said(exact), "");

  const HandEyeCalibration off = fit_of(off_dir);
  ASSERT_TRUE(off.model_fit && off.model_fit->tested);
  std::printf(
      "  intrinsics slightly off: corners %.4f against the poses' own %.4f px, chi2 %.0f / "
      "%d; exact unit %.4f against %.4f px\n",
      off.model_fit->reprojection_rms_px, off.model_fit->views_rms_px, off.model_fit->chi2,
      off.model_fit->dof, exact.model_fit->reprojection_rms_px, exact.model_fit->views_rms_px);
  for (const std::string& warning : off.warnings) {
    EXPECT_THAT(warning, Not(HasSubstr("fits the poses badly"))) << warning;
  }
  EXPECT_TRUE(off.model_fit->refuted);
  EXPECT_TRUE(off.model_fit->misfit);
  EXPECT_THAT(said(off), HasSubstr("the colour intrinsics are likely off (--intrinsics estimates "
                                   "them)"));
  options.refine_options.estimate_intrinsics = true;
  const HandEyeCalibration mended = fit_of(off_dir);
  ASSERT_TRUE(mended.model_fit && mended.model_fit->tested);
  EXPECT_FALSE(mended.model_fit->refuted);
  // Each pose's own fit is through the estimate too: better than through the recorded ones, and
  // the refined corners as good as it.
  EXPECT_LT(mended.model_fit->views_rms_px, 0.9 * off.model_fit->views_rms_px);
  EXPECT_LT(mended.model_fit->reprojection_rms_px, 1.1 * mended.model_fit->views_rms_px);
  EXPECT_EQ(said(mended), "");
  fs::remove_all(exact_dir);
  fs::remove_all(off_dir);
}

// A colour lens the recordings do not state (`simulate --color-lens`, as a D415's stream states
// zero coefficients), here a stronger one than a D415's (k1 0.05, k2 -0.1: ~7 px at the image's
// corners): with the pinhole part alone estimated the refinement cannot fit the corners and X
// stays off (and it says so); with --distortion it recovers the lens (within four of its standard
// deviations) and X within 0.3 mm. The result written and named by rgbdcal.yaml carries the lens.
TEST(HandEyeDatasetTest, AnUnstatedLensIsEstimatedWithTheIntrinsics) {
  const fs::path dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_lens_test";
  fs::remove_all(dir);
  sim::SimulateOptions simulate = SmallHandEyeSequence();
  simulate.scenario.color_lens.coeffs = {0.05, -0.1, 0.0005, -0.0003, 0};
  sim::SimulateDataset(simulate, dir);
  std::ifstream truth_file(dir / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(truth_file);
  const Rigid3d tcp_from_cam = RigidFromJson(truth["tcp_from_cam"], "truth.json", "tcp_from_cam");
  const Intrinsics true_color =
      IntrinsicsFromJson(truth["intrinsics"]["color"], "truth.json", "intrinsics.color");
  ASSERT_TRUE(true_color.HasDistortion());

  const HandEyeData data = ReadHandEyeDataset(dir);
  ASSERT_FALSE(data.Corners().front().intrinsics.HasDistortion());  // the recording states none
  HandEyeCalibrationOptions options;
  options.refine = true;
  options.refine_options.estimate_intrinsics = true;
  const HandEyeCalibration pinhole = CalibrateHandEye(data, options);
  options.refine_options.estimate_distortion = true;
  const HandEyeCalibration lens = CalibrateHandEye(data, options);
  ASSERT_TRUE(pinhole.refined && pinhole.refined->summary.success);
  ASSERT_TRUE(lens.refined && lens.refined->summary.success);
  ASSERT_TRUE(lens.refined->color_intrinsics.has_value());
  const HandEyeRefineResult& r = *lens.refined;
  const Intrinsics& k = *r.color_intrinsics;
  const double pinhole_mm = TranslationDistance(pinhole.refined->x, tcp_from_cam) * 1e3;
  const double lens_mm = TranslationDistance(r.x, tcp_from_cam) * 1e3;
  std::printf(
      "  unstated lens: X off %.3f mm (pinhole part estimated, %.3f px RMS), %.3f mm with the lens "
      "(%.3f px); k1 %.4f +- %.4f (true %.4f), k2 %.4f +- %.4f (%.4f), p1 %.5f +- %.5f, p2 %.5f +- "
      "%.5f\n",
      pinhole_mm, pinhole.refined->summary.reprojection_rms_px, lens_mm,
      r.summary.reprojection_rms_px, k.coeffs[0], r.color_distortion_std[0], true_color.coeffs[0],
      k.coeffs[1], r.color_distortion_std[1], true_color.coeffs[1], k.coeffs[2],
      r.color_distortion_std[2], k.coeffs[3], r.color_distortion_std[3]);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(k.coeffs[i] - true_color.coeffs[i]), 4 * r.color_distortion_std[i]) << i;
  }
  EXPECT_EQ(k.model, true_color.model);
  EXPECT_LT(std::abs(k.fx - true_color.fx), 0.5);
  EXPECT_LT(std::abs(k.cx - true_color.cx), 0.5);
  EXPECT_GT(pinhole_mm, 1.0);
  EXPECT_LT(lens_mm, 0.3);
  EXPECT_LT(r.summary.reprojection_rms_px, 0.85 * pinhole.refined->summary.reprojection_rms_px);
  EXPECT_THAT(lens.warnings,
              ::testing::Contains(HasSubstr("colour intrinsics differ from the estimated ones: "
                                            "the lens by up to")));
  // The pinhole fit says what it missed; the one with the lens has nothing to add.
  EXPECT_THAT(pinhole.warnings,
              ::testing::Contains(HasSubstr("the corners show a lens the recordings do not state "
                                            "(up to ")));
  EXPECT_THAT(pinhole.warnings,
              ::testing::Contains(HasSubstr("do not use this result; add --distortion")));
  // ... and does not then advise using its intrinsics.
  EXPECT_THAT(pinhole.warnings,
              ::testing::Not(::testing::Contains(HasSubstr("to use the estimate"))));
  EXPECT_THAT(lens.warnings, ::testing::Not(::testing::Contains(HasSubstr("add --distortion"))));
  const nlohmann::json json = HandEyeCalibrationToJson(lens, data);
  EXPECT_GT(json["methods"]["refined"]["color_distortion_std"]["k2"].get<double>(), 0);
  EXPECT_EQ(json["methods"]["refined"]["color_distortion_std"]["k3"].get<double>(), 0);
  EXPECT_GT(json["methods"]["refined"]["lens_difference_px"].get<double>(), 1);

  WriteFileAtomically(dir / "handeye.yaml", HandEyeCalibrationToYaml(lens, data));
  std::ofstream(dir / "rgbdcal.yaml", std::ios::app) << "color_intrinsics: handeye.yaml\n";
  const DatasetConfig config = ReadDatasetConfig(dir);
  ASSERT_TRUE(config.color_intrinsics.has_value());
  EXPECT_EQ(config.color_intrinsics->coeffs, k.coeffs);
  EXPECT_EQ(config.color_intrinsics->model, k.model);
  fs::remove_all(dir);
}

// Eye-to-hand from a folder: the simulated camera stands still and the flange carries the board
// (rgbdcal.yaml says configuration: eye_to_hand); 20 poses at 848x480. The refined base_from_cam
// must be within 0.5 mm and 0.05 deg of the truth, and no worse than the best closed form.
TEST(HandEyeDatasetTest, EyeToHandFolder) {
  const fs::path dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_eye_to_hand_test";
  fs::remove_all(dir);
  sim::SimulateOptions simulate;
  simulate.scenario.scenario = "handeye";
  simulate.scenario.configuration = "eye_to_hand";
  simulate.scenario.handeye_poses = 20;
  simulate.scenario.width = 848;
  simulate.scenario.height = 480;
  simulate.frames = 1;
  simulate.progress.enabled = false;
  sim::SimulateDataset(simulate, dir);
  std::ifstream truth_file(dir / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(truth_file);
  ASSERT_EQ(truth["configuration"], "eye_to_hand");
  const Rigid3d base_from_cam =
      RigidFromJson(truth["base_from_cam"], dir / "truth.json", "base_from_cam");

  HandEyeDatasetOptions read;
  read.depth = true;  // for the depth residuals below
  const HandEyeData data = ReadHandEyeDataset(dir, read);
  EXPECT_EQ(data.configuration, HandEyeConfiguration::kEyeToHand);
  EXPECT_TRUE(data.has_depth);
  ASSERT_GE(data.Poses().size(), 18u);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const HandEyeCalibration calibration = CalibrateHandEye(data, options);
  ASSERT_GE(calibration.best, 0);
  ASSERT_TRUE(calibration.refined && calibration.refined->summary.success);
  const HandEyeResult& best = calibration.methods[static_cast<size_t>(calibration.best)];
  const double mm = TranslationDistance(calibration.refined->x, base_from_cam) * 1e3;
  const double deg = RadToDeg(RotationDistanceRad(calibration.refined->x, base_from_cam));
  std::printf("  eye-to-hand: refined %.3f mm %.4f deg; best closed form (%s) %.3f mm %.4f deg\n",
              mm, deg, HandEyeMethodKey(best.summary.method),
              TranslationDistance(best.x, base_from_cam) * 1e3,
              RadToDeg(RotationDistanceRad(best.x, base_from_cam)));
  EXPECT_LT(mm, 0.5);
  EXPECT_LT(deg, 0.05);
  EXPECT_LE(mm, TranslationDistance(best.x, base_from_cam) * 1e3);
  // With each corner's depth as well (and the depth scale estimated): as good, and the unit's
  // simulated depth-scale bias found within 0.2 %.
  options.refine_options.use_depth = true;
  const HandEyeCalibration with_depth = CalibrateHandEye(data, options);
  ASSERT_TRUE(with_depth.refined && with_depth.refined->summary.success);
  const HandEyeRefineSummary& depth_summary = with_depth.refined->summary;
  EXPECT_GT(depth_summary.depth_residuals, 500);
  const double depth_mm = TranslationDistance(with_depth.refined->x, base_from_cam) * 1e3;
  const double depth_deg = RadToDeg(RotationDistanceRad(with_depth.refined->x, base_from_cam));
  const double true_scale = 1 + truth["depth_scale_bias"].get<double>();
  std::printf("  with depth: %.3f mm %.4f deg, depth scale %.5f (truth %.5f), rms %.2f mm\n",
              depth_mm, depth_deg, depth_summary.depth_scale, true_scale,
              depth_summary.depth_rms_mm);
  EXPECT_LT(depth_mm, 0.5);
  EXPECT_LT(depth_deg, 0.05);
  EXPECT_NEAR(depth_summary.depth_scale, true_scale, 0.002);
  // The YAML result carries base_from_cam, not tcp_from_cam.
  const std::string yaml = HandEyeCalibrationToYaml(calibration, data);
  EXPECT_THAT(yaml, HasSubstr("base_from_cam:"));
  EXPECT_THAT(yaml, HasSubstr("configuration: eye_to_hand"));
  fs::remove_all(dir);
}

// A hand-eye folder of ROS camera-driver recordings whose robot poses are in their /tf (no robot
// pose files; here ROS 2 recordings in MCAP) gives the poses, and so the calibration, of ROS 1
// recordings with robtarget files: to the files' rounding.
TEST(HandEyeDatasetTest, RobotPosesFromTheRecordingsTf) {
  const fs::path files = fs::path(::testing::TempDir()) / "rgbdcal_handeye_files_test";
  const fs::path tf = fs::path(::testing::TempDir()) / "rgbdcal_handeye_tf_test";
  for (const bool from_tf : {false, true}) {
    fs::remove_all(from_tf ? tf : files);
    sim::SimulateOptions simulate = SmallHandEyeSequence();
    simulate.scenario.handeye_poses = 12;
    simulate.recording = from_tf ? sim::RecordingFormat::kRos2 : sim::RecordingFormat::kRos;
    simulate.robot_poses_from_tf = from_tf;
    sim::SimulateDataset(simulate, from_tf ? tf : files);
  }
  EXPECT_FALSE(fs::exists(tf / "handeye_0_1.txt"));
  const HandEyeData a = ReadHandEyeDataset(files);
  const HandEyeData b = ReadHandEyeDataset(tf);
  ASSERT_EQ(a.views.size(), 12u);
  ASSERT_EQ(b.views.size(), a.views.size());
  for (size_t i = 0; i < a.views.size(); ++i) {
    EXPECT_THAT(b.views[i].pose.base_from_tcp,
                Rigid3dNear(a.views[i].pose.base_from_tcp, 1e-8, 1e-6))
        << a.views[i].name;
  }
  const HandEyeCalibration ca = CalibrateHandEye(a, {});
  const HandEyeCalibration cb = CalibrateHandEye(b, {});
  ASSERT_GE(ca.best, 0);
  ASSERT_EQ(cb.best, ca.best);
  EXPECT_THAT(cb.methods[static_cast<size_t>(cb.best)].x,
              Rigid3dNear(ca.methods[static_cast<size_t>(ca.best)].x, 1e-6, 1e-5));
  fs::remove_all(files);
  fs::remove_all(tf);
}

// Real data: MoveIt Calibration's 50 eye-to-hand samples (tests/data/moveit/README.md). Its test
// expects base_from_cam at t = (0.659, -0.249, 0.830) m and Euler XYZ (0.230, -2.540, 1.950) rad,
// each within a relative 0.01 (Eigen isApprox): ~11.6 mm and, for the rotation, ~0.032 rad.
TEST(HandEyeDatasetTest, MoveItSamplesAgreeWithTheirAnswer) {
  const char* source = std::getenv("RGBDCAL_SOURCE_DIR");
  ASSERT_NE(source, nullptr);
  const fs::path file = fs::path(source) / "tests/data/moveit/pose_samples.json";
  std::ifstream in(file);
  const nlohmann::json samples = nlohmann::json::parse(in);
  ASSERT_EQ(samples.size(), 50u);
  nlohmann::json pairs = {{"configuration", "eye_to_hand"}, {"pairs", nlohmann::json::array()}};
  for (const auto& sample : samples) {
    pairs["pairs"].push_back({{"base_from_tcp", sample[0]}, {"cam_from_target", sample[1]}});
  }
  const HandEyeData data = ParseHandEyePairsJson(pairs.dump(), file);
  HandEyeCalibrationOptions options;
  options.refine = true;
  const HandEyeCalibration calibration = CalibrateHandEye(data, options);
  const Eigen::Vector3d t(0.659, -0.249, 0.830);
  const Eigen::Vector3d euler(0.230, -2.540, 1.950);
  const Rigid3d expected(Eigen::Quaterniond(Eigen::AngleAxisd(euler.x(), Eigen::Vector3d::UnitX()) *
                                            Eigen::AngleAxisd(euler.y(), Eigen::Vector3d::UnitY()) *
                                            Eigen::AngleAxisd(euler.z(), Eigen::Vector3d::UnitZ())),
                         t);
  const double max_translation_m = 0.01 * t.norm();
  const double max_rotation_rad = 0.01 * euler.norm();
  for (const HandEyeResult& r : calibration.methods) {
    std::printf("  %-14s %8.2f mm %7.3f deg from MoveIt's answer\n",
                HandEyeMethodKey(r.summary.method), TranslationDistance(r.x, expected) * 1e3,
                RadToDeg(RotationDistanceRad(r.x, expected)));
  }
  EXPECT_THAT(calibration.methods[0].x, Rigid3dNear(expected, max_rotation_rad, max_translation_m));
  ASSERT_TRUE(calibration.refined && calibration.refined->summary.success);
  EXPECT_THAT(calibration.refined->x, Rigid3dNear(expected, max_rotation_rad, max_translation_m));
  std::printf("  refined        %8.2f mm %7.3f deg\n",
              TranslationDistance(calibration.refined->x, expected) * 1e3,
              RadToDeg(RotationDistanceRad(calibration.refined->x, expected)));
}

TEST(HandEyeDatasetTest, MissingFilesAreInputErrors) {
  const fs::path dir = fs::path(::testing::TempDir()) / "rgbdcal_handeye_missing";
  fs::remove_all(dir);
  EXPECT_THROW(ReadHandEyeDataset(dir), InputError);
  fs::create_directories(dir);
  EXPECT_THROW(ReadHandEyeDataset(dir), InputError);  // no rgbdcal.yaml
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal
