#include "rgbdcal/calib/bundle.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "rgbdcal/calib/bundle_test_util.h"
#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/target/board.h"

namespace rgbdcal {
namespace {

using bundle_test::Cell;
using bundle_test::Perturbation;

// A cell without a robot: no TCP priors, no hand-eye.
BundleOptions WithoutRobot() {
  BundleOptions options;
  options.use_tcp_priors = false;
  options.estimate_tcp_from_cam = false;
  return options;
}

void ExpectPosesNear(const BundleResult& result, const Cell& cell, double tolerance_m) {
  ASSERT_TRUE(result.summary.success) << result.summary.message;
  ASSERT_EQ(result.cameras.size(), 6u);
  for (int camera = 0; camera < 6; ++camera) {
    EXPECT_THAT(
        result.cameras.at(camera).base_from_cam,
        Rigid3dNear(cell.base_from_cam[static_cast<size_t>(camera)], tolerance_m, tolerance_m))
        << "camera " << camera;
  }
}

TEST(Bundle, ExactObservationsRecoverTheTruth) {
  const Cell cell;
  const std::vector<BundleView> views = cell.Views();
  std::mt19937_64 rng(3);
  const Rigid3d start = cell.base_from_rig * Perturbation(0.005, 0.5, rng);
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, cell.tcp_from_cam, start, BundleOptions());
  ExpectPosesNear(result, cell, 1e-6);
  EXPECT_THAT(result.base_from_rig, Rigid3dNear(cell.base_from_rig, 1e-6, 1e-6));
  EXPECT_THAT(result.tcp_from_cam, Rigid3dNear(cell.tcp_from_cam, 1e-6, 1e-6));
  EXPECT_LT(result.summary.reprojection_rms_px, 1e-4);
  for (const auto& [camera, pose] : result.cameras) {
    EXPECT_EQ(pose.corners, 104);
    EXPECT_TRUE(result.summary.covariance_ok);
  }
}

TEST(Bundle, WithoutRobotPriorsTheRigStaysWhereItStarts) {
  const Cell cell;
  BundleOptions options;
  options.use_tcp_priors = false;
  std::vector<BundleView> views = cell.Views();
  for (BundleView& view : views) view.base_from_tcp.reset();
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, cell.base_from_rig, options);
  ExpectPosesNear(result, cell, 1e-6);
  // Nothing anchors a set without robot poses and without a start.
  const BundleResult none =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, std::nullopt, options);
  EXPECT_FALSE(none.summary.success);
  EXPECT_EQ(none.failures.size(), 6u);
}

// A cell without a robot: one camera's pose is known (the world's origin) and held; the rig is
// then free, and a start far off it is found again. (The rig as built is not observable in one
// set without a robot: nothing but the rig file relates one face's cameras to another's.)
TEST(Bundle, AHeldCameraAnchorsASetWithoutRobotPriors) {
  const Cell cell;
  std::mt19937_64 rng(5);
  BundleOptions options = WithoutRobot();
  std::vector<BundleView> views = cell.Views();
  for (BundleView& view : views) view.base_from_tcp.reset();
  views[2].fixed_base_from_cam = cell.base_from_cam[2];
  const Rigid3d start = cell.base_from_rig * Perturbation(0.02, 2, rng);
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, start, options);
  ExpectPosesNear(result, cell, 1e-6);
  EXPECT_THAT(result.base_from_rig, Rigid3dNear(cell.base_from_rig, 1e-6, 1e-6));
  // Held exactly, and without a spread; the others have one.
  EXPECT_EQ(result.cameras.at(2).base_from_cam.translation, cell.base_from_cam[2].translation);
  EXPECT_TRUE(result.summary.covariance_ok);
  EXPECT_EQ(result.cameras.at(2).covariance, (Eigen::Matrix<double, 6, 6>::Zero()));
  EXPECT_GT(result.cameras.at(3).translation_std_mm.norm(), 0);
  // Known but without a board, it ties nothing to the rig: the set cannot be placed.
  views[2].pixels.clear();
  views[2].points_in_board.clear();
  views[2].cam_from_board.reset();
  const BundleResult blind =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, std::nullopt, options);
  EXPECT_FALSE(blind.summary.success);
  EXPECT_THAT(blind.summary.message,
              ::testing::HasSubstr("no view has both a robot (or known) pose"));
}

// Fixed cameras and the rig moved between placements (a cell without a robot, one placement per
// set): each camera has one pose over all of them, each placement its own rig pose. The faces'
// build errors, which one placement cannot see, are then found too, from exact corners.
TEST(Bundle, FixedCamerasOverSeveralPlacementsFindTheRigAsBuilt) {
  Cell cell;
  std::mt19937_64 rng(12);
  cell.BuildOffCad(0.0006, 0.12, rng);
  std::vector<BundleView> views;
  std::vector<Rigid3d> placements;
  for (int placement = 0; placement < 4; ++placement) {
    // The rig turned by up to ~10 deg about every axis and shifted by centimetres; the cameras
    // stay.
    Cell moved = cell;
    moved.base_from_rig = cell.base_from_rig * Perturbation(0.02, 5, rng);
    placements.push_back(moved.base_from_rig);
    for (BundleView& view : moved.Views()) {
      view.placement = placement;
      view.base_from_tcp.reset();
      if (view.camera == 0) view.fixed_base_from_cam = cell.base_from_cam[0];
      // In the third placement camera 0 sees nothing: that placement starts from the cameras
      // the others placed, and camera 3, seen only there, from it.
      if (placement == 2 && view.camera == 0) {
        view.pixels.clear();
        view.points_in_board.clear();
        view.cam_from_board.reset();
      }
      if (placement != 2 && view.camera == 3) continue;
      views.push_back(view);
    }
  }
  BundleOptions options = WithoutRobot();
  options.refine_rig = true;
  options.rig_translation_sigma_m = 1;
  options.rig_rotation_sigma_deg = 90;
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, std::nullopt, options);
  ExpectPosesNear(result, cell, 1e-6);
  ASSERT_EQ(result.placements.size(), 4u);
  for (int placement = 0; placement < 4; ++placement) {
    EXPECT_THAT(result.placements.at(placement),
                Rigid3dNear(placements[static_cast<size_t>(placement)], 1e-6, 1e-6));
  }
  for (size_t b = 0; b < cell.rig_true.boards.size(); ++b) {
    EXPECT_THAT(result.rig_from_board[b],
                Rigid3dNear(cell.rig_true.boards[b].rig_from_board, 1e-6, 1e-6));
  }
  EXPECT_EQ(result.cameras.at(3).corners, 104);
  EXPECT_EQ(result.cameras.at(0).corners, 3 * 104);
  // One placement alone (the others' views left out) cannot: the faces stay where the rig file
  // puts them, and their cameras with them.
  std::vector<BundleView> one(views.begin(), views.begin() + 5);
  options.rig_translation_sigma_m = 0.0006;
  options.rig_rotation_sigma_deg = 0.12;
  const BundleResult alone =
      BundleAdjustSet(one, cell.rig_nominal, std::nullopt, std::nullopt, options);
  ASSERT_TRUE(alone.summary.success);
  EXPECT_GT(TranslationDistance(alone.cameras.at(4).base_from_cam, cell.base_from_cam[4]), 1e-4);
}

// Fixed cameras whose recorded colour intrinsics are off (each its own unit, by its own error):
// the rig moved between placements shows each camera's board from several directions, and the
// bundle finds each camera's fx, fy, cx, cy with its pose, from exact corners through a lens that
// is held as recorded; with depth too.
std::vector<BundleView> FixedCameraViews(const Cell& cell, int num_placements,
                                         const std::vector<Intrinsics>& recorded,
                                         std::mt19937_64& rng, std::vector<Rigid3d>* placements) {
  std::vector<BundleView> views;
  for (int placement = 0; placement < num_placements; ++placement) {
    Cell moved = cell;
    moved.base_from_rig = cell.base_from_rig * Perturbation(0.02, 5, rng);
    placements->push_back(moved.base_from_rig);
    for (BundleView& view : moved.Views()) {
      view.placement = placement;
      view.unit = view.camera;
      view.base_from_tcp.reset();
      if (view.camera == 0) view.fixed_base_from_cam = cell.base_from_cam[0];
      // Lifted as the camera would: depth aligned through the recorded intrinsics holds, at the
      // corner's pixel, the depth where the recorded ray meets the board (times the depth error).
      const Intrinsics& own = recorded[static_cast<size_t>(view.camera)];
      const BoardSpec& board = cell.rig_true.boards[static_cast<size_t>(view.board)];
      const Rigid3d cam_from_board =
          cell.base_from_cam[static_cast<size_t>(view.camera)].Inverse() * moved.base_from_rig *
          board.rig_from_board;
      const Eigen::Vector3d normal = cam_from_board.rotation * Eigen::Vector3d::UnitZ();
      for (Eigen::Vector3d& point : view.depth_points) {
        const Eigen::Vector3d ray = own.Deproject(cell.intrinsics.Project(point), 1.0);
        const Eigen::Vector3d on_board =
            ray * (normal.dot(cam_from_board.translation) / normal.dot(ray));
        const double z_measured = (on_board.z() - cell.depth_offset_true) / cell.depth_scale_true;
        point = on_board * (z_measured / on_board.z());
      }
      view.intrinsics = own;
      views.push_back(view);
    }
  }
  return views;
}

std::vector<Intrinsics> OffByFactoryErrors(const Intrinsics& exact, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  std::vector<Intrinsics> recorded(6, exact);
  for (Intrinsics& own : recorded) {
    own.fx *= 1 + 0.005 * normal(rng);
    own.fy *= 1 + 0.005 * normal(rng);
    own.cx += 2 * normal(rng);
    own.cy += 2 * normal(rng);
  }
  return recorded;
}

void ExpectIntrinsicsNear(const BundleResult& result, const Intrinsics& exact, int first_camera,
                          double tolerance_px) {
  for (int camera = first_camera; camera < 6; ++camera) {
    ASSERT_TRUE(result.intrinsics.count(camera)) << "camera " << camera;
    const BundleIntrinsics& estimate = result.intrinsics.at(camera);
    EXPECT_NEAR(estimate.intrinsics.fx, exact.fx, tolerance_px) << "camera " << camera;
    EXPECT_NEAR(estimate.intrinsics.fy, exact.fy, tolerance_px) << "camera " << camera;
    EXPECT_NEAR(estimate.intrinsics.cx, exact.cx, tolerance_px) << "camera " << camera;
    EXPECT_NEAR(estimate.intrinsics.cy, exact.cy, tolerance_px) << "camera " << camera;
    EXPECT_EQ(estimate.intrinsics.coeffs, exact.coeffs);  // the lens, held
    EXPECT_GT(estimate.std_px.minCoeff(), 0);
  }
}

TEST(Bundle, FixedCamerasOverSeveralPlacementsFindEachCamerasIntrinsics) {
  Cell cell;
  cell.intrinsics.coeffs = {0.05, -0.1, 0.001, -0.0005, 0, 0, 0, 0};
  std::mt19937_64 rng(21);
  const std::vector<Intrinsics> recorded = OffByFactoryErrors(cell.intrinsics, rng);
  std::vector<Rigid3d> placements;
  const std::vector<BundleView> views = FixedCameraViews(cell, 6, recorded, rng, &placements);
  BundleOptions options = WithoutRobot();
  options.estimate_intrinsics = true;
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, std::nullopt, options);
  ExpectPosesNear(result, cell, 1e-6);
  // Camera 0 is held: its intrinsics are seen only through its own views' corners, but those
  // suffice (its pose is known).
  ExpectIntrinsicsNear(result, cell.intrinsics, 0, 1e-4);
  EXPECT_EQ(result.intrinsics.at(2).corners, 6 * 104);
  for (int placement = 0; placement < 6; ++placement) {
    EXPECT_THAT(result.placements.at(placement),
                Rigid3dNear(placements[static_cast<size_t>(placement)], 1e-6, 1e-6));
  }
  // The recorded intrinsics held, the same corners misplace the cameras by millimetres.
  options.estimate_intrinsics = false;
  const BundleResult held =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, std::nullopt, options);
  ASSERT_TRUE(held.summary.success);
  EXPECT_TRUE(held.intrinsics.empty());
  double worst_m = 0;
  for (int camera = 1; camera < 6; ++camera) {
    worst_m =
        std::max(worst_m, TranslationDistance(held.cameras.at(camera).base_from_cam,
                                              cell.base_from_cam[static_cast<size_t>(camera)]));
  }
  EXPECT_GT(worst_m, 1e-3);
}

TEST(Bundle, IntrinsicsWithDepthAndItsScale) {
  Cell cell;
  cell.depth_scale_true = 1 / 1.003;
  std::mt19937_64 rng(22);
  const std::vector<Intrinsics> recorded = OffByFactoryErrors(cell.intrinsics, rng);
  std::vector<Rigid3d> placements;
  const std::vector<BundleView> views = FixedCameraViews(cell, 5, recorded, rng, &placements);
  BundleOptions options = WithoutRobot();
  options.estimate_intrinsics = true;
  options.use_depth = true;
  options.estimate_depth_scale = true;
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, std::nullopt, std::nullopt, options);
  ExpectPosesNear(result, cell, 1e-6);
  ExpectIntrinsicsNear(result, cell.intrinsics, 0, 1e-4);
  for (int camera = 0; camera < 6; ++camera) {
    EXPECT_NEAR(result.depth_corrections.at(camera).scale, cell.depth_scale_true, 1e-6);
  }
  EXPECT_LT(result.summary.depth_rms_m, 1e-6);
}

TEST(Bundle, OneEstimateCannotServeViewsOfDifferentIntrinsics) {
  const Cell cell;
  std::vector<BundleView> views = cell.Views();
  views[4].intrinsics.fx += 1;  // every view is unit 0
  BundleOptions options;
  options.estimate_intrinsics = true;
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, cell.tcp_from_cam, std::nullopt, options);
  EXPECT_FALSE(result.summary.success);
  EXPECT_THAT(result.summary.message, ::testing::HasSubstr("state different colour intrinsics"));
}

TEST(Bundle, DepthScaleAndOffsetRecovered) {
  Cell cell;
  cell.depth_scale_true = 1 / 1.004;  // the camera reads 0.4 % long
  for (const bool with_offset : {false, true}) {
    cell.depth_offset_true = with_offset ? 0.0021 : 0.0;
    BundleOptions options;
    options.use_depth = true;
    options.estimate_depth_scale = true;
    options.estimate_depth_offset = with_offset;
    const BundleResult result =
        BundleAdjustSet(cell.Views(), cell.rig_nominal, cell.tcp_from_cam, std::nullopt, options);
    ExpectPosesNear(result, cell, 1e-6);
    ASSERT_EQ(result.depth_corrections.size(), 1u);
    const BundleDepthCorrection& depth = result.depth_corrections.at(0);
    EXPECT_NEAR(depth.scale, cell.depth_scale_true, 1e-6);
    EXPECT_NEAR(depth.offset_m, cell.depth_offset_true, 1e-6);
    EXPECT_EQ(depth.points, 6 * 252);
    EXPECT_LT(result.summary.depth_rms_m, 1e-6);
  }
}

TEST(Bundle, BiasedDepthWithoutItsCorrectionPullsThePoses) {
  // Depth residuals on a 0.4 % long depth without the scale among the unknowns: the planes pull
  // the cameras off the (exact) corners' poses. Depth is only safe to use with its correction.
  Cell cell;
  cell.depth_scale_true = 1 / 1.004;
  BundleOptions options;
  options.use_depth = true;
  const BundleResult result =
      BundleAdjustSet(cell.Views(), cell.rig_nominal, cell.tcp_from_cam, std::nullopt, options);
  ASSERT_TRUE(result.summary.success);
  double worst = 0;
  for (int camera = 0; camera < 6; ++camera) {
    worst = std::max(worst, TranslationDistance(result.cameras.at(camera).base_from_cam,
                                                cell.base_from_cam[static_cast<size_t>(camera)]));
  }
  EXPECT_GT(worst, 1e-4);
}

TEST(Bundle, RefinedRigRecoversBuildErrors) {
  Cell cell;
  std::mt19937_64 rng(11);
  cell.BuildOffCad(0.0006, 0.12, rng);
  BundleOptions options;
  // The nominal rig says nothing here: the exact robot and hand-eye place every face.
  options.estimate_tcp_from_cam = false;
  options.refine_rig = true;
  options.rig_translation_sigma_m = 1;
  options.rig_rotation_sigma_deg = 90;
  const BundleResult refined =
      BundleAdjustSet(cell.Views(), cell.rig_nominal, cell.tcp_from_cam, std::nullopt, options);
  ExpectPosesNear(refined, cell, 1e-6);
  for (size_t b = 0; b < cell.rig_true.boards.size(); ++b) {
    EXPECT_THAT(refined.rig_from_board[b],
                Rigid3dNear(cell.rig_true.boards[b].rig_from_board, 1e-6, 1e-6));
  }
  // Held at the nominal geometry, the faces' build errors move the cameras.
  options.refine_rig = false;
  const BundleResult nominal =
      BundleAdjustSet(cell.Views(), cell.rig_nominal, cell.tcp_from_cam, std::nullopt, options);
  ASSERT_TRUE(nominal.summary.success);
  double worst = 0;
  for (int camera = 2; camera < 6; ++camera) {
    worst = std::max(worst, TranslationDistance(nominal.cameras.at(camera).base_from_cam,
                                                cell.base_from_cam[static_cast<size_t>(camera)]));
  }
  EXPECT_GT(worst, 1e-4);
}

TEST(Bundle, RobotAndHandEyeErrorsAveragedBelowTheTcpChain) {
  // Exact corners and rig, robot poses and hand-eye with errors of the stated sigmas: the
  // views' relative poses are exact, so the bundle places them better than each one's TCP pose.
  const Cell cell;
  double bundle_sum = 0, tcp_sum = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    std::mt19937_64 rng(seed);
    std::vector<Rigid3d> reported;
    for (const Rigid3d& pose : cell.base_from_tcp_true) {
      reported.push_back(pose * Perturbation(0.00015, 0.015, rng).Inverse());
    }
    const Rigid3d handeye = cell.tcp_from_cam * Perturbation(0.0004, 0.03, rng);
    const BundleResult result =
        BundleAdjustSet(cell.Views(reported), cell.rig_nominal, handeye, std::nullopt);
    ASSERT_TRUE(result.summary.success);
    for (int camera = 0; camera < 6; ++camera) {
      const Rigid3d& truth = cell.base_from_cam[static_cast<size_t>(camera)];
      bundle_sum += TranslationDistance(result.cameras.at(camera).base_from_cam, truth);
      tcp_sum += TranslationDistance(reported[static_cast<size_t>(camera)] * handeye, truth);
      const BundleCameraPose& pose = result.cameras.at(camera);
      EXPECT_GT(pose.translation_std_mm.minCoeff(), 0);
      EXPECT_LT(pose.translation_std_mm.maxCoeff(), 1.0);
    }
  }
  EXPECT_LT(bundle_sum, tcp_sum);
}

TEST(Bundle, HandEyeErrorCorrectedWhenTheRigIsExact) {
  // Exact corners, robot poses and rig, a hand-eye off by ~0.5 mm: the views' relative poses
  // through the rig's CAD geometry pin tcp_from_cam down. (Refined within its build tolerance,
  // the rig absorbs much of such an error instead: 0.6 mm per face is more than the hand-eye's
  // 0.4 mm, and the two views of each face move alike relative to it, so they resolve only part
  // of the rest: 0.47 -> 0.27 mm here.)
  const Cell cell;
  double given_m = 0, corrected_m = 0, rig_refined_m = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    std::mt19937_64 rng(seed);
    const Rigid3d handeye = cell.tcp_from_cam * Perturbation(0.0004, 0.03, rng);
    BundleOptions options;
    const BundleResult exact_rig =
        BundleAdjustSet(cell.Views(), cell.rig_nominal, handeye, std::nullopt, options);
    ASSERT_TRUE(exact_rig.summary.success) << exact_rig.summary.message;
    options.refine_rig = true;
    const BundleResult refined_rig =
        BundleAdjustSet(cell.Views(), cell.rig_nominal, handeye, std::nullopt, options);
    ASSERT_TRUE(refined_rig.summary.success) << refined_rig.summary.message;
    given_m += TranslationDistance(handeye, cell.tcp_from_cam);
    corrected_m += TranslationDistance(exact_rig.tcp_from_cam, cell.tcp_from_cam);
    rig_refined_m += TranslationDistance(refined_rig.tcp_from_cam, cell.tcp_from_cam);
    EXPECT_LT(RadToDeg(RotationDistanceRad(exact_rig.tcp_from_cam, cell.tcp_from_cam)), 0.01);
  }
  std::printf("hand-eye error: given %.3f mm, rig exact %.3f mm, rig refined %.3f mm\n",
              1e3 * given_m / 3, 1e3 * corrected_m / 3, 1e3 * rig_refined_m / 3);
  EXPECT_LT(corrected_m, 0.2 * given_m);
}

TEST(Bundle, ViewWithoutCornersKeepsItsTcpPose) {
  const Cell cell;
  std::vector<BundleView> views = cell.Views();
  views[3].pixels.resize(2);
  views[3].points_in_board.resize(2);
  views[4].pixels.clear();
  views[4].points_in_board.clear();
  views[4].base_from_tcp.reset();
  const BundleResult result =
      BundleAdjustSet(views, cell.rig_nominal, cell.tcp_from_cam, std::nullopt, BundleOptions());
  ASSERT_TRUE(result.summary.success);
  EXPECT_EQ(result.cameras.size(), 5u);
  EXPECT_EQ(result.failures.count(4), 1u);
  EXPECT_EQ(result.cameras.at(3).corners, 0);
  EXPECT_THAT(result.cameras.at(3).base_from_cam, Rigid3dNear(cell.base_from_cam[3], 1e-6, 1e-6));
}

TEST(Bundle, BadOptionsAndInputsThrow) {
  const Cell cell;
  BundleOptions options;
  options.estimate_depth_scale = true;  // without use_depth
  EXPECT_THROW(options.Check(), std::invalid_argument);
  std::vector<BundleView> views = cell.Views();
  views[0].points_in_board.pop_back();
  EXPECT_THROW(BundleAdjustSet(views, cell.rig_nominal, cell.tcp_from_cam, std::nullopt),
               std::invalid_argument);
}

}  // namespace
}  // namespace rgbdcal
