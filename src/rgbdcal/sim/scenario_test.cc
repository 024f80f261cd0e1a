#include "rgbdcal/sim/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/sim/renderer.h"
#include "rgbdcal/util/error.h"

#include <Eigen/Eigenvalues>

namespace rgbdcal::sim {
namespace {

ScenarioOptions Options(const std::string& name) {
  ScenarioOptions options;
  options.scenario = name;
  options.sets = 3;
  return options;
}

// Which boards a camera sees, decided by the geometry alone: a board counts as seen when its
// printed side faces the camera and every marker corner projects inside the colour image,
// unoccluded (the rendered surface at the corner's pixel is that board's plate and at the corner's
// depth).
std::vector<int> BoardsSeen(const Scenario& scenario, const ScenarioView& view) {
  const Intrinsics& intrinsics = scenario.camera.color_intrinsics;
  const GeometryBuffer rendered =
      RenderGeometry(scenario.scene, intrinsics, view.base_from_cam_true);
  const Rigid3d cam_from_base = view.base_from_cam_true.Inverse();
  std::vector<int> seen;
  for (size_t b = 0; b < scenario.rig_true.boards.size(); ++b) {
    const BoardSpec& board = scenario.rig_true.boards[b];
    bool all = true;
    for (int label = board.first_marker_id * 4; label < board.EndMarkerId() * 4 && all; ++label) {
      const Eigen::Vector3d x_in_cam =
          cam_from_base * (scenario.base_from_rig *
                           scenario.rig_true.MarkerCornerInRig(static_cast<int>(b), label));
      const Eigen::Vector2d pixel = intrinsics.Project(x_in_cam);
      if (!(x_in_cam.z() > 0) || !intrinsics.Contains(pixel)) {
        all = false;
        break;
      }
      const int u = static_cast<int>(std::lround(pixel.x())),
                v = static_cast<int>(std::lround(pixel.y()));
      const int surface = rendered.surface(v, u);
      all = surface >= 0 &&
            scenario.scene.rectangles[static_cast<size_t>(surface)].name == "board:" + board.name &&
            std::abs(rendered.z_m(v, u) - x_in_cam.z()) < 0.01;
    }
    if (all) seen.push_back(static_cast<int>(b));
  }
  return seen;
}

// Over many seeds: each seed builds the rig with another build error, and none may hide a face
// (a rig body only 3 mm inside the plates once covered the top plate at seed 5; the double-sided
// board's back print, tilted freely, crossed the front one at seeds 2, 3 and 6).
TEST(Scenario, CuboidCamerasSeeThePapersFacesByProjection) {
  // Paper table: 0, 1 front; 2, 3 top; 4, 5 back.
  const std::vector<std::string> expected = {"front", "front", "top", "top", "back", "back"};
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    ScenarioOptions options = Options("paper-cuboid");
    options.seed = seed;
    options.sets = seed == 1 ? 3 : 1;
    const Scenario scenario = BuildScenario(options);
    ASSERT_EQ(scenario.rig_true.boards.size(), 3u);
    ASSERT_EQ(scenario.views.size(), 6u * static_cast<size_t>(options.sets));
    for (const ScenarioView& view : scenario.views) {
      const std::vector<int> seen = BoardsSeen(scenario, view);
      // Seed 1 (the demo's): exactly the paper's face. Other seeds' poses may also show a second
      // face whole (the rig's camera -> board assignment then says which one is meant).
      if (seed == 1) {
        ASSERT_EQ(seen.size(), 1u) << "camera " << view.camera << " take " << view.take;
      }
      std::vector<std::string> names;
      for (int b : seen) names.push_back(scenario.rig_true.boards[static_cast<size_t>(b)].name);
      EXPECT_THAT(names, ::testing::Contains(expected[static_cast<size_t>(view.camera)]))
          << "seed " << seed << " camera " << view.camera << " take " << view.take;
    }
  }
}

TEST(Scenario, CuboidPositionsAreWhereThePaperPutsThem) {
  const Scenario scenario = BuildScenario(Options("paper-cuboid"));
  const Eigen::Vector3d rig_centre = scenario.base_from_rig * Eigen::Vector3d(0.14, 0.09, 0.1);
  for (const ScenarioView& view : scenario.views) {
    const BoardSpec& board = scenario.rig_true.boards[static_cast<size_t>(view.board)];
    const Rigid3d base_from_board = scenario.base_from_rig * board.rig_from_board;
    const Eigen::Vector3d centre =
        base_from_board * Eigen::Vector3d(board.width() / 2, board.height() / 2, 0);
    const Eigen::Vector3d normal = base_from_board.rotation * -Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d eye = view.base_from_cam_true.translation;
    // About 1 m from its face and 15-35 deg off its normal.
    EXPECT_NEAR((eye - centre).norm(), 1.0, 0.06) << view.camera;
    const double off_normal = RadToDeg(std::acos(normal.dot((eye - centre).normalized())));
    EXPECT_GE(off_normal, 15) << view.camera;
    EXPECT_LE(off_normal, 35) << view.camera;
    // Left (-y) for 0, 1; up for 2, 3; right (+y) for 4, 5; "Front" cameras at +x of their face.
    const Eigen::Vector3d offset = eye - rig_centre;
    if (view.camera <= 1) {
      EXPECT_LT(offset.y(), -0.5) << view.camera;
    }
    if (view.camera == 2 || view.camera == 3) {
      EXPECT_GT(offset.z(), 0.5) << view.camera;
    }
    if (view.camera >= 4) {
      EXPECT_GT(offset.y(), 0.5) << view.camera;
    }
    const bool front = view.camera == 0 || view.camera == 3 || view.camera == 4;
    EXPECT_EQ((eye - centre).x() > 0, front) << view.camera;
  }
}

// --cell shared: the robot visits the same six positions for both rigs, and the double-sided pair,
// tilted where the cuboid stood, is seen more steeply (36-45 deg) than the cuboid's faces.
TEST(Scenario, SharedCellVisitsTheSamePositionsForBothRigs) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    ScenarioOptions options = Options("paper-cuboid");
    options.seed = seed;
    options.sets = 1;
    options.cell = "shared";
    const Scenario cuboid = BuildScenario(options);
    options.scenario = "paper-double-sided";
    const Scenario pair = BuildScenario(options);
    ASSERT_EQ(cuboid.views.size(), 6u);
    ASSERT_EQ(pair.views.size(), 6u);
    const std::vector<std::string> faces = {"front", "front", "top", "top", "back", "back"};
    for (size_t i = 0; i < 6; ++i) {
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " camera " << i);
      EXPECT_THAT(pair.views[i].base_from_tcp_reported,
                  Rigid3dNear(cuboid.views[i].base_from_tcp_reported, 1e-12, 1e-12));
      for (const auto& [scenario, expected, min_deg, max_deg] :
           {std::tuple{&cuboid, faces[i], 15.0, 35.0},
            std::tuple{&pair, std::string(i < 4 ? "front" : "back"), 35.0, 46.0}}) {
        const ScenarioView& view = scenario->views[i];
        const std::vector<int> seen = BoardsSeen(*scenario, view);
        ASSERT_EQ(seen.size(), 1u);
        EXPECT_EQ(scenario->rig_true.boards[static_cast<size_t>(seen[0])].name, expected);
        const BoardSpec& board = scenario->rig_true.boards[static_cast<size_t>(view.board)];
        const Rigid3d base_from_board = scenario->base_from_rig * board.rig_from_board;
        const Eigen::Vector3d centre =
            base_from_board * Eigen::Vector3d(board.width() / 2, board.height() / 2, 0);
        const Eigen::Vector3d normal = base_from_board.rotation * -Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d ray = view.base_from_cam_true.translation - centre;
        const double off_normal = RadToDeg(std::acos(normal.dot(ray.normalized())));
        EXPECT_GE(off_normal, min_deg) << expected;
        EXPECT_LE(off_normal, max_deg) << expected;
      }
    }
  }
  ScenarioOptions bad = Options("paper-cuboid");
  bad.cell = "mixed";
  EXPECT_THROW(BuildScenario(bad), InputError);
}

TEST(Scenario, DoubleSidedCamerasSeeFrontThenBack) {
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    ScenarioOptions options = Options("paper-double-sided");
    options.seed = seed;
    options.sets = 1;
    const Scenario scenario = BuildScenario(options);
    // The back print lies flat on the front one's back, 1.2 mm away, whatever its build error.
    const Rigid3d front_from_back = scenario.rig_true.boards[0].rig_from_board.Inverse() *
                                    scenario.rig_true.boards[1].rig_from_board;
    const BoardSpec& back = scenario.rig_true.boards[1];
    for (double x : {0.0, back.width()}) {
      for (double y : {0.0, back.height()}) {
        EXPECT_NEAR(std::abs((front_from_back * Eigen::Vector3d(x, y, 0)).z()), 0.0012, 1e-9)
            << "seed " << seed;
      }
    }
    for (const ScenarioView& view : scenario.views) {
      const std::vector<int> seen = BoardsSeen(scenario, view);
      ASSERT_EQ(seen.size(), 1u) << "seed " << seed << " camera " << view.camera;
      EXPECT_EQ(scenario.rig_true.boards[static_cast<size_t>(seen[0])].name,
                view.camera <= 3 ? "front" : "back")
          << "seed " << seed << " camera " << view.camera;
    }
  }
}

TEST(Scenario, TruthIsConsistentAndRobotErrorsAreSmall) {
  const Scenario scenario = BuildScenario(Options("paper-cuboid"));
  EXPECT_THAT(scenario.tcp_from_cam_true, Rigid3dNear(PaperTcpFromCam(), 0, 0));
  // The hand-eye estimate is close to, but not, the truth.
  const double handeye_error_m =
      TranslationDistance(scenario.tcp_from_cam_estimate, scenario.tcp_from_cam_true);
  EXPECT_GT(handeye_error_m, 1e-6);
  EXPECT_LT(handeye_error_m, 0.003);
  for (const ScenarioView& view : scenario.views) {
    EXPECT_THAT(view.base_from_cam_true,
                Rigid3dNear(view.base_from_tcp_true * scenario.tcp_from_cam_true, 1e-12, 1e-12));
    // Reported vs true TCP: a few tenths of a millimetre and hundredths of a degree.
    EXPECT_LT(TranslationDistance(view.base_from_tcp_reported, view.base_from_tcp_true), 0.0015);
    EXPECT_LT(RadToDeg(RotationDistanceRad(view.base_from_tcp_reported, view.base_from_tcp_true)),
              0.1);
  }
  // The as-built faces differ from the rig file's by about a millimetre; the front is exact.
  EXPECT_THAT(scenario.rig_true.boards[0].rig_from_board,
              Rigid3dNear(scenario.rig_nominal.boards[0].rig_from_board, 0, 0));
  for (size_t b = 1; b < 3; ++b) {
    const double error = TranslationDistance(scenario.rig_true.boards[b].rig_from_board,
                                             scenario.rig_nominal.boards[b].rig_from_board);
    EXPECT_GT(error, 1e-5);
    EXPECT_LT(error, 0.004);
  }
}

TEST(Scenario, HandEyePosesAreSpreadAndSeeTheBoard) {
  ScenarioOptions options = Options("handeye");
  const Scenario scenario = BuildScenario(options);
  ASSERT_EQ(scenario.views.size(), 30u);
  std::vector<Eigen::Vector3d> axes;
  for (size_t i = 0; i < scenario.views.size(); ++i) {
    EXPECT_EQ(scenario.views[i].camera, 0);
    EXPECT_EQ(scenario.views[i].take, static_cast<int>(i) + 1);
    EXPECT_EQ(BoardsSeen(scenario, scenario.views[i]).size(), 1u) << i;
    for (size_t j = 0; j < i; ++j) {
      EXPECT_GE(RadToDeg(RotationDistanceRad(scenario.views[i].base_from_cam_true,
                                             scenario.views[j].base_from_cam_true)),
                19.5);
    }
    if (i > 0) {
      const Eigen::AngleAxisd relative((scenario.views[i - 1].base_from_tcp_true.Inverse() *
                                        scenario.views[i].base_from_tcp_true)
                                           .rotation);
      axes.push_back(relative.axis());
    }
  }
  // Relative rotation axes are well spread: their scatter matrix has no small eigenvalue.
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& axis : axes) scatter += axis * axis.transpose();
  const Eigen::Vector3d eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();
  EXPECT_GT(eigenvalues.minCoeff() / eigenvalues.maxCoeff(), 0.1);
}

TEST(Scenario, SameSeedSameScenarioOtherSeedOther) {
  const Scenario a = BuildScenario(Options("paper-cuboid"));
  const Scenario b = BuildScenario(Options("paper-cuboid"));
  ScenarioOptions other = Options("paper-cuboid");
  other.seed = 2;
  const Scenario c = BuildScenario(other);
  EXPECT_THAT(a.views[7].base_from_tcp_true, Rigid3dNear(b.views[7].base_from_tcp_true, 0, 0));
  EXPECT_GT(TranslationDistance(a.views[7].base_from_tcp_true, c.views[7].base_from_tcp_true), 0);
}

// A depth stream of another size (848x480 under 1280x720 colour) changes the depth intrinsics only:
// the same field of view (focal length with the width), the same unit otherwise.
TEST(Scenario, DepthOfAnotherSizeScalesOnlyTheDepthIntrinsics) {
  const Scenario same = BuildScenario(Options("paper-cuboid"));
  ScenarioOptions options = Options("paper-cuboid");
  options.depth_width = 848;
  options.depth_height = 480;
  const Scenario other = BuildScenario(options);
  const Intrinsics& depth = other.camera.depth_intrinsics;
  EXPECT_EQ(depth.width, 848);
  EXPECT_EQ(depth.height, 480);
  EXPECT_NEAR(depth.fx, same.camera.depth_intrinsics.fx * 848 / 1280, 1e-9);
  EXPECT_NEAR(depth.fy, depth.fx, 1e-12);
  // The principal point keeps its offset from the centre, in units of the width.
  EXPECT_NEAR(depth.cx - 847 / 2.0, (same.camera.depth_intrinsics.cx - 1279 / 2.0) * 848 / 1280,
              1e-9);
  EXPECT_NEAR(depth.cy - 479 / 2.0, (same.camera.depth_intrinsics.cy - 719 / 2.0) * 848 / 1280,
              1e-9);
  // The half-angle of view is the same to 0.1 %: the streams still cover one another.
  EXPECT_NEAR(std::atan(depth.width / 2.0 / depth.fx),
              std::atan(same.camera.depth_intrinsics.width / 2.0 / same.camera.depth_intrinsics.fx),
              1e-3);
  const Intrinsics& color = other.camera.color_intrinsics;
  EXPECT_EQ(color.width, 1280);
  EXPECT_EQ(color.fx, same.camera.color_intrinsics.fx);
  EXPECT_EQ(color.cx, same.camera.color_intrinsics.cx);
  EXPECT_THAT(other.camera.color_from_depth, Rigid3dNear(same.camera.color_from_depth, 0, 0));
  EXPECT_EQ(other.camera.depth_scale_bias, same.camera.depth_scale_bias);
  ASSERT_EQ(other.views.size(), same.views.size());
  EXPECT_THAT(other.views[7].base_from_tcp_true,
              Rigid3dNear(same.views[7].base_from_tcp_true, 0, 0));
  // Zero means "as --size"; one of the two alone, or out of range, is an error.
  options.depth_height = 0;
  EXPECT_THROW(options.Check(), InputError);
  options.depth_width = 100;
  options.depth_height = 80;
  EXPECT_THROW(options.Check(), InputError);
  options.depth_width = -848;
  options.depth_height = 480;
  EXPECT_THROW(options.Check(), InputError);
}

// The factory-calibration error lands on the streams named, with the same draws whichever.
TEST(Scenario, CalibrationErrorsLandOnTheStreamsNamed) {
  ScenarioOptions options = Options("paper-cuboid");
  options.calibration_focal_sigma = 0.005;
  options.calibration_center_sigma_px = 2;
  const Scenario both = BuildScenario(options);
  options.calibration_streams = "color";
  const Scenario color = BuildScenario(options);
  options.calibration_streams = "depth";
  const Scenario depth = BuildScenario(options);
  const auto pinhole = [](const Intrinsics& k) { return Eigen::Vector4d(k.fx, k.fy, k.cx, k.cy); };
  const Eigen::Vector4d exact_color = pinhole(both.camera.color_intrinsics);
  const Eigen::Vector4d exact_depth = pinhole(both.camera.depth_intrinsics);
  EXPECT_GT((pinhole(both.calibration.color_intrinsics) - exact_color).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_GT((pinhole(both.calibration.depth_intrinsics) - exact_depth).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_EQ(pinhole(color.calibration.color_intrinsics),
            pinhole(both.calibration.color_intrinsics));
  EXPECT_EQ(pinhole(color.calibration.depth_intrinsics), exact_depth);
  EXPECT_EQ(pinhole(depth.calibration.depth_intrinsics),
            pinhole(both.calibration.depth_intrinsics));
  EXPECT_EQ(pinhole(depth.calibration.color_intrinsics), exact_color);
  options.calibration_streams = "infrared";
  EXPECT_THROW(options.Check(), InputError);
}

// Fixed cameras are six units: each its own factory calibration (camera 0 the cell's, so that a
// robot cell's draws stay what they were), on the streams named; the true geometry is shared.
TEST(Scenario, FixedCamerasEachHaveTheirOwnFactoryCalibration) {
  ScenarioOptions options = Options("paper-cuboid");
  options.calibration_focal_sigma = 0.005;
  options.calibration_center_sigma_px = 2;
  options.calibration_streams = "color";
  const Scenario robot = BuildScenario(options);
  EXPECT_TRUE(robot.calibration_of_camera.empty());
  options.fixed_cameras = true;
  const Scenario fixed = BuildScenario(options);
  const auto pinhole = [](const Intrinsics& k) { return Eigen::Vector4d(k.fx, k.fy, k.cx, k.cy); };
  EXPECT_EQ(pinhole(fixed.CalibrationOf(0).color_intrinsics),
            pinhole(robot.calibration.color_intrinsics));
  ASSERT_EQ(fixed.calibration_of_camera.size(), 5u);
  std::set<double> focal_lengths;
  for (int camera = 0; camera < 6; ++camera) {
    const SimCalibration& own = fixed.CalibrationOf(camera);
    focal_lengths.insert(own.color_intrinsics.fx);
    EXPECT_GT((pinhole(own.color_intrinsics) - pinhole(fixed.camera.color_intrinsics))
                  .cwiseAbs()
                  .maxCoeff(),
              0.01)
        << camera;
    EXPECT_EQ(pinhole(own.depth_intrinsics), pinhole(fixed.camera.depth_intrinsics)) << camera;
  }
  EXPECT_EQ(focal_lengths.size(), 6u);
}

// The colour lens is the true camera's; the recordings state it only when told (a D415's colour
// stream states zero coefficients), and the rest of the scenario is the same draw either way.
TEST(Scenario, TheColourLensIsTheCamerasAndStatedOnlyWhenRecorded) {
  ScenarioOptions options = Options("handeye");
  const Scenario plain = BuildScenario(options);
  options.color_lens.coeffs = {0.05, -0.1, 0.0005, -0.0003, 0};
  const Scenario unstated = BuildScenario(options);
  options.color_lens.recorded = true;
  const Scenario stated = BuildScenario(options);
  EXPECT_FALSE(plain.camera.color_intrinsics.HasDistortion());
  EXPECT_EQ(unstated.camera.color_intrinsics.coeffs, options.color_lens.coeffs);
  EXPECT_FALSE(unstated.calibration.color_intrinsics.HasDistortion());
  EXPECT_EQ(stated.calibration.color_intrinsics.coeffs, options.color_lens.coeffs);
  EXPECT_FALSE(stated.camera.depth_intrinsics.HasDistortion());
  EXPECT_TRUE(unstated.tcp_from_cam_estimate.translation ==
              plain.tcp_from_cam_estimate.translation);
  ASSERT_EQ(unstated.views.size(), plain.views.size());
  EXPECT_TRUE(unstated.views.back().base_from_tcp_reported.translation ==
              plain.views.back().base_from_tcp_reported.translation);
  for (double bad : {1.5, -2.0, std::nan("")}) {
    options.color_lens.coeffs[1] = bad;
    EXPECT_THROW(options.Check(), InputError) << bad;
  }
}

// A rational lens (of an Azure Kinect's size): the camera's model and coefficients, stated as they
// are when recorded, and as a D415 states its lens (inverse Brown-Conrady, zero) when not.
TEST(Scenario, ARationalColourLensIsTheCamerasModel) {
  ScenarioOptions options = Options("handeye");
  options.color_lens.model = DistortionModel::kRationalPolynomial;
  options.color_lens.coeffs = {0.5157, -2.6167, 0.0007, -0.0002, 1.5485, 0.3964, -2.4426, 1.4748};
  const Scenario unstated = BuildScenario(options);
  EXPECT_EQ(unstated.camera.color_intrinsics.model, DistortionModel::kRationalPolynomial);
  EXPECT_EQ(unstated.camera.color_intrinsics.coeffs, options.color_lens.coeffs);
  EXPECT_EQ(unstated.calibration.color_intrinsics.model, DistortionModel::kInverseBrownConrady);
  EXPECT_FALSE(unstated.calibration.color_intrinsics.HasDistortion());
  options.color_lens.recorded = true;
  const Scenario stated = BuildScenario(options);
  EXPECT_EQ(stated.calibration.color_intrinsics.model, DistortionModel::kRationalPolynomial);
  EXPECT_EQ(stated.calibration.color_intrinsics.coeffs, options.color_lens.coeffs);
  // Its coefficients may reach 10 (they cancel); another model's stay within 1, without k4..k6.
  options.color_lens.coeffs[6] = 9.5;  // k5's sign flipped and grown: the image folds over
  EXPECT_THROW(options.Check(), InputError);
  options.color_lens.coeffs[6] = -10.5;
  EXPECT_THROW(options.Check(), InputError);
  options.color_lens.model = DistortionModel::kBrownConrady;
  options.color_lens.coeffs = {0.05, -0.1, 0, 0, 0, 0.01, 0, 0};
  EXPECT_THROW(options.Check(), InputError);
  options.color_lens.coeffs[5] = 0;
  EXPECT_NO_THROW(options.Check());
  options.color_lens.model = DistortionModel::kNone;
  EXPECT_THROW(options.Check(), InputError);
}

// The depth camera's lens likewise: the true depth camera's, and stated only when recorded (a
// D415's depth stream is rectified: Brown-Conrady with zero coefficients).
TEST(Scenario, ADepthLensIsTheDepthCamerasAndStatedOnlyWhenRecorded) {
  ScenarioOptions options = Options("handeye");
  options.depth_lens.model = DistortionModel::kRationalPolynomial;
  options.depth_lens.coeffs = {5.2, 3.4, 0.00002, -0.00005, 0.17, 5.5, 5.2, 0.9};
  const Scenario unstated = BuildScenario(options);
  EXPECT_EQ(unstated.camera.depth_intrinsics.model, DistortionModel::kRationalPolynomial);
  EXPECT_EQ(unstated.camera.depth_intrinsics.coeffs, options.depth_lens.coeffs);
  EXPECT_EQ(unstated.calibration.depth_intrinsics.model, DistortionModel::kBrownConrady);
  EXPECT_FALSE(unstated.calibration.depth_intrinsics.HasDistortion());
  EXPECT_FALSE(unstated.camera.color_intrinsics.HasDistortion());
  options.depth_lens.recorded = true;
  const Scenario stated = BuildScenario(options);
  EXPECT_EQ(stated.calibration.depth_intrinsics.coeffs, options.depth_lens.coeffs);
  // The SDK's inverse Brown-Conrady is a colour model: refused for depth.
  options.depth_lens.model = DistortionModel::kInverseBrownConrady;
  options.depth_lens.coeffs = {0.05, -0.1};
  EXPECT_THROW(options.Check(), InputError);
  options.depth_lens.model = DistortionModel::kBrownConrady;
  EXPECT_NO_THROW(options.Check());
  options.depth_lens.coeffs[0] = 2;
  EXPECT_THROW(options.Check(), InputError);
}

TEST(Scenario, BadOptionsAreInputErrors) {
  ScenarioOptions options;
  options.scenario = "paper-pyramid";
  EXPECT_THROW(BuildScenario(options), InputError);
  options = ScenarioOptions();
  options.sets = 0;
  EXPECT_THROW(BuildScenario(options), InputError);
  options = ScenarioOptions();
  options.width = 10;
  EXPECT_THROW(BuildScenario(options), InputError);
  // Error sigmas: negative, NaN, or absurd (1e300 m made NaN poses and null results).
  for (double sigma : {-1e-3, std::nan(""), 1e300, 0.2}) {
    options = ScenarioOptions();
    options.rig_build_sigma_m = sigma;
    EXPECT_THROW(BuildScenario(options), InputError) << sigma;
    options = ScenarioOptions();
    options.robot.accuracy_sigma_m = sigma;
    EXPECT_THROW(BuildScenario(options), InputError) << sigma;
  }
  options = ScenarioOptions();
  options.handeye_error_sigma_deg = 45;
  EXPECT_THROW(BuildScenario(options), InputError);
  options = ScenarioOptions();
  options.rig_build_sigma_m = 0.1;  // the largest accepted
  EXPECT_NO_THROW(options.Check());
}

}  // namespace
}  // namespace rgbdcal::sim
