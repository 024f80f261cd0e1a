#include "rgbdcal/calib/pose_methods.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rgbdcal/geometry/rigid3_matchers.h"

namespace rgbdcal {
namespace {

// A hand-built cell with exact observations: the robot, hand-eye and board poses all consistent.
struct ExactCell {
  RigSpec rig = PaperCuboidRig();
  Rigid3d tcp_from_cam =
      Rigid3d::FromTranslationEulerXyzDeg({-0.05, -0.044, 0.078}, 90.9, 1.2, 0.5);
  Rigid3d base_from_rig = Rigid3d::FromTranslationEulerXyzDeg({1.3, -0.1, 1.0}, -90, 0, 3);
  std::vector<Rigid3d> base_from_cam;
  std::vector<PoseObservation> views;

  ExactCell() {
    const int boards[6] = {0, 0, 1, 1, 2, 2};
    for (int camera = 0; camera < 6; ++camera) {
      const Rigid3d cam =
          base_from_rig * rig.boards[static_cast<size_t>(boards[camera])].rig_from_board *
          Rigid3d::FromTranslationEulerXyzDeg({0.14, 0.09, -1.0}, 10.0 * camera, 5, 0);
      base_from_cam.push_back(cam);
      PoseObservation view;
      view.camera = camera;
      view.board = boards[camera];
      view.base_from_tcp = cam * tcp_from_cam.Inverse();
      view.cam_from_board = cam.Inverse() * base_from_rig *
                            rig.boards[static_cast<size_t>(boards[camera])].rig_from_board;
      views.push_back(view);
    }
  }
};

TEST(PoseMethods, TcpAndRigChainRecoverExactPoses) {
  const ExactCell cell;
  const PoseMethodResult tcp = EstimateTcpPoses(cell.views, cell.tcp_from_cam);
  const PoseMethodResult chain = EstimateRigChainPoses(cell.views, cell.rig, cell.tcp_from_cam, 0);
  ASSERT_EQ(tcp.base_from_cam.size(), 6u);
  ASSERT_EQ(chain.base_from_cam.size(), 6u);
  for (int camera = 0; camera < 6; ++camera) {
    EXPECT_THAT(tcp.base_from_cam.at(camera), Rigid3dNear(cell.base_from_cam[camera], 1e-9, 1e-9));
    EXPECT_THAT(chain.base_from_cam.at(camera),
                Rigid3dNear(cell.base_from_cam[camera], 1e-9, 1e-9));
  }
}

TEST(PoseMethods, RigChainPropagatesTheAnchorsError) {
  // A 1 mm error in camera 0's robot pose moves every chained camera, rigidly with the rig.
  ExactCell cell;
  cell.views[0].base_from_tcp =
      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.001, 0, 0)) *
      *cell.views[0].base_from_tcp;
  const PoseMethodResult chain = EstimateRigChainPoses(cell.views, cell.rig, cell.tcp_from_cam, 0);
  for (int camera = 0; camera < 6; ++camera) {
    EXPECT_NEAR(TranslationDistance(chain.base_from_cam.at(camera), cell.base_from_cam[camera]),
                0.001, 1e-9);
  }
}

TEST(PoseMethods, MissingInputsAreReportedPerCamera) {
  ExactCell cell;
  cell.views[3].cam_from_board.reset();
  cell.views[4].base_from_tcp.reset();
  const PoseMethodResult chain = EstimateRigChainPoses(cell.views, cell.rig, cell.tcp_from_cam, 0);
  EXPECT_EQ(chain.failures.count(3), 1u);
  EXPECT_EQ(chain.base_from_cam.count(4), 1u);  // the chain does not need camera 4's robot pose
  const PoseMethodResult tcp = EstimateTcpPoses(cell.views, cell.tcp_from_cam);
  EXPECT_EQ(tcp.failures.at(4), "no robot pose");
  cell.views[0].cam_from_board.reset();
  const PoseMethodResult no_anchor =
      EstimateRigChainPoses(cell.views, cell.rig, cell.tcp_from_cam, 0);
  EXPECT_TRUE(no_anchor.base_from_cam.empty());
  EXPECT_EQ(no_anchor.failures.size(), 6u);
}

}  // namespace
}  // namespace rgbdcal
