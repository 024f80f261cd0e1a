#include "rgbdcal/calib/icp.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

// A cell corner (floor, two walls) with a box on the floor, sampled on a 2 cm grid, coloured by
// position. Every view sees a subset of the same world points, so at the true poses every point
// of one view has an identical point in the others: exact observations.
struct Scene {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<uint8_t, 3>> colors;
  std::vector<Rigid3d> base_from_cam;

  void Add(const Eigen::Vector3d& p) {
    points.push_back(p);
    const auto channel = [](double v) {
      return static_cast<uint8_t>(std::lround(127.5 + 127.5 * std::sin(v)));
    };
    colors.push_back({channel(9 * p.x() + 2 * p.z()), channel(11 * p.y() - 3 * p.x()),
                      channel(13 * p.z() + 5 * p.y())});
  }

  Scene() {
    const double step = 0.02;
    for (int i = 0; i <= 40; ++i) {
      for (int j = 0; j <= 40; ++j) Add({i * step, j * step, 0});  // floor
    }
    for (int i = 0; i <= 40; ++i) {
      for (int k = 1; k <= 25; ++k) {
        Add({0, i * step, k * step});  // wall x = 0
        Add({i * step, 0, k * step});  // wall y = 0
      }
    }
    for (int i = 0; i <= 10; ++i) {  // a 20 cm box at (0.4..0.6, 0.3..0.5)
      for (int j = 0; j <= 10; ++j) {
        Add({0.4 + i * step, 0.3 + j * step, 0.2});
        if (j >= 1 && j <= 9) {
          Add({0.4 + i * step, 0.3, j * step});
          Add({0.6, 0.3 + i * step, j * step});
        }
      }
    }
    // Three cameras ~1.2 m from the corner, looking at (0.35, 0.35, 0.15).
    const Eigen::Vector3d target(0.35, 0.35, 0.15);
    for (const Eigen::Vector3d& eye :
         {Eigen::Vector3d(1.3, 0.5, 0.9), Eigen::Vector3d(0.6, 1.3, 0.8),
          Eigen::Vector3d(1.1, 1.1, 1.1)}) {
      const Eigen::Vector3d z = (target - eye).normalized();
      const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
      const Eigen::Vector3d y = z.cross(x);
      Eigen::Matrix3d r;
      r << x, y, z;
      base_from_cam.emplace_back(r, eye);
    }
  }

  // What camera `c` sees: the points within 35 deg of its axis, in its frame.
  IcpView View(int c, const Rigid3d& initial) const {
    IcpView view;
    view.camera = c;
    view.initial_base_from_cam = initial;
    const Rigid3d cam_from_base = base_from_cam[static_cast<size_t>(c)].Inverse();
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p = cam_from_base * points[i];
      if (p.z() <= 0 || std::hypot(p.x(), p.y()) > p.z() * std::tan(DegToRad(35))) continue;
      view.points_in_cam.push_back(p.cast<float>());
      view.colors_rgb.push_back(colors[i]);
    }
    return view;
  }
};

Rigid3d Offset(int c) {
  return Rigid3d::FromTranslationEulerXyzDeg({0.006 - 0.004 * c, 0.004, -0.005}, 0.6, -0.4,
                                             0.5 + 0.2 * c);
}

IcpOptions ExactOptions(IcpMethod method) {
  IcpOptions options;
  options.method = method;
  options.voxel_m = 0;  // keep the exact points
  options.max_correspondence_m = {0.04, 0.015};
  options.max_iterations = 60;
  options.relative_change = 1e-12;
  return options;
}

TEST(Icp, EachViewOntoTheRestRecoversAMisplacedView) {
  const Scene scene;
  for (const auto& [method, misplaced] : {std::pair<IcpMethod, int>{IcpMethod::kPointToPlane, 0},
                                          {IcpMethod::kPointToPlane, 2},
                                          {IcpMethod::kColored, 1}}) {
    {
      std::vector<IcpView> views;
      for (int c = 0; c < 3; ++c) {
        const Rigid3d& truth = scene.base_from_cam[static_cast<size_t>(c)];
        views.push_back(scene.View(c, c == misplaced ? truth * Offset(c) : truth));
      }
      const IcpResult result = RegisterViewsIcp(views, ExactOptions(method));
      ASSERT_TRUE(result.summary.success) << result.summary.message;
      const IcpViewResult& view = result.cameras.at(misplaced);
      EXPECT_TRUE(view.registered);
      EXPECT_GT(view.fitness, 0.5);
      EXPECT_THAT(view.base_from_cam,
                  Rigid3dNear(scene.base_from_cam[static_cast<size_t>(misplaced)], 1e-6, 1e-6))
          << IcpMethodName(method) << " view " << misplaced;
    }
  }
}

TEST(Icp, MultiwayRecoversEveryViewFromTheReference) {
  const Scene scene;
  std::vector<IcpView> views;
  for (int c = 0; c < 3; ++c) {
    const Rigid3d& truth = scene.base_from_cam[static_cast<size_t>(c)];
    views.push_back(scene.View(c, c == 0 ? truth : truth * Offset(c)));
  }
  IcpOptions options = ExactOptions(IcpMethod::kMultiway);
  options.reference_camera = 0;
  const IcpResult result = RegisterViewsIcp(views, options);
  ASSERT_TRUE(result.summary.success) << result.summary.message;
  EXPECT_EQ(result.summary.edges, 3);
  for (int c = 0; c < 3; ++c) {
    EXPECT_THAT(result.cameras.at(c).base_from_cam,
                Rigid3dNear(scene.base_from_cam[static_cast<size_t>(c)], 1e-6, 1e-6))
        << "view " << c;
  }
  // Every pair recorded: each pair's ICP moved its relative pose from the initial poses' value to
  // the true one, and became an edge the optimisation kept.
  ASSERT_EQ(result.pairs.size(), 3u);
  for (const IcpPair& pair : result.pairs) {
    SCOPED_TRACE(::testing::Message() << pair.camera_a << "-" << pair.camera_b);
    const auto pose = [&](int c, bool initial) {
      return initial ? views[static_cast<size_t>(c)].initial_base_from_cam
                     : scene.base_from_cam[static_cast<size_t>(c)];
    };
    const Rigid3d start = pose(pair.camera_b, true).Inverse() * pose(pair.camera_a, true);
    const Rigid3d truth = pose(pair.camera_b, false).Inverse() * pose(pair.camera_a, false);
    const Rigid3d moved = truth * start.Inverse();
    EXPECT_NEAR(pair.moved_m, moved.translation.norm(), 1e-6);
    EXPECT_NEAR(pair.moved_deg, RadToDeg(RotationDistanceRad(moved, Rigid3d::Identity())), 1e-5);
    EXPECT_GT(pair.moved_m, 0.004);  // the offsets are 6-9 mm
    EXPECT_LE(pair.start_fitness, pair.fitness);
    EXPECT_GT(pair.fitness, 0.3);
    EXPECT_LT(pair.inlier_rmse_m, 1e-6);
    EXPECT_TRUE(pair.edge);
    EXPECT_TRUE(pair.kept);
  }
  EXPECT_EQ(result.pairs[0].camera_a, 0);
  EXPECT_EQ(result.pairs[0].camera_b, 1);
}

// A view 5 m from the others shares nothing with them: its pairs are recorded, but no edge.
TEST(Icp, MultiwayRecordsPairsWithoutOverlap) {
  const Scene scene;
  std::vector<IcpView> views = {scene.View(0, scene.base_from_cam[0]),
                                scene.View(1, scene.base_from_cam[1])};
  IcpView far = scene.View(2, scene.base_from_cam[2]);
  far.initial_base_from_cam =
      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(5, 0, 0)) * scene.base_from_cam[2];
  views.push_back(far);
  IcpOptions options = ExactOptions(IcpMethod::kMultiway);
  options.reference_camera = 0;
  const IcpResult result = RegisterViewsIcp(views, options);
  ASSERT_TRUE(result.summary.success);
  ASSERT_EQ(result.pairs.size(), 3u);
  EXPECT_EQ(result.summary.edges, 1);
  for (const IcpPair& pair : result.pairs) {
    const bool with_far = pair.camera_b == 2;
    EXPECT_EQ(pair.edge, !with_far) << pair.camera_a << "-" << pair.camera_b;
    if (with_far) {
      EXPECT_EQ(pair.start_fitness, 0);
    } else {
      EXPECT_NEAR(pair.moved_m, 0, 1e-6);  // exact start, exact end
    }
  }
  EXPECT_FALSE(result.cameras.at(2).registered);
}

TEST(Icp, WithoutOverlapAViewKeepsItsInitialPose) {
  const Scene scene;
  std::vector<IcpView> views = {scene.View(0, scene.base_from_cam[0]),
                                scene.View(1, scene.base_from_cam[1])};
  // A cloud 5 m away from everything: no correspondence within the distances.
  IcpView far = scene.View(2, scene.base_from_cam[2]);
  const Rigid3d start =
      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(5, 0, 0)) * scene.base_from_cam[2];
  far.initial_base_from_cam = start;
  views.push_back(far);
  const IcpResult result = RegisterViewsIcp(views, ExactOptions(IcpMethod::kPointToPlane));
  ASSERT_TRUE(result.summary.success);
  EXPECT_FALSE(result.cameras.at(2).registered);
  EXPECT_THAT(result.cameras.at(2).base_from_cam, Rigid3dNear(start, 1e-12, 1e-12));
}

TEST(Icp, TooFewViewsOrBadOptions) {
  const Scene scene;
  const IcpResult one = RegisterViewsIcp({scene.View(0, scene.base_from_cam[0])});
  EXPECT_FALSE(one.summary.success);
  EXPECT_EQ(one.failures.size(), 1u);
  IcpOptions options;
  options.max_correspondence_m.clear();
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace rgbdcal
