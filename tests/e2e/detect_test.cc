// `rgbdcal detect` through the real CLI on synthetic views with known truth (a PNG with
// intrinsics, an aligned image folder, a .bag recording), on a view without the board, and on bad
// input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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
  // The same camera from a hand-eye result's top-level color_intrinsics (YAML) gives the same pose.
  std::ofstream(dir / "handeye.yaml")
      << "configuration: eye_in_hand\ncolor_intrinsics: " << IntrinsicsToJson(scene.k).dump()
      << "\n";
  const json from_yaml =
      RunJson({"detect", (dir / "view.png").string(), "--rig", Rig("handeye-board.yaml").string(),
               "--intrinsics", (dir / "handeye.yaml").string(), "--json"});
  EXPECT_EQ(from_yaml["boards"][0]["cam_from_board"], board["cam_from_board"]);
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
  // A view the rig does not have is a slip, named, not a silent look at every board.
  const CliResult unknown = RunCli({"detect", (dir / "cell_2_1.bag").string(), "--rig",
                                    Rig("paper-cuboid.yaml").string(), "--view", "9"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--view 9 is not one of the rig's views (0, 1, 2, 3, 4, 5)"));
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
  std::ofstream(dir / "big.yaml") << "boards:\n  - name: b\n    squares_x: 14\n    squares_y: 9\n"
                                     "    square_length: 0.02\n    marker_length: 0.02\n"
                                     "    dictionary: DICT_5X5_250\n";
  std::ofstream(dir / "dict.yaml") << "boards:\n  - name: b\n    squares_x: 14\n    squares_y: 9\n"
                                      "    square_length: 0.02\n    marker_length: 0.01556\n"
                                      "    dictionary: DICT_5X5_2500\n";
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
      {{"detect", ok, "--rig", (dir / "big.yaml").string()},
       "marker_length: must be smaller than square_length"},
      {{"detect", ok, "--rig", (dir / "dict.yaml").string()}, "unknown dictionary 'DICT_5X5_2500'"},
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

// The simulator's paper cuboid cell through the CLI, against its truth.json: `simulate`, then
// `detect` on every recording (marker corners, PnP pose), then `export --align` and `detect
// --labels paper|robust` on the aligned frames (3-D corners).
struct CellStats {
  int views = 0;
  int markers = 0, markers_expected = 0;
  double corner_rms_px = 0, corner_max_px = 0;  // marker corners vs the projected truth
  double pose_max_mm = 0, pose_max_deg = 0;     // PnP cam_from_board vs the truth
  double pose_rms_mm = 0, pose_rms_deg = 0;
  double min_distance_m = 1e9, max_distance_m = 0;  // camera to board centre
};

// Error statistics of a set of distances (metres).
struct Errors {
  std::vector<double> values_m;

  double Mean() const {
    double sum = 0;
    for (const double e : values_m) sum += e;
    return values_m.empty() ? 0 : sum / static_cast<double>(values_m.size());
  }
  double Rms() const {
    double sum = 0;
    for (const double e : values_m) sum += e * e;
    return values_m.empty() ? 0 : std::sqrt(sum / static_cast<double>(values_m.size()));
  }
  double Median() const {
    std::vector<double> sorted = values_m;
    std::sort(sorted.begin(), sorted.end());
    return sorted.empty() ? 0 : sorted[sorted.size() / 2];
  }
  double Max() const {
    return values_m.empty() ? 0 : *std::max_element(values_m.begin(), values_m.end());
  }
};

// 3-D corners of one label mode against the truth, in the colour camera's frame.
struct CornerErrors {
  Errors vs_truth;
  // Against the truth as the simulated sensor's depth-scale bias (truth.json) displaces it: what
  // is left is the labelling's own error (the bias is the sensor's and the same for both modes).
  Errors vs_biased_truth;
  int without_point = 0;
};

struct CellRun {
  CellStats stats;
  CornerErrors paper, robust;
};

json ReadJsonFile(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

Eigen::Vector3d Vector(const json& xyz) {
  return Eigen::Vector3d(xyz.at(0).get<double>(), xyz.at(1).get<double>(), xyz.at(2).get<double>());
}

// 3-D corners of one aligned view vs the truth, in the colour camera's frame. Depth is scaled by
// (1 + depth_scale_bias) in the depth camera's frame.
void AddCornerErrors(const json& out, const json& truth_corners, const Rigid3d& cam_from_base,
                     const Rigid3d& color_from_depth, double depth_scale_bias,
                     const std::string& board, CornerErrors* errors) {
  const Rigid3d depth_from_color = color_from_depth.Inverse();
  for (const json& corner : out.at("labelled_corners")) {
    if (corner.at("board") != board) continue;
    if (corner.at("point_m").is_null()) {
      ++errors->without_point;
      continue;
    }
    const Eigen::Vector3d truth =
        cam_from_base * Vector(truth_corners.at(std::to_string(corner.at("label").get<int>())));
    const Eigen::Vector3d biased =
        color_from_depth * ((1 + depth_scale_bias) * (depth_from_color * truth));
    const Eigen::Vector3d point = Vector(corner.at("point_m"));
    errors->vs_truth.values_m.push_back((point - truth).norm());
    errors->vs_biased_truth.values_m.push_back((point - biased).norm());
  }
}

CellRun RunSimulatedCell(const std::string& noise) {
  TempDir dir("e2e_detect_cell_" + noise);
  const fs::path data = dir / "data";
  const CliResult simulated =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--out", data.string(), "--sets", "1",
              "--frames", "1", "--seed", "1", "--noise", noise});
  EXPECT_EQ(simulated.exit_code, 0) << simulated.err;
  const json truth = ReadJsonFile(data / "truth.json");
  const Rigid3d base_from_rig = RigidFromJson(truth.at("base_from_rig"), "truth", "base_from_rig");
  const Rigid3d color_from_depth =
      RigidFromJson(truth.at("color_from_depth"), "truth", "color_from_depth");
  const double depth_scale_bias = truth.at("depth_scale_bias").get<double>();
  const std::string rig = (data / "rgbdcal.yaml").string();
  CellRun run;
  CellStats& s = run.stats;
  double sum_sq_px = 0, sum_sq_mm = 0, sum_sq_deg = 0;
  int corners = 0;
  for (const json& view : truth.at("views")) {
    const std::string stem = view.at("file");
    const std::string board = view.at("board");
    const json& truth_board = truth.at("boards").at(board);
    const json& truth_corners = truth_board.at("corners_in_base");
    const Rigid3d cam_from_base =
        RigidFromJson(view.at("base_from_cam"), "truth", "base_from_cam").Inverse();
    const Rigid3d cam_from_board =
        cam_from_base * base_from_rig *
        RigidFromJson(truth_board.at("rig_from_board"), "truth", "rig_from_board");

    const json out = RunJson({"detect", (data / (stem + ".bag")).string(), "--rig", rig, "--json"});
    const Intrinsics k = IntrinsicsFromJson(out.at("intrinsics"), stem, "intrinsics");
    ++s.views;
    for (const json& b : out.at("boards")) {
      if (b.at("name") != board) continue;
      EXPECT_TRUE(b.at("found").get<bool>()) << stem << ": " << b.at("reason");
      if (!b.at("found").get<bool>()) continue;
      s.markers += b.at("diagnostics").at("markers_found").get<int>();
      s.markers_expected += b.at("diagnostics").at("markers_expected").get<int>();
      const Rigid3d estimate = PoseFromJson(b.at("cam_from_board"));
      const double mm = 1e3 * TranslationDistance(estimate, cam_from_board);
      const double deg = RadToDeg(RotationDistanceRad(estimate, cam_from_board));
      s.pose_max_mm = std::max(s.pose_max_mm, mm);
      s.pose_max_deg = std::max(s.pose_max_deg, deg);
      sum_sq_mm += mm * mm;
      sum_sq_deg += deg * deg;
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // of the board's marker corners
      for (const auto& [label, xyz] : truth_corners.items()) centre += Vector(xyz);
      const double distance =
          (cam_from_base * (centre / static_cast<double>(truth_corners.size()))).norm();
      s.min_distance_m = std::min(s.min_distance_m, distance);
      s.max_distance_m = std::max(s.max_distance_m, distance);
    }
    for (const json& marker : out.at("markers")) {
      if (marker.at("board") != board) continue;
      for (int j = 0; j < 4; ++j) {
        const int label = marker.at("id").get<int>() * 4 + j;
        const Eigen::Vector2d uv(marker.at("corners").at(j).at(0).get<double>(),
                                 marker.at("corners").at(j).at(1).get<double>());
        const double px =
            (uv - k.Project(cam_from_base * Vector(truth_corners.at(std::to_string(label)))))
                .norm();
        s.corner_max_px = std::max(s.corner_max_px, px);
        sum_sq_px += px * px;
        ++corners;
      }
    }

    // 3-D corners: depth aligned to colour by the exporter, both label modes.
    const fs::path aligned = dir / ("aligned_" + stem);
    const CliResult exported =
        RunCli({"export", (data / (stem + ".bag")).string(), "--out", aligned.string(), "--align"});
    EXPECT_EQ(exported.exit_code, 0) << exported.err;
    const std::string camera = std::to_string(view.at("camera").get<int>());
    for (const auto& [mode, errors] :
         {std::pair{"paper", &run.paper}, std::pair{"robust", &run.robust}}) {
      const json labelled = RunJson(
          {"detect", aligned.string(), "--rig", rig, "--view", camera, "--labels", mode, "--json"});
      EXPECT_EQ(labelled.at("depth").at("mode"), mode);
      AddCornerErrors(labelled, truth_corners, cam_from_base, color_from_depth, depth_scale_bias,
                      board, errors);
    }
  }
  s.corner_rms_px = corners > 0 ? std::sqrt(sum_sq_px / corners) : 0;
  s.pose_rms_mm = s.views > 0 ? std::sqrt(sum_sq_mm / s.views) : 0;
  s.pose_rms_deg = s.views > 0 ? std::sqrt(sum_sq_deg / s.views) : 0;
  std::printf(
      "simulated cell, noise %s: %d views at %.2f-%.2f m, markers %d/%d, marker corners rms %.3f "
      "max %.3f px, PnP pose rms %.3f mm %.4f deg, max %.3f mm %.4f deg\n",
      noise.c_str(), s.views, s.min_distance_m, s.max_distance_m, s.markers, s.markers_expected,
      s.corner_rms_px, s.corner_max_px, s.pose_rms_mm, s.pose_rms_deg, s.pose_max_mm,
      s.pose_max_deg);
  std::printf("  3-D corners (depth-scale bias of the simulated sensor: %+.2f %%):\n",
              100 * depth_scale_bias);
  for (const auto& [mode, e] : {std::pair{"paper", &run.paper}, std::pair{"robust", &run.robust}}) {
    const Errors& t = e->vs_truth;
    const Errors& b = e->vs_biased_truth;
    std::printf(
        "    %-6s: %zu with a point, %d without; vs truth mean %.2f median %.2f rms %.2f max %.2f "
        "mm; bias removed mean %.2f median %.2f rms %.2f max %.2f mm\n",
        mode, t.values_m.size(), e->without_point, 1e3 * t.Mean(), 1e3 * t.Median(), 1e3 * t.Rms(),
        1e3 * t.Max(), 1e3 * b.Mean(), 1e3 * b.Median(), 1e3 * b.Rms(), 1e3 * b.Max());
  }
  return run;
}

// The acceptance figures on the simulator's noise-free views: every marker of the board
// each camera faces, marker corners within 0.3 px of the truth, the PnP pose within 1 mm and
// 0.1 deg (the cameras stand ~1 m from their boards).
TEST(DetectCli, SimulatedCellWithoutNoiseMeetsTheTolerances) {
  const CellRun run = RunSimulatedCell("none");
  const CellStats& s = run.stats;
  EXPECT_EQ(s.views, 6);
  EXPECT_EQ(s.markers, s.markers_expected);
  EXPECT_EQ(s.markers_expected, 6 * 63);
  EXPECT_LT(s.corner_max_px, 0.3);
  EXPECT_LT(s.pose_max_mm, 1.0);
  EXPECT_LT(s.pose_max_deg, 0.1);
  EXPECT_LT(s.max_distance_m, 1.3);
  // Exact depth: robust places every corner, to well under a millimetre.
  EXPECT_EQ(run.robust.without_point, 0);
  EXPECT_LT(run.robust.vs_truth.Max(), 1e-3);
}

// With the simulator's D415 noise: the figures are printed for the note; the robust labels beat
// the paper's program's (depth at the rounded pixel) on the 3-D corner error.
TEST(DetectCli, SimulatedCellWithD415NoiseRobustLabelsBeatThePapers) {
  const CellRun run = RunSimulatedCell("d415");
  const CellStats& s = run.stats;
  EXPECT_EQ(s.views, 6);
  EXPECT_GE(s.markers, s.markers_expected - 6);
  EXPECT_LT(s.corner_max_px, 1.0);
  EXPECT_LT(s.pose_max_mm, 5.0);
  EXPECT_LT(s.pose_max_deg, 0.5);
  ASSERT_GT(run.paper.vs_truth.values_m.size(), 1000u);
  EXPECT_GE(run.robust.vs_truth.values_m.size(), run.paper.vs_truth.values_m.size());
  // Against the truth (the sensor's scale bias included, which neither mode can remove): robust
  // is better on average and has no flying-pixel outliers.
  EXPECT_LT(run.robust.vs_truth.Mean(), run.paper.vs_truth.Mean());
  EXPECT_LT(run.robust.vs_truth.Rms(), run.paper.vs_truth.Rms());
  EXPECT_LT(run.robust.vs_truth.Max(), run.paper.vs_truth.Max());
  // The labelling's own error (bias removed): robust beats paper on every statistic.
  EXPECT_LT(run.robust.vs_biased_truth.Mean(), run.paper.vs_biased_truth.Mean());
  EXPECT_LT(run.robust.vs_biased_truth.Median(), run.paper.vs_biased_truth.Median());
  EXPECT_LT(run.robust.vs_biased_truth.Rms(), run.paper.vs_biased_truth.Rms());
  EXPECT_LT(run.robust.vs_biased_truth.Max(), run.paper.vs_biased_truth.Max());
}

// `rgbdcal board` prints the rig's boards; the PNG it writes, read back by `rgbdcal detect`, is the
// board the rig file describes: every marker and ChArUco corner found.
TEST(BoardCli, PrintedBoardsAreFoundByDetect) {
  TempDir dir("e2e_board");
  const CliResult run = RunCli({"board", Rig("paper-cuboid.yaml").string(), "--out",
                                (dir / "boards").string(), "--dpi", "150", "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json out = json::parse(run.out);
  ASSERT_EQ(out["boards"].size(), 3u);
  EXPECT_EQ(out["boards"][0]["board"], "front");
  EXPECT_EQ(out["boards"][0]["plate_mm"], json({300.0, 200.0}));
  EXPECT_EQ(out["boards"][0]["png_px"], json({1772, 1181}));  // 300 x 200 mm at 5906 px/m
  EXPECT_EQ(out["boards"][1]["same_artwork_as"], "front");
  for (const char* name : {"front", "top", "back"}) {
    EXPECT_TRUE(fs::exists(dir / "boards" / (std::string(name) + ".svg"))) << name;
  }
  const std::string png = (dir / "boards" / "front.png").string();
  const cv::Mat image = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.cols, 1772);
  ASSERT_EQ(image.rows, 1181);
  const CliResult detect =
      RunCli({"detect", png, "--rig", Rig("paper-cuboid.yaml").string(), "--view", "0", "--json"});
  ASSERT_EQ(detect.exit_code, 0) << detect.err;
  const json found = json::parse(detect.out)["boards"][0];
  EXPECT_EQ(found["name"], "front");
  EXPECT_EQ(found["diagnostics"]["markers_found"], 63);
  EXPECT_EQ(found["diagnostics"]["charuco_corners"], 104);

  // Only the boards asked for; the text output says how to check the print.
  const CliResult one = RunCli({"board", Rig("paper-double-sided.yaml").string(), "--out",
                                (dir / "one").string(), "--board", "back"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_THAT(one.out, HasSubstr("back: plate 300 x 200 mm"));
  EXPECT_THAT(one.out, HasSubstr("should span 280 mm"));
  EXPECT_TRUE(fs::exists(dir / "one" / "back.png"));
  EXPECT_FALSE(fs::exists(dir / "one" / "front.png"));
}

TEST(BoardCli, BadInputIsOneLineAndWritesNothing) {
  TempDir dir("e2e_board_bad");
  std::ofstream(dir / "file") << "x\n";
  // A plate of 4 x 4 m: 2^28 pixels are exceeded at 1200 dpi.
  std::ofstream(dir / "huge.yaml") << "boards:\n  - name: wall\n    squares_x: 40\n"
                                      "    squares_y: 40\n    square_length: 0.1\n"
                                      "    marker_length: 0.07\n    dictionary: DICT_6X6_1000\n";
  const std::string rig = Rig("paper-cuboid.yaml").string();
  const std::string out = (dir / "out").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"board", (dir / "missing.yaml").string(), "--out", out}, "missing.yaml"},
      {{"board", rig, "--out", out, "--board", "side"},
       "has no board 'side' (its boards: front, top, back)"},
      {{"board", rig, "--out", out, "--dpi", "10"}, "--dpi"},
      {{"board", rig, "--out", (dir / "file").string()}, "file"},
      {{"board", (dir / "huge.yaml").string(), "--out", out, "--dpi", "1200"},
       "board 'wall' at 1200"},
  };
  for (const auto& [args, message] : cases) {
    const CliResult run = RunCli(args);
    EXPECT_EQ(run.exit_code, 2) << args[1] << ": " << run.err;
    EXPECT_THAT(run.err, HasSubstr(message)) << args[1];
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_FALSE(fs::exists(out)) << args[1];
  }
}

}  // namespace
}  // namespace rgbdcal::testing
