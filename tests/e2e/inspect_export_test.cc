// `rgbdcal inspect` and `rgbdcal export` on the real SDK sample, simulated-format recordings and
// bad input, through the real CLI.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path SampleBag() {
  return fs::path(std::getenv("RGBDCAL_SOURCE_DIR")) /
         "tests/data/realsense/single_depth_color_640x480.bag";
}

size_t CountLines(const std::string& text) { return std::count(text.begin(), text.end(), '\n'); }

TEST(Inspect, SummarisesTheSdkSample) {
  const CliResult result = RunCli({"inspect", SampleBag().string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("Intel RealSense D435"));
  EXPECT_THAT(result.out, HasSubstr("Depth_0     640x480 Z16"));
  EXPECT_THAT(result.out, HasSubstr("Color_0     640x480 RGB8"));
  EXPECT_THAT(result.out, HasSubstr("file version 3"));
  EXPECT_THAT(result.out, HasSubstr("t = [14.311 0.602 0.611] mm"));
}

TEST(Inspect, JsonHasTheDocumentedKeys) {
  const CliResult result = RunCli({"inspect", SampleBag().string(), "--json"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  EXPECT_EQ(json["device"]["name"], "Intel RealSense D435");
  ASSERT_EQ(json["streams"].size(), 2u);
  for (const auto& stream : json["streams"]) {
    for (const char* key : {"type", "width", "height", "format", "fps", "frames", "intrinsics"}) {
      EXPECT_TRUE(stream.contains(key)) << key;
    }
    for (const char* key : {"fx", "fy", "cx", "cy", "model", "coeffs"}) {
      EXPECT_TRUE(stream["intrinsics"].contains(key)) << key;
    }
  }
  EXPECT_EQ(json["streams"][0]["type"], "depth");
  EXPECT_DOUBLE_EQ(json["depth_units"].get<double>(), static_cast<float>(0.001));
  EXPECT_EQ(json["color_from_depth"]["translation_m"].size(), 3u);
  EXPECT_EQ(json["color_from_depth"]["rotation_xyzw"].size(), 4u);
  EXPECT_EQ(json["file_version"], 3);
  EXPECT_EQ(json["compression"], "lz4");
}

TEST(Inspect, BadInputIsOneLineAndExitTwo) {
  TempDir dir("e2e_inspect_bad");
  std::ofstream(dir / "empty.bag").close();
  std::ofstream(dir / "text.bag") << "hello, not a bag\n";
  const RgbdGeometry geometry = D415Geometry(32, 24);
  WriteRgbdBag(dir / "whole.bag", geometry, RandomRgbdFrames(geometry, 2, 1));
  std::ifstream in(dir / "whole.bag", std::ios::binary);
  const std::string whole((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir / "cut.bag", std::ios::binary) << whole.substr(0, whole.size() / 2);
  BrokenBagSpec no_camera_info;
  no_camera_info.depth_camera_info = false;
  WriteHandBuiltBag(dir / "no_camera_info.bag", no_camera_info);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty.bag", "file is empty"},
      {"text.bag", "not a ROS bag"},
      {"cut.bag", "truncated"},
      {"missing.bag", "does not exist"},
      {"no_camera_info.bag", "camera_info"},
  };
  for (const auto& [name, reason] : cases) {
    const CliResult result = RunCli({"inspect", (dir / name).string()});
    EXPECT_EQ(result.exit_code, 2) << name;
    EXPECT_EQ(CountLines(result.err), 1u) << result.err;
    EXPECT_THAT(result.err, HasSubstr((dir / name).string())) << name;
    EXPECT_THAT(result.err, HasSubstr(reason)) << name;
    EXPECT_EQ(result.out, "") << name;
  }
  EXPECT_EQ(RunCli({"inspect"}).exit_code, 2);  // FILE is required
}

// --verify decodes every frame. Damage inside a later chunk no longer waits for it: opening the
// file decompresses every chunk and walks its records (io/bag_container.h), so plain inspect
// already names the file and the chunk.
TEST(Inspect, VerifyReadsEveryFrame) {
  TempDir dir("e2e_inspect_verify");
  const RgbdGeometry geometry = D415Geometry(640, 480);
  WriteRgbdBag(dir / "whole.bag", geometry, RandomRgbdFrames(geometry, 4, 3));
  const CliResult good = RunCli({"inspect", "--verify", (dir / "whole.bag").string()});
  ASSERT_EQ(good.exit_code, 0) << good.err;
  EXPECT_THAT(good.out, HasSubstr("every frame read and decoded (8)"));
  std::ifstream in(dir / "whole.bag", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 200; ++i) bytes[i] ^= 0x5a;
  std::ofstream(dir / "damaged.bag", std::ios::binary) << bytes;
  for (const bool verify : {false, true}) {
    std::vector<std::string> args = {"inspect", (dir / "damaged.bag").string()};
    if (verify) args.push_back("--verify");
    const CliResult damaged = RunCli(args);
    EXPECT_EQ(damaged.exit_code, 2) << verify;
    EXPECT_EQ(CountLines(damaged.err), 1u) << damaged.err;
    EXPECT_THAT(damaged.err, HasSubstr((dir / "damaged.bag").string() + ": not a valid ROS bag: "));
    EXPECT_THAT(damaged.err, HasSubstr("chunk does not decompress"));
  }
}

// A ROS camera driver's recording through the CLI: what inspect says of it, the export of its
// frames, and the simulator's --recording.
TEST(Inspect, ShowsARosCameraDriversRecording) {
  TempDir dir("e2e_inspect_ros");
  const RgbdGeometry geometry = D415Geometry(64, 48);
  const std::vector<RgbdFrame> frames = RandomRgbdFrames(geometry, 3, 4);
  WriteRosCameraBag(dir / "ros.bag", geometry, frames);
  const CliResult text = RunCli({"inspect", (dir / "ros.bag").string()});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("a ROS camera driver's topics (rosbag)"));
  EXPECT_THAT(text.out, HasSubstr("/camera/depth/image_rect_raw"));
  EXPECT_THAT(text.out, HasSubstr("16UC1 encoding: millimetres"));
  EXPECT_THAT(
      text.out,
      HasSubstr("extrinsics   tf: camera_depth_optical_frame -> camera_color_optical_frame"));
  EXPECT_THAT(text.out, HasSubstr("baseline     55.000 mm"));
  const CliResult json_run = RunCli({"inspect", "--json", (dir / "ros.bag").string()});
  ASSERT_EQ(json_run.exit_code, 0) << json_run.err;
  const nlohmann::json json = nlohmann::json::parse(json_run.out);
  EXPECT_EQ(json["layout"], "ros");
  EXPECT_EQ(json["depth_aligned_to_color"], false);
  EXPECT_EQ(json["streams"][1]["topic"], "/camera/color/image_raw");
  EXPECT_EQ(json["streams"][1]["camera_info_topic"], "/camera/color/camera_info");
  EXPECT_NEAR(json["stereo_baseline_m"].get<double>(), 0.055, 1e-12);

  const CliResult exported =
      RunCli({"export", (dir / "ros.bag").string(), "--out", (dir / "out").string(), "-q"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const ImageFolderSource folder(dir / "out");
  ASSERT_EQ(folder.NumFrames(), 3u);
  EXPECT_EQ(cv::countNonZero(folder.ReadFrame(2).depth.data != frames[2].depth.data), 0);

  // Without /tf_static the raw depth cannot be placed: one line naming what to record.
  RosCameraBagOptions no_tf;
  no_tf.write_tf_static = false;
  WriteRosCameraBag(dir / "no_tf.bag", geometry, frames, no_tf);
  const CliResult bad = RunCli({"inspect", (dir / "no_tf.bag").string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(CountLines(bad.err), 1u) << bad.err;
  EXPECT_THAT(bad.err, HasSubstr("no_tf.bag: depth topic /camera/depth/image_rect_raw (16UC1)"));
  EXPECT_THAT(bad.err, HasSubstr("record /tf_static too"));

  const CliResult simulated =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--sets", "1", "--frames", "1", "--size",
              "320x180", "--recording", "ros-aligned", "--out", (dir / "sim").string(), "-q"});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  const RealSenseBagReader reader(dir / "sim/cuboid_3_1.bag");
  EXPECT_EQ(reader.info().layout, "ros");
  EXPECT_TRUE(reader.info().depth_aligned_to_color);
  const CliResult unknown = RunCli({"simulate", "--scenario", "paper-cuboid", "--recording", "mcap",
                                    "--out", (dir / "sim2").string()});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--recording must be realsense, ros, ros-aligned, ros2, "
                                     "ros2-sqlite or k4a, not 'mcap'"));
  EXPECT_FALSE(fs::exists(dir / "sim2"));
  const CliResult file_poses = RunCli({"simulate", "--scenario", "paper-cuboid", "--robot-poses",
                                       "tf", "--out", (dir / "sim3").string()});
  EXPECT_EQ(file_poses.exit_code, 2);
  EXPECT_THAT(file_poses.err, HasSubstr("--robot-poses tf needs a ROS --recording"));
  EXPECT_FALSE(fs::exists(dir / "sim3"));
}

// A ROS 2 driver's recording (ros2 bag record): the rosbag2 folder and its storage file alone read
// alike through the CLI; the simulator writes one per view, and a view re-simulated as a .bag
// replaces the folder rather than joining it.
TEST(Inspect, ShowsARos2CameraDriversRecording) {
  TempDir dir("e2e_inspect_ros2");
  const RgbdGeometry geometry = D415Geometry(64, 48);
  const std::vector<RgbdFrame> frames = RandomRgbdFrames(geometry, 3, 4);
  RosCameraBagOptions options;
  options.storage = "mcap";
  options.camera_namespace = "/camera/camera";
  WriteRosCameraBag(dir / "rec", geometry, frames, options);
  for (const fs::path& path : {dir / "rec", dir / "rec" / "rec_0.mcap"}) {
    const CliResult text = RunCli({"inspect", path.string()});
    ASSERT_EQ(text.exit_code, 0) << text.err;
    EXPECT_THAT(text.out, HasSubstr("a ROS 2 camera driver's topics (rosbag2, mcap, zstd)"));
    EXPECT_THAT(text.out, HasSubstr("/camera/camera/depth/image_rect_raw"));
    EXPECT_THAT(text.out, HasSubstr("baseline     55.000 mm"));
  }
  const CliResult json_run = RunCli({"inspect", "--json", "--verify", (dir / "rec").string()});
  ASSERT_EQ(json_run.exit_code, 0) << json_run.err;
  const nlohmann::json json = nlohmann::json::parse(json_run.out);
  EXPECT_EQ(json["layout"], "ros2");
  EXPECT_EQ(json["storage"], "mcap");
  EXPECT_EQ(json["streams"][1]["camera_info_topic"], "/camera/camera/color/camera_info");

  const CliResult exported =
      RunCli({"export", (dir / "rec").string(), "--out", (dir / "out").string(), "-q"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const ImageFolderSource folder(dir / "out");
  ASSERT_EQ(folder.NumFrames(), 3u);
  EXPECT_EQ(cv::countNonZero(folder.ReadFrame(2).depth.data != frames[2].depth.data), 0);

  // A cut-off storage file: one line naming it.
  const fs::path cut = dir / "cut.mcap";
  fs::copy_file(dir / "rec" / "rec_0.mcap", cut);
  fs::resize_file(cut, 40);
  const CliResult bad = RunCli({"inspect", cut.string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(CountLines(bad.err), 1u) << bad.err;
  EXPECT_THAT(bad.err, HasSubstr(cut.string()));

  for (const std::string format : {"ros2", "ros2-sqlite"}) {
    const CliResult simulated =
        RunCli({"simulate", "--scenario", "paper-cuboid", "--sets", "1", "--frames", "1", "--size",
                "320x180", "--recording", format, "--out", (dir / "sim").string(), "-q"});
    ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
    const RealSenseBagReader reader(dir / "sim/cuboid_3_1");
    EXPECT_EQ(reader.info().layout, "ros2");
    EXPECT_EQ(reader.info().storage, format == "ros2" ? "mcap" : "sqlite3");
    EXPECT_EQ(reader.info().streams[0].topic, "/camera/camera/depth/image_rect_raw");
  }
  const CliResult as_bags =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--sets", "1", "--frames", "1", "--size",
              "320x180", "--out", (dir / "sim").string(), "-q"});
  ASSERT_EQ(as_bags.exit_code, 0) << as_bags.err;
  EXPECT_TRUE(fs::exists(dir / "sim/cuboid_3_1.bag"));
  EXPECT_FALSE(fs::exists(dir / "sim/cuboid_3_1"));
}

// An Azure Kinect recording through the CLI: simulate writes one per view (k4arecorder's
// layout), inspect shows its modes, lenses and calibration (text and JSON, --verify), export gives
// the depth back bit for bit, and a cut or damaged file is one line naming it.
TEST(Inspect, ShowsAnAzureKinectRecording) {
  TempDir dir("e2e_inspect_k4a");
  const CliResult simulated =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--sets", "1", "--frames", "2",
              "--recording", "k4a", "--out", (dir / "sim").string(), "-q"});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  const fs::path view = dir / "sim/cuboid_0_1.mkv";
  ASSERT_TRUE(fs::exists(view));
  const CliResult text = RunCli({"inspect", view.string()});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out,
              HasSubstr("an Azure Kinect recording (k4arecorder's Matroska), serial SIM"));
  EXPECT_THAT(text.out, HasSubstr("modes        depth NFOV_UNBINNED, colour MJPG_720P"));
  EXPECT_THAT(text.out, HasSubstr("Depth       640x576 Z16       2 frames"));
  const CliResult json_run = RunCli({"inspect", "--json", "--verify", view.string()});
  ASSERT_EQ(json_run.exit_code, 0) << json_run.err;
  const nlohmann::json json = nlohmann::json::parse(json_run.out);
  EXPECT_EQ(json["layout"], "k4a");
  EXPECT_EQ(json["depth_mode"], "NFOV_UNBINNED");
  EXPECT_EQ(json["framesets"], 2);
  EXPECT_EQ(json["verified_frames"], 4);
  EXPECT_EQ(json["streams"][1]["format"], "MJPG");
  EXPECT_EQ(json["streams"][0]["intrinsics"]["width"], 640);

  const CliResult exported =
      RunCli({"export", view.string(), "--out", (dir / "out").string(), "-q"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const ImageFolderSource folder(dir / "out");
  const std::unique_ptr<RgbdSource> source = OpenRgbdSource(view);
  ASSERT_EQ(folder.NumFrames(), 2u);
  EXPECT_EQ(cv::countNonZero(folder.ReadFrame(1).depth.data != source->ReadFrame(1).depth.data), 0);

  // Cut inside its headers: one line naming the file; not Matroska at all: likewise.
  const fs::path cut = dir / "cut.mkv";
  fs::copy_file(view, cut);
  fs::resize_file(cut, 200);
  for (const fs::path& bad : {cut, dir / "sim/cuboid_0_1.txt"}) {
    const fs::path as_mkv = bad.extension() == ".mkv" ? bad : dir / "text.mkv";
    if (as_mkv != bad) fs::copy_file(bad, as_mkv);
    const CliResult result = RunCli({"inspect", as_mkv.string()});
    EXPECT_EQ(result.exit_code, 2);
    EXPECT_EQ(CountLines(result.err), 1u) << result.err;
    EXPECT_THAT(result.err, HasSubstr(as_mkv.string()));
  }
  // What an Azure Kinect recording cannot hold is refused before anything is written.
  const CliResult wrong_size =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--recording", "k4a", "--depth-size",
              "1280x720", "--out", (dir / "never").string()});
  EXPECT_EQ(wrong_size.exit_code, 2);
  EXPECT_THAT(wrong_size.err, HasSubstr("--recording k4a needs an Azure Kinect depth mode's"));
  EXPECT_FALSE(fs::exists(dir / "never"));
}

// Compressed image topics through the CLI: inspect names each stream's compression and the JPEG
// warning; export gives the raw depth back bit for bit; simulate writes them, and refuses them for
// an SDK recording, whose images are raw. And depth in metres.
TEST(Inspect, ShowsCompressedImageTopicsAndDepthInMetres) {
  TempDir dir("e2e_inspect_compressed");
  const RgbdGeometry geometry = D415Geometry(64, 48);
  const std::vector<RgbdFrame> frames = RandomRgbdFrames(geometry, 2, 6);
  RosCameraBagOptions options;
  options.color_transport = "jpeg";
  options.depth_transport = "rvl";
  WriteRosCameraBag(dir / "jpeg.bag", geometry, frames, options);
  const CliResult text = RunCli({"inspect", (dir / "jpeg.bag").string()});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("/camera/depth/image_rect_raw/compressedDepth, compressed: rvl "
                                  "of 16UC1"));
  EXPECT_THAT(text.out,
              HasSubstr("/camera/color/image_raw/compressed, compressed: jpeg (lossy) of rgb8"));
  EXPECT_THAT(text.out, HasSubstr("warning      /camera/color/image_raw/compressed: the colour was "
                                  "recorded as jpeg (lossy)"));
  const CliResult json_run = RunCli({"inspect", "--json", "--verify", (dir / "jpeg.bag").string()});
  ASSERT_EQ(json_run.exit_code, 0) << json_run.err;
  const nlohmann::json json = nlohmann::json::parse(json_run.out);
  EXPECT_EQ(json["streams"][0]["compression"], "rvl of 16UC1");
  EXPECT_EQ(json["streams"][1]["compression"], "jpeg (lossy) of rgb8");
  EXPECT_EQ(json["verified_frames"], 4);
  ASSERT_EQ(json["image_topics"].size(), 2u);
  EXPECT_EQ(json["image_topics"][0]["topic"], "/camera/color/image_raw/compressed");
  EXPECT_EQ(json["image_topics"][0]["read_as"], "colour");
  EXPECT_EQ(json["image_topics"][0]["encoding"], "bgr8");
  EXPECT_EQ(json["image_topics"][1]["read_as"], "depth");
  EXPECT_EQ(json["image_topics"][1]["frames"], 2);
  EXPECT_THAT(text.out, HasSubstr("image topics\n  /camera/color/image_raw/compressed  bgr8 64x48, "
                                  "2 frames, jpeg (lossy) of rgb8\n              read as the "
                                  "colour\n"));

  const CliResult exported =
      RunCli({"export", (dir / "jpeg.bag").string(), "--out", (dir / "out").string(), "-q"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const ImageFolderSource folder(dir / "out");
  ASSERT_EQ(folder.NumFrames(), 2u);
  EXPECT_EQ(cv::countNonZero(folder.ReadFrame(1).depth.data != frames[1].depth.data), 0);
  // The recording's warning is said by every command that reads it, even when quiet.
  EXPECT_THAT(exported.err, HasSubstr("warning: /camera/color/image_raw/compressed: the colour was "
                                      "recorded as jpeg (lossy)"));
  const fs::path rig = fs::path(std::getenv("RGBDCAL_SOURCE_DIR")) / "data/rigs/handeye-board.yaml";
  const CliResult detected =
      RunCli({"detect", (dir / "jpeg.bag").string(), "--rig", rig.string(), "--json"});
  ASSERT_EQ(detected.exit_code, 0) << detected.err;
  const nlohmann::json detection = nlohmann::json::parse(detected.out);
  ASSERT_EQ(detection["warnings"].size(), 1u);
  EXPECT_THAT(detection["warnings"][0].get<std::string>(), HasSubstr("recorded as jpeg (lossy)"));

  const CliResult simulated =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--sets", "1", "--frames", "1", "--size",
              "320x180", "--recording", "ros2", "--color-transport", "png", "--depth-transport",
              "png", "--out", (dir / "sim").string(), "-q"});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  const RealSenseBagReader reader(dir / "sim/cuboid_3_1");
  EXPECT_EQ(reader.info().streams[0].compression, "png of 16UC1");
  EXPECT_EQ(reader.info().streams[1].compression, "png of rgb8");
  const CliResult sdk = RunCli({"simulate", "--scenario", "paper-cuboid", "--color-transport",
                                "jpeg", "--out", (dir / "sim2").string()});
  EXPECT_EQ(sdk.exit_code, 2);
  EXPECT_THAT(sdk.err, HasSubstr("--color-transport and --depth-transport need a ROS --recording"));
  EXPECT_FALSE(fs::exists(dir / "sim2"));

  // Depth in metres (32FC1), as Gazebo's and ZED's drivers publish it.
  const CliResult metres =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--sets", "1", "--frames", "1", "--size",
              "320x180", "--recording", "ros", "--depth-encoding", "32FC1", "--out",
              (dir / "m").string(), "-q"});
  ASSERT_EQ(metres.exit_code, 0) << metres.err;
  const CliResult shown = RunCli({"inspect", (dir / "m/cuboid_0_1.bag").string()});
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_THAT(shown.out, HasSubstr("depth units  0.001 m (from the 32FC1 encoding: metres (REP "
                                   "118), read in millimetre steps)"));
  const CliResult lossy =
      RunCli({"simulate", "--scenario", "paper-cuboid", "--recording", "ros", "--depth-encoding",
              "32FC1", "--depth-transport", "png", "--out", (dir / "m2").string()});
  EXPECT_EQ(lossy.exit_code, 2);
  EXPECT_THAT(lossy.err, HasSubstr("--depth-encoding 32FC1 takes --depth-transport raw"));
  EXPECT_FALSE(fs::exists(dir / "m2"));
}

TEST(Export, WritesTheImageFolderLayoutExactly) {
  TempDir dir("e2e_export");
  const RgbdGeometry geometry = D415Geometry(48, 36);
  const std::vector<RgbdFrame> frames = RandomRgbdFrames(geometry, 3, 8);
  WriteRgbdBag(dir / "view.bag", geometry, frames);
  const CliResult result =
      RunCli({"export", (dir / "view.bag").string(), "--out", (dir / "out").string(), "--quiet"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.err, "");
  const ImageFolderSource folder(dir / "out");
  ASSERT_EQ(folder.NumFrames(), 3u);
  EXPECT_EQ(folder.geometry().depth_intrinsics, geometry.depth_intrinsics);
  EXPECT_FALSE(folder.geometry().depth_aligned_to_color);
  for (size_t k = 0; k < 3; ++k) {
    const RgbdFrame frame = folder.ReadFrame(k);
    EXPECT_EQ(cv::countNonZero(frame.depth.data != frames[k].depth.data), 0);
    EXPECT_EQ(cv::countNonZero(frame.color.data.reshape(1) != frames[k].color.data.reshape(1)), 0);
  }
  // The SDK sample exports too (old format: units from the option).
  const CliResult sample =
      RunCli({"export", SampleBag().string(), "--out", (dir / "sample").string(), "-q"});
  ASSERT_EQ(sample.exit_code, 0) << sample.err;
  EXPECT_EQ(ImageFolderSource(dir / "sample").NumFrames(), 2u);
}

TEST(Export, UnwritableOutputFailsCleanly) {
  TempDir dir("e2e_export_bad");
  const RgbdGeometry geometry = D415Geometry(16, 12);
  WriteRgbdBag(dir / "view.bag", geometry, RandomRgbdFrames(geometry, 1, 2));
  std::ofstream(dir / "occupied") << "a file where the folder should go";
  const CliResult result =
      RunCli({"export", (dir / "view.bag").string(), "--out", (dir / "occupied").string()});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("occupied"));
  EXPECT_EQ(CountLines(result.err), 1u) << result.err;
  // A corrupt input leaves no output folder contents behind.
  std::ofstream(dir / "bad.bag") << "junk";
  const CliResult bad =
      RunCli({"export", (dir / "bad.bag").string(), "--out", (dir / "never").string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir / "never"));
}

}  // namespace
}  // namespace rgbdcal::testing
