// `rgbdcal detect` through the real CLI on synthetic views with known truth (a PNG with
// intrinsics, an aligned image folder, a .bag recording), on a view without the board, and on bad
// input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/target/rig.h"
#include "rgbdcal/target/synthetic_view.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

fs::path Rig(const char* name) {
  return fs::path(std::getenv("RGBDCAL_SOURCE_DIR")) / "data/rigs" / name;
}

Rigid3d PoseFromJson(const json& rows) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = rows.at(r).at(c).get<double>();
  }
  return Rigid3d::FromMatrix(m);
}

void WritePng(const fs::path& path, const cv::Mat& gray) {
  ASSERT_TRUE(cv::imwrite(path.string(), gray));
}

void WriteIntrinsics(const fs::path& path, const Intrinsics& k) {
  std::ofstream(path) << IntrinsicsToJson(k).dump(2);
}

struct Scene {
  BoardSpec board;
  Intrinsics k = D415ColorIntrinsics();
  Rigid3d cam_from_board;
};

Scene OneMetreView() {
  Scene scene;
  scene.cam_from_board = LookAtBoard(scene.board, 1.0, 20, -10, 5, {0.03, 0.02});
  return scene;
}

json RunJson(const std::vector<std::string>& args) {
  const CliResult result = RunCli(args);
  EXPECT_EQ(result.exit_code, 0) << result.err;
  return json::parse(result.out);
}

TEST(DetectCli, ImageWithIntrinsicsGivesThePose) {
  TempDir dir("e2e_detect_image");
  const Scene scene = OneMetreView();
  const BoardPattern pattern(scene.board);
  RenderOptions render;
  render.blur_sigma_px = 0.6;
  render.noise_sigma = 2;
  WritePng(dir / "view.png", RenderGray({{&pattern, scene.cam_from_board}}, scene.k, render));
  WriteIntrinsics(dir / "k.json", scene.k);
  const json out =
      RunJson({"detect", (dir / "view.png").string(), "--rig", Rig("handeye-board.yaml").string(),
               "--intrinsics", (dir / "k.json").string(), "--json", "--annotate",
               (dir / "annotated.png").string()});
  ASSERT_EQ(out["boards"].size(), 1u);
  const json& board = out["boards"][0];
  EXPECT_EQ(board["name"], "board");
  EXPECT_TRUE(board["found"].get<bool>()) << board["reason"];
  EXPECT_EQ(board["corners_used"], 104);
  EXPECT_LT(board["reprojection_rms_px"].get<double>(), 0.2);
  EXPECT_THAT(PoseFromJson(board["cam_from_board"]),
              Rigid3dNear(scene.cam_from_board, DegToRad(0.1), 0.001));
  EXPECT_EQ(board["diagnostics"]["markers_found"], 63);
  // Marker corners against the projected truth.
  ASSERT_EQ(out["markers"].size(), 63u);
  double worst = 0;
  for (const json& marker : out["markers"]) {
    EXPECT_EQ(marker["board"], "board");
    ASSERT_EQ(marker["corners"].size(), 4u);
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector2d uv(marker["corners"][j][0].get<double>(),
                               marker["corners"][j][1].get<double>());
      const Eigen::Vector2d truth =
          scene.k.Project(scene.cam_from_board *
                          MarkerCornerInBoard(scene.board, MakeLabel(marker["id"].get<int>(), j)));
      worst = std::max(worst, (uv - truth).norm());
    }
  }
  EXPECT_LT(worst, 0.3);
  ASSERT_EQ(out["charuco_corners"].size(), 104u);
  for (const char* key : {"id", "board", "uv"})
    EXPECT_TRUE(out["charuco_corners"][0].contains(key));
  // The annotated image, written whole.
  const cv::Mat annotated = cv::imread((dir / "annotated.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(annotated.cols, scene.k.width);
  EXPECT_EQ(annotated.channels(), 3);
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr("tmp")));
  }
}

TEST(DetectCli, AlignedImageFolderGivesDepthAndRgbdPose) {
  TempDir dir("e2e_detect_folder");
  const Scene scene = OneMetreView();
  const BoardPattern pattern(scene.board);
  ImageFolderMetadata metadata;
  metadata.geometry.color_intrinsics = scene.k;
  metadata.geometry.depth_intrinsics = scene.k;
  metadata.geometry.depth_aligned_to_color = true;
  RgbdFrame frame;
  frame.color = RenderColor({{&pattern, scene.cam_from_board}}, scene.k);
  frame.depth = AddDepthNoise(RenderDepth({{&pattern, scene.cam_from_board}}, scene.k), {});
  WriteImageFolder(dir / "view", metadata, {frame});
  const json out = RunJson(
      {"detect", (dir / "view").string(), "--rig", Rig("handeye-board.yaml").string(), "--json"});
  EXPECT_EQ(out["frame"], 0);
  const json& board = out["boards"][0];
  EXPECT_TRUE(board["found"].get<bool>()) << board["reason"];
  const json& rgbd = board["diagnostics"]["rgbd"];
  ASSERT_TRUE(rgbd["found"].get<bool>()) << rgbd["reason"];
  EXPECT_THAT(PoseFromJson(rgbd["cam_from_board"]),
              Rigid3dNear(scene.cam_from_board, DegToRad(0.3), 0.002));
  EXPECT_EQ(out["depth"]["mode"], "robust");
  EXPECT_EQ(out["labelled_corners"].size(), 252u);
  EXPECT_GT(out["depth"]["corners_with_point"].get<int>(), 245);
  // The paper's labels: same corners, fewer with depth or equal.
  const json paper = RunJson({"detect", (dir / "view").string(), "--rig",
                              Rig("handeye-board.yaml").string(), "--json", "--labels", "paper"});
  EXPECT_EQ(paper["depth"]["mode"], "paper");
  EXPECT_LE(paper["depth"]["corners_with_point"].get<int>(),
            out["depth"]["corners_with_point"].get<int>());
}

// A dataset recording: the camera position comes from the file name, the cuboid's views say which
// face it sees, and depth that is not aligned is left out with a note.
TEST(DetectCli, BagRecordingOfTheCuboid) {
  TempDir dir("e2e_detect_bag");
  const RigSpec rig = PaperCuboidRig();
  const BoardPattern pattern(rig.boards[0]);
  const RgbdGeometry geometry = D415Geometry(640, 360);
  const Intrinsics& k = geometry.color_intrinsics;
  const Rigid3d cam_from_top = LookAtBoard(rig.boards[1], 0.55, 0, 25, 0);
  std::vector<RgbdFrame> frames(2);
  for (size_t i = 0; i < frames.size(); ++i) {
    frames[i].color = RenderColor({{&pattern, cam_from_top}}, k);
    frames[i].color.stamp = {200 + i, 1001.0 + 33.0 * i};
    frames[i].depth =
        DepthImage(geometry.depth_intrinsics.width, geometry.depth_intrinsics.height, 0.001);
    frames[i].depth.stamp = {100 + i, 1000.0 + 33.0 * i};
  }
  WriteRgbdBag(dir / "cell_2_1.bag", geometry, frames);
  const json out = RunJson({"detect", (dir / "cell_2_1.bag").string(), "--rig",
                            Rig("paper-cuboid.yaml").string(), "--frame", "1", "--json"});
  EXPECT_EQ(out["view"], 2);
  EXPECT_EQ(out["view_source"], "file name");
  EXPECT_EQ(out["frame"], 1);
  ASSERT_EQ(out["boards"].size(), 3u);
  EXPECT_FALSE(out["boards"][0]["found"].get<bool>());
  EXPECT_THAT(out["boards"][0]["reason"].get<std::string>(), HasSubstr("not assigned to view 2"));
  EXPECT_TRUE(out["boards"][1]["found"].get<bool>()) << out["boards"][1]["reason"];
  EXPECT_THAT(PoseFromJson(out["boards"][1]["cam_from_board"]),
              Rigid3dNear(cam_from_top, DegToRad(0.2), 0.002));
  EXPECT_THAT(out["depth"]["note"].get<std::string>(), HasSubstr("not aligned"));
  // --view overrides the file name.
  const json front = RunJson({"detect", (dir / "cell_2_1.bag").string(), "--rig",
                              Rig("paper-cuboid.yaml").string(), "--view", "0", "--json"});
  EXPECT_TRUE(front["boards"][0]["found"].get<bool>());
  EXPECT_FALSE(front["boards"][1]["found"].get<bool>());
}

TEST(DetectCli, ViewWithoutTheBoardIsNotAnError) {
  TempDir dir("e2e_detect_empty");
  WritePng(dir / "wall.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)));
  const CliResult json_result = RunCli({"detect", (dir / "wall.png").string(), "--rig",
                                        Rig("handeye-board.yaml").string(), "--json"});
  ASSERT_EQ(json_result.exit_code, 0) << json_result.err;
  const json out = json::parse(json_result.out);
  EXPECT_FALSE(out["boards"][0]["found"].get<bool>());
  EXPECT_TRUE(out["boards"][0]["cam_from_board"].is_null());
  EXPECT_THAT(out["boards"][0]["reason"].get<std::string>(),
              HasSubstr("no marker of this board found"));
  EXPECT_TRUE(out["markers"].empty());
  const CliResult text =
      RunCli({"detect", (dir / "wall.png").string(), "--rig", Rig("handeye-board.yaml").string()});
  EXPECT_EQ(text.exit_code, 0);
  EXPECT_THAT(text.out, HasSubstr("not found"));
  EXPECT_THAT(text.out, HasSubstr("no camera intrinsics"));
}

TEST(DetectCli, BadInputIsOneLineNamingTheFileAndExitTwo) {
  TempDir dir("e2e_detect_bad");
  const Scene scene = OneMetreView();
  WritePng(dir / "ok.png", cv::Mat(720, 1280, CV_8UC1, cv::Scalar(90)));
  std::ofstream(dir / "text.png") << "not an image\n";
  std::ofstream(dir / "typo.yaml") << "boards:\n  - name: b\n    squares_x: 14\n    squares_y: 9\n"
                                      "    square_length: 0.02\n    marker_length: 0.01556\n"
                                      "    dictionary: DICT_5X5_250\n    colour: red\n";
  std::ofstream(dir / "zero.yaml") << "boards:\n  - name: b\n    squares_x: 0\n    squares_y: 9\n"
                                      "    square_length: 0.02\n    marker_length: 0.01556\n"
                                      "    dictionary: DICT_5X5_250\n";
  std::ofstream(dir / "bad.json") << "{\"width\": 1280}";
  Intrinsics small = scene.k;
  small.width = 640;
  small.height = 480;
  WriteIntrinsics(dir / "small.json", small);
  const std::string rig = Rig("handeye-board.yaml").string();
  const std::string ok = (dir / "ok.png").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"detect", (dir / "missing.png").string(), "--rig", rig}, "missing.png: does not exist"},
      {{"detect", (dir / "text.png").string(), "--rig", rig},
       "text.png: cannot be read as an image"},
      {{"detect", ok, "--rig", (dir / "typo.yaml").string()},
       "typo.yaml: boards[0].colour: unknown key"},
      {{"detect", ok, "--rig", (dir / "zero.yaml").string()}, "squares_x: must be at least 2"},
      {{"detect", ok, "--rig", (dir / "nope.yaml").string()}, "nope.yaml: does not exist"},
      {{"detect", ok, "--rig", rig, "--intrinsics", (dir / "bad.json").string()}, "bad.json"},
      {{"detect", ok, "--rig", rig, "--intrinsics", (dir / "small.json").string()},
       "small.json: the colour image is 1280x720 but the intrinsics are for 640x480"},
      {{"detect", ok, "--rig", rig, "--annotate", (dir / "no/such/dir/a.png").string()}, "a.png"},
  };
  for (const auto& [args, expected] : cases) {
    const CliResult result = RunCli(args);
    EXPECT_EQ(result.exit_code, 2) << expected << "\n" << result.err;
    EXPECT_THAT(result.err, HasSubstr(expected));
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_EQ(result.out, "");
  }
  // A usage error: the rig is required.
  EXPECT_EQ(RunCli({"detect", ok}).exit_code, 2);
}

}  // namespace
}  // namespace rgbdcal::testing
