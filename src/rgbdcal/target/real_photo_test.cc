// Detection on real photographs with published reference corners: OpenCV's ChArUco tutorial
// photos and the gold marker corners of OpenCV's own tests (tests/data/opencv/README.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rgbdcal/target/view.h"

namespace rgbdcal {
namespace {

std::filesystem::path Photo(const char* name) {
  return std::filesystem::path(std::getenv("RGBDCAL_SOURCE_DIR")) / "tests/data/opencv" / name;
}

// The tutorial's board: CharucoBoard::create(5, 7, 0.04, 0.02, DICT_6X6_250).
RigSpec TutorialRig() {
  BoardSpec board;
  board.name = "tutorial";
  board.squares_x = 5;
  board.squares_y = 7;
  board.square_length = 0.04;
  board.marker_length = 0.02;
  board.dictionary = "DICT_6X6_250";
  RigSpec rig;
  rig.boards = {board};
  return rig;
}

// tutorial_camera_charuco.yml (OpenCV's calibration of these photos; OpenCV's k1 k2 p1 p2 k3 are
// the Brown-Conrady coefficients of sensor/intrinsics.h).
Intrinsics TutorialCamera() {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 452.51072219637672;
  k.fy = 456.76707935146891;
  k.cx = 317.70297317353277;
  k.cy = 277.75155919135995;
  k.model = DistortionModel::kBrownConrady;
  k.coeffs = {0.12136925618707872, -1.0854664722560681, 1.1786843796668460e-04,
              -4.6240686046485508e-04, 2.9542589406810080};
  return k;
}

using Gold = std::map<int, std::array<int, 8>>;  // id -> x0 y0 x1 y1 x2 y2 x3 y3

// CV_ArucoTutorial.can_find_choriginal: markers 0..16.
const Gold kChoriginal = {
    {0, {268, 77, 290, 80, 286, 97, 263, 94}},      {1, {360, 90, 382, 93, 379, 111, 357, 108}},
    {2, {211, 106, 233, 109, 228, 127, 205, 123}},  {3, {306, 120, 328, 124, 325, 142, 302, 138}},
    {4, {402, 135, 425, 139, 423, 157, 400, 154}},  {5, {247, 152, 271, 155, 267, 174, 242, 171}},
    {6, {347, 167, 371, 171, 369, 191, 344, 187}},  {7, {185, 185, 209, 189, 203, 210, 178, 206}},
    {8, {288, 201, 313, 206, 309, 227, 284, 223}},  {9, {393, 218, 418, 222, 416, 245, 391, 241}},
    {10, {223, 240, 250, 244, 244, 268, 217, 263}}, {11, {333, 258, 359, 262, 356, 286, 329, 282}},
    {12, {152, 281, 179, 285, 171, 312, 143, 307}}, {13, {267, 300, 294, 305, 289, 331, 261, 327}},
    {14, {383, 319, 410, 324, 408, 351, 380, 347}}, {15, {194, 347, 223, 352, 216, 382, 186, 377}},
    {16, {315, 368, 345, 373, 341, 403, 310, 398}},
};

// CV_ArucoTutorial.can_find_chocclusion: markers 0-10, 12 and 15 (the others are occluded).
const Gold kChocclusion = {
    {0, {301, 57, 322, 62, 317, 79, 295, 73}},      {1, {391, 80, 413, 85, 408, 103, 386, 97}},
    {2, {242, 79, 264, 85, 256, 102, 234, 96}},     {3, {334, 103, 357, 109, 352, 126, 329, 121}},
    {4, {428, 129, 451, 134, 448, 152, 425, 146}},  {5, {274, 128, 296, 134, 290, 153, 266, 147}},
    {6, {371, 154, 394, 160, 390, 180, 366, 174}},  {7, {208, 155, 232, 161, 223, 181, 199, 175}},
    {8, {309, 182, 333, 188, 327, 209, 302, 203}},  {9, {411, 210, 436, 216, 432, 238, 407, 231}},
    {10, {241, 212, 267, 219, 258, 242, 232, 235}}, {12, {167, 244, 194, 252, 183, 277, 156, 269}},
    {15, {202, 314, 230, 322, 220, 349, 191, 341}},
};

ColorImage ReadPhoto(const char* name) {
  const cv::Mat bgr = cv::imread(Photo(name).string(), cv::IMREAD_COLOR);
  EXPECT_FALSE(bgr.empty()) << Photo(name);
  ColorImage image;
  cv::cvtColor(bgr, image.data, cv::COLOR_BGR2RGB);
  return image;
}

struct Comparison {
  double mean_vs_gold = 0, worst_axis_vs_gold = 0;
  double mean_vs_calibrated = 0, gold_mean_vs_calibrated = 0;
  double pnp_rms_px = 0;
  int markers = 0;
};

// Detects with `options` and compares the gold markers' corners with the gold values and with
// the corners predicted by the published calibration and the PnP pose of the ChArUco corners.
Comparison Compare(const char* name, const Gold& gold, const DetectionOptions& options) {
  const RigSpec rig = TutorialRig();
  const BoardDetector detector(rig, options);
  const ColorImage photo = ReadPhoto(name);
  const Intrinsics k = TutorialCamera();
  const ViewResult view = AnalyzeView(detector, photo.data, &k, nullptr, std::nullopt);
  Comparison c;
  c.markers = static_cast<int>(view.detection.markers.size());
  const BoardViewResult& board = view.boards[0];
  EXPECT_TRUE(board.found) << board.reason;
  c.pnp_rms_px = board.pnp.summary.reprojection_rms_px;
  std::map<int, const MarkerDetection*> found;
  for (const MarkerDetection& m : view.detection.markers) found[m.id] = &m;
  int count = 0;
  for (const auto& [id, corners] : gold) {
    if (!found.count(id)) {
      ADD_FAILURE() << name << ": marker " << id << " not found";
      continue;
    }
    const MarkerDetection& m = *found[id];
    EXPECT_EQ(m.board, 0);
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector2d expected(corners[2 * j], corners[2 * j + 1]);
      const Eigen::Vector2d predicted = k.Project(
          board.pnp.cam_from_board * MarkerCornerInBoard(rig.boards[0], MakeLabel(id, j)));
      const Eigen::Vector2d d = m.corners[j] - expected;
      c.worst_axis_vs_gold = std::max(c.worst_axis_vs_gold, d.cwiseAbs().maxCoeff());
      c.mean_vs_gold += d.norm();
      c.mean_vs_calibrated += (m.corners[j] - predicted).norm();
      c.gold_mean_vs_calibrated += (expected - predicted).norm();
      ++count;
    }
  }
  c.mean_vs_gold /= count;
  c.mean_vs_calibrated /= count;
  c.gold_mean_vs_calibrated /= count;
  std::printf(
      "%s, refinement %s: %d markers; vs gold mean %.2f px, worst axis %.2f px; vs calibrated "
      "reprojection mean %.2f px (gold %.2f px); PnP RMS %.3f px\n",
      name, CornerRefinementName(options.corner_refinement), c.markers, c.mean_vs_gold,
      c.worst_axis_vs_gold, c.mean_vs_calibrated, c.gold_mean_vs_calibrated, c.pnp_rms_px);
  return c;
}

// OpenCV's gold corners are its detector's unrefined polygon corners; with refinement off and no
// sharpening ours are OpenCV's detector's, within the published 1 px.
TEST(RealPhoto, UnrefinedCornersMatchOpenCvsGold) {
  DetectionOptions raw;
  raw.sharpen = SharpenMode::kNever;
  raw.corner_refinement = CornerRefinement::kNone;
  for (const auto& [name, gold] : {std::pair{"choriginal.jpg", &kChoriginal},
                                   std::pair{"chocclusion_original.jpg", &kChocclusion}}) {
    const Comparison c = Compare(name, *gold, raw);
    EXPECT_LE(c.worst_axis_vs_gold, 1.0) << name;
    EXPECT_LT(c.pnp_rms_px, 0.5) << name;
  }
}

// Those polygon corners lie ~0.75 px inside the markers (they are the outermost dark pixels).
// Refined corners agree with the published calibration instead: the corners it predicts from the
// PnP pose of the ChArUco corners. kEdges does not use the ChArUco corners, so that agreement is
// independent evidence; kBoard (the default) derives marker corners from them.
TEST(RealPhoto, RefinedCornersAgreeWithThePublishedCalibration) {
  for (const auto& [name, gold] : {std::pair{"choriginal.jpg", &kChoriginal},
                                   std::pair{"chocclusion_original.jpg", &kChocclusion}}) {
    for (const CornerRefinement refinement : {CornerRefinement::kEdges, CornerRefinement::kBoard}) {
      DetectionOptions options;
      options.corner_refinement = refinement;
      const Comparison c = Compare(name, *gold, options);
      EXPECT_GE(c.markers, static_cast<int>(gold->size())) << name;
      EXPECT_LT(c.mean_vs_calibrated, refinement == CornerRefinement::kBoard ? 0.25 : 0.5) << name;
      EXPECT_LT(c.mean_vs_calibrated, 0.5 * c.gold_mean_vs_calibrated) << name;
      EXPECT_LE(c.worst_axis_vs_gold, 2.0) << name;
      EXPECT_LT(c.pnp_rms_px, 0.3) << name;
    }
  }
}

}  // namespace
}  // namespace rgbdcal
