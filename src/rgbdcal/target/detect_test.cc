// Detection on synthetic views with exact ground truth: boards rendered through known intrinsics
// and poses with 4x4 supersampling (synthetic_view.h). Errors are against the projected truth.
#include "rgbdcal/target/detect.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>
#include <tuple>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/target/annotate.h"
#include "rgbdcal/target/board_pose.h"
#include "rgbdcal/target/synthetic_view.h"
#include "rgbdcal/target/view.h"

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

struct Errors {
  double marker_rms = 0, marker_max = 0;
  double charuco_rms = 0, charuco_max = 0;
  Eigen::Vector2d charuco_mean = Eigen::Vector2d::Zero();
  int markers = 0, charuco = 0;
};

Errors Measure(const Detection& detection, const RigSpec& rig,
               const std::vector<Rigid3d>& cam_from_boards, const Intrinsics& k) {
  Errors e;
  double marker_sum = 0, charuco_sum = 0;
  for (const MarkerDetection& m : detection.markers) {
    if (m.board < 0) continue;
    ++e.markers;
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector2d truth = k.Project(
          cam_from_boards[m.board] * MarkerCornerInBoard(rig.boards[m.board], MakeLabel(m.id, j)));
      const double error = (m.corners[j] - truth).norm();
      marker_sum += error * error;
      e.marker_max = std::max(e.marker_max, error);
    }
  }
  for (const CharucoCornerDetection& c : detection.charuco_corners) {
    ++e.charuco;
    const Eigen::Vector2d truth =
        k.Project(cam_from_boards[c.board] * CharucoCornerInBoard(rig.boards[c.board], c.id));
    const double error = (c.pixel - truth).norm();
    charuco_sum += error * error;
    e.charuco_max = std::max(e.charuco_max, error);
    e.charuco_mean += c.pixel - truth;
  }
  e.marker_rms = std::sqrt(marker_sum / std::max(1, 4 * e.markers));
  e.charuco_rms = std::sqrt(charuco_sum / std::max(1, e.charuco));
  e.charuco_mean /= std::max(1, e.charuco);
  return e;
}

RigSpec OneBoard(const BoardSpec& board = BoardSpec()) {
  RigSpec rig;
  rig.boards = {board};
  return rig;
}

struct ViewCase {
  double yaw, pitch, roll;
  Eigen::Vector2d offset;
  double blur, noise;
};

// The acceptance figures: at 1 m, marker corners within 0.3 px of the truth and the PnP
// pose within 1 mm and 0.1 deg, over frontal to 45 deg views, sharp and blurred with noise.
TEST(Detect, SyntheticViewsAtOneMetre) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const BoardDetector detector(rig);
  const std::vector<ViewCase> cases = {
      {0, 0, 0, {0, 0}, 0, 0},
      {25, 10, 5, {0.02, 0.01}, 0, 0},
      {-35, 15, -10, {-0.05, 0.03}, 0, 0},
      {10, -30, 20, {0.1, -0.05}, 0, 0},
      {45, 0, 0, {0, 0}, 0, 0},
      {20, 15, 30, {0.03, 0.02}, 0.7, 2.0},
      {-40, -10, -5, {-0.02, 0}, 0.7, 2.0},
  };
  uint64_t seed = 11;
  for (const ViewCase& c : cases) {
    const Rigid3d cam_from_board =
        testing::LookAtBoard(rig.boards[0], 1.0, c.yaw, c.pitch, c.roll, c.offset);
    testing::RenderOptions render;
    render.blur_sigma_px = c.blur;
    render.noise_sigma = c.noise;
    render.seed = seed++;
    const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k, render);
    const Detection detection = detector.Detect(gray);
    const Errors e = Measure(detection, rig, {cam_from_board}, k);
    const BoardPose pose = EstimateBoardPosePnp(detection, 0, rig.boards[0], k);
    ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
    const double t_mm = 1e3 * TranslationDistance(pose.cam_from_board, cam_from_board);
    const double r_deg = RadToDeg(RotationDistanceRad(pose.cam_from_board, cam_from_board));
    std::printf(
        "yaw %+4.0f pitch %+4.0f roll %+4.0f blur %.1f noise %.0f: markers %d/63 rms %.3f max "
        "%.3f px, ChArUco %d/104 rms %.3f max %.3f px, PnP %.3f mm %.4f deg (rms %.3f px)\n",
        c.yaw, c.pitch, c.roll, c.blur, c.noise, e.markers, e.marker_rms, e.marker_max, e.charuco,
        e.charuco_rms, e.charuco_max, t_mm, r_deg, pose.summary.reprojection_rms_px);
    // All markers, but at 45 deg a few of the most foreshortened may be missed.
    EXPECT_GE(e.markers, std::abs(c.yaw) < 45 ? 63 : 60) << "yaw " << c.yaw;
    EXPECT_GE(e.charuco, std::abs(c.yaw) < 45 ? 100 : 95) << "yaw " << c.yaw;
    EXPECT_LE(e.marker_max, 0.3) << "yaw " << c.yaw;
    EXPECT_LE(e.charuco_max, 0.3) << "yaw " << c.yaw;
    EXPECT_LE(t_mm, 1.0) << "yaw " << c.yaw;
    EXPECT_LE(r_deg, 0.1) << "yaw " << c.yaw;
    EXPECT_TRUE(detection.summary.success);
  }
}

// OpenCV's own refinements on the same view, for the record (corner_refine.h says why ours).
TEST(Detect, RefinementMethodsCompared) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 1.0, 25, 10, 5);
  testing::RenderOptions render;
  render.blur_sigma_px = 0.5;
  const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k, render);
  std::map<CornerRefinement, double> rms;
  for (const CornerRefinement r :
       {CornerRefinement::kNone, CornerRefinement::kOpenCvSubpix, CornerRefinement::kOpenCvContour,
        CornerRefinement::kEdges, CornerRefinement::kBoard}) {
    DetectionOptions options;
    options.corner_refinement = r;
    const Errors e = Measure(BoardDetector(rig, options).Detect(gray), rig, {cam_from_board}, k);
    std::printf("%-15s markers %d rms %.3f max %.3f px | ChArUco rms %.3f px\n",
                CornerRefinementName(r), e.markers, e.marker_rms, e.marker_max, e.charuco_rms);
    rms[r] = e.marker_rms;
  }
  EXPECT_LT(rms[CornerRefinement::kEdges], rms[CornerRefinement::kNone]);
  EXPECT_LT(rms[CornerRefinement::kEdges], rms[CornerRefinement::kOpenCvSubpix]);
  EXPECT_LT(rms[CornerRefinement::kEdges], rms[CornerRefinement::kOpenCvContour]);
  EXPECT_LT(rms[CornerRefinement::kBoard], rms[CornerRefinement::kEdges]);
  EXPECT_LT(rms[CornerRefinement::kBoard], 0.1);
}

// OpenCV 4.6's interpolateCornersCharuco returns corners 0.5 px off; the adapter removes that.
// Close and frontal, where OpenCV's own cornerSubPix converges, the bare corners are unbiased.
TEST(Detect, OpenCvCharucoHalfPixelShiftIsRemoved) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 0.6, 0, 10, 5);
  const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k);
  DetectionOptions options;
  options.charuco_interpolation = CharucoInterpolation::kOpenCv;
  options.refine_charuco_corners = false;
  options.corner_refinement = CornerRefinement::kEdges;
  const Errors e = Measure(BoardDetector(rig, options).Detect(gray), rig, {cam_from_board}, k);
  EXPECT_GE(e.charuco, 100);
  EXPECT_LT(e.charuco_mean.norm(), 0.05) << e.charuco_mean.transpose();
  EXPECT_LT(e.charuco_rms, 0.2);
}

// Both ways of placing the ChArUco corners before the point-symmetry refinement end up equally
// accurate: OpenCV's interpolation, and the same homographies without its cornerSubPix.
TEST(Detect, CharucoInterpolationsAgree) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 1.1, -30, 10, 0);
  testing::RenderOptions render;
  render.blur_sigma_px = 0.7;
  render.noise_sigma = 2;
  const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k, render);
  for (const CharucoInterpolation interpolation :
       {CharucoInterpolation::kOpenCv, CharucoInterpolation::kLocalHomography}) {
    DetectionOptions options;
    options.charuco_interpolation = interpolation;
    const Errors e = Measure(BoardDetector(rig, options).Detect(gray), rig, {cam_from_board}, k);
    EXPECT_GE(e.charuco, 100);
    EXPECT_LE(e.charuco_max, 0.3);
    EXPECT_LE(e.marker_max, 0.3);
  }
}

// The simulator's path: the board texture (board_pattern.h) warped into the image by the
// homography of its documented mapping, supersampled 4x and area-averaged.
TEST(Detect, TextureWarpedViewMatchesTheMapping) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 1.0, -20, 15, 8);
  const BoardTexture texture = pattern.RenderTexture(10000, 2);
  // image ~ K [r1 r2 t] (x, y, 1); texture pixel = p (x + m) - 0.5.
  Eigen::Matrix3d image_from_board;
  const Eigen::Matrix3d r = cam_from_board.RotationMatrix();
  image_from_board.col(0) = r.col(0);
  image_from_board.col(1) = r.col(1);
  image_from_board.col(2) = cam_from_board.translation;
  Eigen::Matrix3d camera;
  camera << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  image_from_board = camera * image_from_board;
  const double p = texture.pixels_per_metre, m = texture.margin;
  Eigen::Matrix3d texture_from_board;
  texture_from_board << p, 0, p * m - 0.5, 0, p, p * m - 0.5, 0, 0, 1;
  constexpr int kSuper = 4;
  Eigen::Matrix3d big_from_image;  // pixel centre u maps to the centre of its 4 sub-pixels
  big_from_image << kSuper, 0, (kSuper - 1) / 2.0, 0, kSuper, (kSuper - 1) / 2.0, 0, 0, 1;
  const Eigen::Matrix3d big_from_texture =
      big_from_image * image_from_board * texture_from_board.inverse();
  cv::Mat warp(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) warp.at<double>(i, j) = big_from_texture(i, j);
  }
  cv::Mat big, gray;
  cv::warpPerspective(texture.image, big, warp, cv::Size(k.width * kSuper, k.height * kSuper),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(110));
  cv::resize(big, gray, cv::Size(k.width, k.height), 0, 0, cv::INTER_AREA);
  const Detection detection = BoardDetector(rig).Detect(gray);
  const Errors e = Measure(detection, rig, {cam_from_board}, k);
  std::printf("texture path: markers %d rms %.3f max %.3f px, ChArUco %d rms %.3f px\n", e.markers,
              e.marker_rms, e.marker_max, e.charuco, e.charuco_rms);
  EXPECT_GE(e.markers, 60);
  EXPECT_LE(e.marker_max, 0.3);
  EXPECT_LE(e.charuco_max, 0.3);
}

TEST(Detect, NoBoardInTheImage) {
  const RigSpec rig = OneBoard();
  cv::Mat gray(720, 1280, CV_8UC1, cv::Scalar(128));
  cv::randu(gray(cv::Rect(100, 100, 200, 200)), 0, 255);
  const Detection detection = BoardDetector(rig).Detect(gray);
  EXPECT_FALSE(detection.summary.success);
  EXPECT_THAT(detection.summary.message, HasSubstr("no marker of a considered board"));
  EXPECT_TRUE(detection.markers.empty());
  EXPECT_TRUE(detection.charuco_corners.empty());
  ASSERT_EQ(detection.summary.boards.size(), 1u);
  EXPECT_EQ(detection.summary.boards[0].markers_found, 0);
  EXPECT_EQ(detection.summary.boards[0].markers_expected, 63);
}

TEST(Detect, ViewsChooseAmongBoardsSharingIds) {
  const RigSpec rig = PaperCuboidRig();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 1.0, 15, -10, 0);
  const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k);
  const BoardDetector detector(rig);
  // View 2 sees the top face: every marker goes to "top", the others are not considered.
  const Detection top = detector.Detect(gray, 2);
  EXPECT_EQ(top.MarkersOf(1).size(), 63u);
  EXPECT_TRUE(top.MarkersOf(0).empty());
  EXPECT_FALSE(top.summary.boards[0].considered);
  EXPECT_THAT(top.summary.boards[0].note, HasSubstr("not assigned to view 2"));
  EXPECT_FALSE(top.summary.boards[1].ambiguous);
  EXPECT_EQ(top.CharucoCornersOf(1).size(), 104u);
  // Without a view the three identical boards are ambiguous; markers go to the first.
  const Detection any = detector.Detect(gray);
  EXPECT_EQ(any.MarkersOf(0).size(), 63u);
  for (const BoardDetectionStats& stats : any.summary.boards) {
    EXPECT_TRUE(stats.ambiguous);
    EXPECT_THAT(stats.note, HasSubstr("boards front, top and back share marker ids"));
  }
  // A view the rig does not list considers every board.
  EXPECT_TRUE(detector.Detect(gray, 9).summary.boards[2].considered);
}

TEST(Detect, BoardsWithDisjointIdsInOneImage) {
  RigSpec rig;
  rig.boards.resize(2);
  rig.boards[0].name = "left";
  rig.boards[1].name = "right";
  rig.boards[1].first_marker_id = 63;
  const BoardPattern left(rig.boards[0]), right(rig.boards[1]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const std::vector<Rigid3d> poses = {
      testing::LookAtBoard(rig.boards[0], 0.9, 20, 5, 0, {-0.16, 0}),
      testing::LookAtBoard(rig.boards[1], 1.0, -15, -5, 3, {0.17, 0.02})};
  const cv::Mat gray = testing::RenderGray({{&left, poses[0]}, {&right, poses[1]}}, k);
  const Detection detection = BoardDetector(rig).Detect(gray);
  EXPECT_EQ(detection.MarkersOf(0).size(), 63u);
  EXPECT_EQ(detection.MarkersOf(1).size(), 63u);
  for (const MarkerDetection* m : detection.MarkersOf(1)) EXPECT_GE(m->id, 63);
  const Errors e = Measure(detection, rig, poses, k);
  EXPECT_LE(e.marker_max, 0.3);
  for (int b = 0; b < 2; ++b) {
    const BoardPose pose = EstimateBoardPosePnp(detection, b, rig.boards[b], k);
    ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
    EXPECT_THAT(pose.cam_from_board, Rigid3dNear(poses[b], DegToRad(0.1), 0.001));
    EXPECT_FALSE(detection.summary.boards[b].ambiguous);
  }
}

TEST(Detect, BoardPartlyOutsideTheImage) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 0.8, 10, 0, 0, {0.47, 0.0});
  const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k);
  const Detection detection = BoardDetector(rig).Detect(gray);
  const Errors e = Measure(detection, rig, {cam_from_board}, k);
  EXPECT_GT(e.markers, 15);
  EXPECT_LT(e.markers, 63);
  EXPECT_LE(e.marker_max, 0.3);
  EXPECT_LE(e.charuco_max, 0.3);
  const BoardPose pose = EstimateBoardPosePnp(detection, 0, rig.boards[0], k);
  ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
  EXPECT_THAT(pose.cam_from_board, Rigid3dNear(cam_from_board, DegToRad(0.1), 0.001));
  // Every marker wholly in view is found on the plain image, so the markers the image border cuts
  // off do not send it to the (slow) sharpened pass; sharpening everything finds no more.
  int in_view = 0;
  for (int id = 0; id < rig.boards[0].NumMarkers(); ++id) {
    bool inside = true;
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector2d p =
          k.Project(cam_from_board * MarkerCornerInBoard(rig.boards[0], MakeLabel(id, j)));
      inside = inside && p.x() >= 3 && p.y() >= 3 && p.x() <= k.width - 4 && p.y() <= k.height - 4;
    }
    in_view += inside ? 1 : 0;
  }
  EXPECT_EQ(e.markers, in_view);
  EXPECT_FALSE(detection.summary.sharpened);
  DetectionOptions always;
  always.sharpen = SharpenMode::kAlways;
  EXPECT_EQ(BoardDetector(rig, always).Detect(gray).summary.boards[0].markers_found, e.markers);
}

// A lens with distortion (RealSense colour streams use inverse Brown-Conrady): the renderer and
// PnP both go through Intrinsics, so the pose is still exact.
TEST(Detect, DistortedLens) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  Intrinsics k = testing::D415ColorIntrinsics();
  k.model = DistortionModel::kInverseBrownConrady;
  k.coeffs = {0.06, -0.1, 0.0005, -0.0008, 0.03};
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 0.9, 20, 10, 0, {0.1, 0.06});
  testing::RenderOptions render;
  render.supersampling = 3;  // every sample undistorts by Newton's method: keep the test quick
  render.blur_sigma_px = 0.5;
  const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k, render);
  const Detection detection = BoardDetector(rig).Detect(gray);
  const Errors e = Measure(detection, rig, {cam_from_board}, k);
  EXPECT_EQ(e.markers, 63);
  EXPECT_LE(e.marker_max, 0.3);
  const BoardPose pose = EstimateBoardPosePnp(detection, 0, rig.boards[0], k);
  ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
  EXPECT_THAT(pose.cam_from_board, Rigid3dNear(cam_from_board, DegToRad(0.1), 0.001));
}

TEST(Detect, RgbImagesAndOptions) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(rig.boards[0], 0.7, 0, 20, 0);
  const ColorImage color = testing::RenderColor({{&pattern, cam_from_board}}, k);
  DetectionOptions options;
  options.sharpen = SharpenMode::kNever;
  options.refine_against_board = false;
  const Detection detection = BoardDetector(rig, options).Detect(color);
  EXPECT_GE(detection.MarkersOf(0).size(), 60u);
  EXPECT_EQ(detection.summary.boards[0].markers_recovered, 0);
  DetectionOptions bad;
  bad.min_adjacent_markers = 3;
  EXPECT_THROW(BoardDetector(rig, bad), std::invalid_argument);
  EXPECT_THROW(BoardDetector(rig).Detect(cv::Mat(10, 10, CV_32F)), std::invalid_argument);
  EXPECT_EQ(ParseCornerRefinement("board"), CornerRefinement::kBoard);
  EXPECT_EQ(ParseCornerRefinement("subpix"), std::nullopt);
}

TEST(Detect, SharpenIsThePapersKernel) {
  cv::Mat image(5, 5, CV_8UC1, cv::Scalar(100));
  image.at<uint8_t>(2, 2) = 110;
  const cv::Mat sharp = SharpenPaperKernel(image);
  // Centre: 9 * 110 - 8 * 100 = 190; a neighbour: 9 * 100 - 7 * 100 - 110 = 90; far: 100.
  EXPECT_EQ(sharp.at<uint8_t>(2, 2), 190);
  EXPECT_EQ(sharp.at<uint8_t>(1, 2), 90);
  EXPECT_EQ(sharp.at<uint8_t>(0, 0), 100);
  image.at<uint8_t>(2, 2) = 200;  // saturates
  EXPECT_EQ(SharpenPaperKernel(image).at<uint8_t>(2, 2), 255);
}

// The second pass searches the sharpened image only around the markers the first pass missed
// (when it found at least half of those in view; else the board's outline). On oblique views
// that leave a few markers to it, it finds every marker that sharpening the whole image first
// finds, each as accurately.
TEST(Detect, SharpenedSecondPassFindsWhatSharpeningEverythingFinds) {
  const RigSpec rig = OneBoard();
  const BoardPattern pattern(rig.boards[0]);
  const Intrinsics k = testing::D415ColorIntrinsics();
  testing::RenderOptions render;
  render.blur_sigma_px = 0.7;
  render.seed = 7;
  int from_second_pass = 0;
  for (const double noise : {2.0, 4.0}) {
    for (const auto& [distance_m, yaw_deg] :
         {std::pair{1.0, 35.0}, {1.0, 45.0}, {1.1, 40.0}, {0.9, 50.0}}) {
      SCOPED_TRACE(::testing::Message()
                   << distance_m << " m, " << yaw_deg << " deg, noise " << noise);
      render.noise_sigma = noise;
      const Rigid3d cam_from_board =
          testing::LookAtBoard(rig.boards[0], distance_m, yaw_deg, -10, 5);
      const cv::Mat gray = testing::RenderGray({{&pattern, cam_from_board}}, k, render);
      DetectionOptions plain, always;
      plain.sharpen = SharpenMode::kNever;
      always.sharpen = SharpenMode::kAlways;
      auto ids = [](const Detection& detection) {
        std::set<int> found;
        for (const MarkerDetection* m : detection.MarkersOf(0)) found.insert(m->id);
        return found;
      };
      const std::set<int> first = ids(BoardDetector(rig, plain).Detect(gray));
      const Detection detection = BoardDetector(rig).Detect(gray);
      const std::set<int> second = ids(detection);
      const Detection sharpened = BoardDetector(rig, always).Detect(gray);
      ASSERT_GE(2 * first.size(), 63u);  // the windows, not the outline, were searched
      EXPECT_TRUE(detection.summary.sharpened);
      for (const int id : first) EXPECT_TRUE(second.count(id)) << "marker " << id;
      for (const int id : ids(sharpened)) EXPECT_TRUE(second.count(id)) << "marker " << id;
      from_second_pass += static_cast<int>(second.size() - first.size());
      const Errors e = Measure(detection, rig, {cam_from_board}, k);
      EXPECT_LE(e.marker_max,
                std::max(0.3, Measure(sharpened, rig, {cam_from_board}, k).marker_max));
      EXPECT_LE(e.charuco_max, 0.3);
    }
  }
  std::printf("markers the second pass added: %d\n", from_second_pass);
  EXPECT_GE(from_second_pass, 50);  // 73 as written: 8 views, 1 to 16 markers each
}

// Markers the board's own layout contradicts are dropped: on a rendered view, markers 10 and 40
// swap places and marker 25 is turned a quarter in place, so the detector decodes two markers
// two and more squares from where their ids belong and one with its corners in the wrong order.
// (A steep simulated view once decoded one marker so; its 4 corners then carried errors of 14-18
// cm and the board's pose failed.) Everything else is kept, and the pose is as without the harm.
TEST(Detect, MarkersTheBoardContradictsAreDropped) {
  const RigSpec rig = OneBoard();
  const BoardSpec& spec = rig.boards[0];
  const BoardPattern pattern(spec);
  const Intrinsics k = testing::D415ColorIntrinsics();
  const Rigid3d cam_from_board = testing::LookAtBoard(spec, 0.8, 20, -10, 5);
  const cv::Mat clean = testing::RenderGray({{&pattern, cam_from_board}}, k);
  // A marker's outline in the image: its black square.
  auto quad = [&](int id) {
    std::vector<cv::Point2f> q;
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector2d uv =
          k.Project(cam_from_board * MarkerCornerInBoard(spec, MakeLabel(id, j)));
      q.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    }
    return q;
  };
  // Paints marker `from`'s image into marker `to`'s outline, its corners turned by `turn`.
  cv::Mat harmed = clean.clone();
  auto paint = [&](int from, int to, int turn) {
    std::vector<cv::Point2f> target = quad(to);
    std::rotate(target.begin(), target.begin() + turn, target.end());
    const cv::Mat warp = cv::getPerspectiveTransform(quad(from), target);
    cv::Mat moved, mask(clean.size(), CV_8U, cv::Scalar(0)), moved_mask;
    cv::warpPerspective(clean, moved, warp, clean.size(), cv::INTER_LINEAR);
    std::vector<cv::Point> source_outline;
    for (const cv::Point2f& p : quad(from)) source_outline.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillConvexPoly(mask, source_outline, cv::Scalar(255));
    cv::warpPerspective(mask, moved_mask, warp, clean.size(), cv::INTER_NEAREST);
    moved.copyTo(harmed, moved_mask);
  };
  paint(10, 40, 0);
  paint(40, 10, 0);
  paint(25, 25, 1);

  const BoardDetector detector(rig);
  const Detection detection = detector.Detect(harmed);
  std::set<int> found;
  for (const MarkerDetection* m : detection.MarkersOf(0)) found.insert(m->id);
  EXPECT_FALSE(found.count(10));
  EXPECT_FALSE(found.count(40));
  EXPECT_FALSE(found.count(25));
  EXPECT_EQ(found.size(), 60u);
  EXPECT_EQ(detection.summary.boards[0].markers_inconsistent, 3);
  // The dropped ones are kept aside, where they were found: 10 where 40 belongs, and so on.
  std::map<int, const MarkerDetection*> dropped;
  for (const MarkerDetection& m : detection.inconsistent_markers) dropped[m.id] = &m;
  ASSERT_EQ(dropped.size(), 3u);
  for (const auto& [id, painted_at, turn] : {std::tuple{10, 40, 0}, {40, 10, 0}, {25, 25, 1}}) {
    ASSERT_TRUE(dropped.count(id)) << id;
    EXPECT_EQ(dropped[id]->board, 0);
    // Decoded corner j sits where the painted marker's corner (j + turn) % 4 is (the decoder's
    // own corners, not refined: within 2 px; a neighbouring corner is a side, ~17 px, away).
    for (int j = 0; j < 4; ++j) {
      const std::vector<cv::Point2f> at = quad(painted_at);
      const cv::Point2f& expected = at[static_cast<size_t>((j + turn) % 4)];
      EXPECT_LT((dropped[id]->corners[j] - Eigen::Vector2d(expected.x, expected.y)).norm(), 2.0)
          << "marker " << id << " corner " << j;
    }
  }
  const Errors e = Measure(detection, rig, {cam_from_board}, k);
  EXPECT_LE(e.marker_max, 0.3);
  EXPECT_LE(e.charuco_max, 0.3);
  const BoardPose pose = EstimateBoardPosePnp(detection, 0, spec, k);
  ASSERT_TRUE(pose.summary.success) << pose.summary.reason;
  EXPECT_LE(1e3 * TranslationDistance(pose.cam_from_board, cam_from_board), 1.0);

  // Without the check the harm is kept: the markers are found where they were painted.
  DetectionOptions keep_all;
  keep_all.max_marker_inconsistency_sides = 0;
  const Detection kept = BoardDetector(rig, keep_all).Detect(harmed);
  EXPECT_GT(Measure(kept, rig, {cam_from_board}, k).marker_max, 10.0);
  // The annotation crosses them out in magenta (RGB 230, 40, 230), and only them.
  auto magenta_pixels = [&](const cv::Mat& gray, const std::vector<int>& ids) {
    cv::Mat canvas = gray.clone();
    DrawView(AnalyzeView(detector, gray, &k, nullptr, std::nullopt), rig, &k, &canvas);
    int count = 0;
    for (const int id : ids) {
      const cv::Rect box = cv::boundingRect(quad(id)) & cv::Rect(0, 0, canvas.cols, canvas.rows);
      for (int y = box.y; y < box.y + box.height; ++y) {
        for (int x = box.x; x < box.x + box.width; ++x) {
          const cv::Vec3b& p = canvas.at<cv::Vec3b>(y, x);
          count += p[0] > 180 && p[1] < 120 && p[2] > 180;
        }
      }
    }
    return count;
  };
  EXPECT_GT(magenta_pixels(harmed, {10, 40, 25}), 20);
  EXPECT_EQ(magenta_pixels(clean, {10, 40, 25}), 0);
  // And a clean view loses nothing.
  EXPECT_EQ(detector.Detect(clean).MarkersOf(0).size(), 63u);
  EXPECT_EQ(detector.Detect(clean).summary.boards[0].markers_inconsistent, 0);
}

}  // namespace
}  // namespace rgbdcal
