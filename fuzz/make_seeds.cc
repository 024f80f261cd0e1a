// Writes the seed corpora of the fuzz targets (small, valid and nearly valid inputs) into the
// folder given on the command line: <dir>/<target>/<seed>, one folder per *_fuzz target.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/k4a_recording.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "rgbdcal/io/ros_compressed_image.h"
#include "rgbdcal/target/rig_io.h"

namespace {

namespace fs = std::filesystem;
using namespace rgbdcal;
using nlohmann::json;

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string Png(const cv::Mat& image) {
  std::vector<uchar> bytes;
  cv::imencode(".png", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

// Rigid3d as the pairs file's 4x4 rows.
json Matrix(const Rigid3d& transform) {
  const Eigen::Matrix4d m = transform.ToMatrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

Rigid3d Pose(double ax, double ay, double az, double deg, double x, double y, double z) {
  return Rigid3d(Eigen::Quaterniond(
                     Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d(ax, ay, az).normalized())),
                 Eigen::Vector3d(x, y, z));
}

void DriverSeeds(const fs::path& dir, const std::string& storage, const RgbdGeometry& geometry,
                 const std::vector<RgbdFrame>& frames);

void BagSeeds(const fs::path& dir) {
  const RgbdGeometry geometry = testing::D415Geometry(8, 6);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 1);
  fs::create_directories(dir);
  WriteRgbdBag(dir / "lz4.bag", geometry, frames);
  BagWriterOptions uncompressed;
  uncompressed.lz4 = false;
  WriteRgbdBag(dir / "none.bag", geometry, frames, uncompressed);
  testing::WriteHandBuiltBag(dir / "hand_built.bag", {});
  testing::BrokenBagSpec no_version;
  no_version.file_version = false;
  testing::WriteHandBuiltBag(dir / "no_version.bag", no_version);
  DriverSeeds(dir, "rosbag", geometry, frames);
}

// A ROS camera driver's layouts in `storage`: raw depth with /tf_static (uncompressed, so that
// mutations reach the tf messages and camera infos), depth aligned to colour, and raw depth with
// the robot's /tf around each frame. ROS 2's are the MCAP files of rosbag2 folders.
void DriverSeeds(const fs::path& dir, const std::string& storage, const RgbdGeometry& geometry,
                 const std::vector<RgbdFrame>& frames) {
  const bool ros2 = storage != "rosbag";
  auto path = [&](const std::string& name) { return dir / (ros2 ? name : name + ".bag"); };
  // rosbag2's folder NAME holds NAME_0.mcap: the seed is that file.
  auto seal = [&](const std::string& name) {
    if (!ros2) return;
    fs::rename(dir / name / (name + "_0.mcap"), dir / (name + ".mcap"));
    fs::remove_all(dir / name);
  };
  RosCameraBagOptions ros;
  ros.storage = storage;
  ros.lz4 = false;
  WriteRosCameraBag(path("ros_raw"), geometry, frames, ros);
  seal("ros_raw");
  ros.aligned_depth = true;
  ros.write_tf_static = false;
  std::vector<RgbdFrame> aligned = frames;
  for (RgbdFrame& frame : aligned) {
    frame.depth.data = cv::Mat(geometry.color_intrinsics.height, geometry.color_intrinsics.width,
                               CV_16UC1, cv::Scalar(1000));
  }
  WriteRosCameraBag(path("ros_aligned"), geometry, aligned, ros);
  seal("ros_aligned");
  RosCameraBagOptions with_tf;
  with_tf.storage = storage;
  with_tf.lz4 = false;
  RosCameraBagWriter writer(path("ros_tf"), geometry, with_tf);
  for (size_t k = 0; k < frames.size(); ++k) {
    const uint64_t t = 1000 + k * 33333333;
    const Rigid3d base_from_tool0 = Pose(0.1, 0.5, 0.2, 1.0 + k, 0.5, 0.2, 1.0);
    writer.WriteTransform("base_link", "tool0", base_from_tool0,
                          frames[k].depth.stamp.timestamp_ms - 1, t);
    writer.WriteDepth(frames[k].depth, t + 1);
    writer.WriteColor(frames[k].color, t + 2);
    writer.WriteTransform("base_link", "tool0", base_from_tool0,
                          frames[k].color.stamp.timestamp_ms + 1, t + 3);
  }
  writer.Close();
  seal("ros_tf");
  // Through image_transport's plugins: PNG colour with RVL depth, JPEG colour with PNG depth.
  RosCameraBagOptions compressed;
  compressed.storage = storage;
  compressed.lz4 = false;
  compressed.color_transport = "png";
  compressed.depth_transport = "rvl";
  WriteRosCameraBag(path("ros_png_rvl"), geometry, frames, compressed);
  seal("ros_png_rvl");
  compressed.color_transport = "jpeg";
  compressed.depth_transport = "png";
  WriteRosCameraBag(path("ros_jpeg_png"), geometry, frames, compressed);
  seal("ros_jpeg_png");
  RosCameraBagOptions metres;  // depth in metres, 32FC1
  metres.storage = storage;
  metres.lz4 = false;
  metres.depth_encoding = "32FC1";
  WriteRosCameraBag(path("ros_32fc1"), geometry, frames, metres);
  seal("ros_32fc1");
}

// compressed_image_fuzz's input: the format, a newline, the data.
void CompressedImageSeeds(const fs::path& dir) {
  const RgbdGeometry geometry = testing::D415Geometry(16, 12);
  const RgbdFrame frame = testing::RandomRgbdFrames(geometry, 1, 3).front();
  internal::RsImage depth;
  depth.encoding = "16UC1";
  depth.pixels = frame.depth.data.clone();
  depth.pixels(cv::Rect(2, 2, 6, 3)).setTo(0);  // a zero run for RVL
  internal::RsImage color;
  color.encoding = "rgb8";
  color.pixels = frame.color.data;
  auto write = [&](const std::string& name, const internal::RsCompressedImage& message,
                   const std::string& format) {
    Write(dir / name, format + "\n" + std::string(message.data.begin(), message.data.end()));
  };
  using internal::CompressImage;
  using internal::ImageCodec;
  const internal::RsCompressedImage png_depth = CompressImage(depth, ImageCodec::kPng);
  write("depth_png", png_depth, png_depth.format);
  write("depth_png_old", png_depth, "16UC1; compressedDepth");
  const internal::RsCompressedImage rvl = CompressImage(depth, ImageCodec::kRvl);
  write("depth_rvl", rvl, rvl.format);
  const internal::RsCompressedImage png_color = CompressImage(color, ImageCodec::kPng);
  write("color_png", png_color, png_color.format);
  const internal::RsCompressedImage jpeg = CompressImage(color, ImageCodec::kJpeg, 80);
  write("color_jpeg", jpeg, jpeg.format);
  write("color_jpeg_old", jpeg, "jpeg");
  write("color_jpeg_rgb", jpeg, "rgb8; jpeg compressed rgb8");
}

void Ros2Seeds(const fs::path& dir) {
  const RgbdGeometry geometry = testing::D415Geometry(8, 6);
  fs::create_directories(dir);
  DriverSeeds(dir, "mcap", geometry, testing::RandomRgbdFrames(geometry, 2, 1));
}

// An Azure Kinect recording: the smallest depth mode beside the smallest colour resolution, flat
// pictures (so that the JPEGs are small), MJPG (raw NV12 or BGRA at 1280x720 would make every
// input megabytes).
void K4aSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  RgbdGeometry geometry = testing::D415Geometry(320, 288);
  const RgbdGeometry color = testing::D415Geometry(1280, 720);
  geometry.color_intrinsics = color.color_intrinsics;
  std::vector<RgbdFrame> frames(2);
  for (RgbdFrame& frame : frames) {
    frame.depth = DepthImage(320, 288, 0.001);
    frame.depth.data.setTo(1000);
    frame.depth.data(cv::Rect(100, 100, 50, 40)).setTo(900);
    frame.color = ColorImage(1280, 720);
    frame.color.data.setTo(cv::Scalar(90, 120, 150));
  }
  K4aWriterOptions options;
  options.depth_mode = "NFOV_2X2BINNED";
  options.depth_delay_ns = 2000000;
  WriteK4aRecording(dir / "k4a_mjpg.mkv", geometry, frames, options);
}

void RobTargetSeeds(const fs::path& dir) {
  Write(dir / "formatted.txt", FormatRobTarget(Pose(1, 2, 3, 40, 0.8, -0.2, 1.1)));
  Write(dir / "rapid.txt",
        "CONST robtarget p10 := [[812.5,-203.1,1102.0],[0.7071068,0,0.7071068,0],[0,0,0,0],"
        "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];\n");
  Write(dir / "lines.txt", "[\n  [1, 2, 3],\n  [1, 0, 0, 0]\n]\n");
  Write(dir / "cut.txt", "[[1,2,3],[1,0,0");
}

void RigSeeds(const fs::path& dir) {
  Write(dir / "cuboid.yaml", RigToYaml(PaperCuboidRig()));
  Write(dir / "double_sided.yaml", RigToYaml(PaperDoubleSidedRig()));
  Write(dir / "minimal.yaml",
        "boards:\n  - name: b\n    squares_x: 5\n    squares_y: 4\n    square_length: 0.03\n"
        "    marker_length: 0.02\n    dictionary: DICT_4X4_50\n");
}

void DatasetConfigSeeds(const fs::path& dir) {
  std::string rig = RigToYaml(HandEyeBoardRig());
  std::string indented;
  for (size_t start = 0; start < rig.size();) {
    const size_t end = rig.find('\n', start);
    indented += "  " + rig.substr(start, end - start + 1);
    start = end == std::string::npos ? rig.size() : end + 1;
  }
  Write(dir / "dataset.yaml",
        "prefix: cuboid\nrig:\n" + indented +
            "tcp_from_cam: {translation: [0.01, 0.02, 0.1], rotation_xyzw: [0, 0, 0, 1]}\n");
  Write(dir / "rig_file.yaml", "prefix: p\nrig: rig.yaml\n");
  Write(dir / "intrinsics.yaml",
        "rig:\n" + indented +
            "color_intrinsics: {width: 1280, height: 720, fx: 920.5, fy: 920, cx: 640, cy: 360, "
            "model: inverse_brown_conrady, coeffs: [0, 0, 0, 0, 0]}\n"
            "uncertainty: {robot_accuracy_mm: 1}\n");
  // A cell of fixed cameras: no robot, each camera's own intrinsics.
  Write(dir / "fixed_cameras.yaml",
        "rig:\n" + indented +
            "world_camera: 0\nuncertainty: {rig_build_mm: 0.5, color_focal_pct: 0.2, "
            "color_center_px: 1}\n"
            "color_intrinsics_per_camera: {1: {width: 1280, height: 720, fx: 920.5, fy: 920, cx: "
            "640, cy: 360, model: inverse_brown_conrady, coeffs: [0, 0, 0, 0, 0]}}\n");
}

void DatasetTruthSeeds(const fs::path& dir) {
  const json rigid = RigidToJson(Pose(0, 0, 1, 30, 0.1, 0.2, 0.3));
  const json truth = {
      {"tcp_from_cam", rigid},
      {"base_from_rig", rigid},
      {"views", {{{"take", 1}, {"camera", 0}, {"base_from_cam", rigid}}}},
      {"boards",
       {{"front", {{"corners_in_base", {{"0", {0.1, 0.2, 0.3}}, {"5", {0.4, 0.5, 0.6}}}}}}}}};
  Write(dir / "truth.json", truth.dump(1));
  // With the camera's true colour intrinsics (a simulated cell's).
  json with_intrinsics = truth;
  with_intrinsics["intrinsics"] = {{"color",
                                    {{"width", 1280},
                                     {"height", 720},
                                     {"fx", 921.4},
                                     {"fy", 920.2},
                                     {"cx", 642.7},
                                     {"cy", 360.8},
                                     {"model", "inverse_brown_conrady"},
                                     {"coeffs", {0, 0, 0, 0, 0}}}}};
  Write(dir / "truth_intrinsics.json", with_intrinsics.dump(1));
}

void HandEyePairsSeeds(const fs::path& dir) {
  const Rigid3d tcp_from_cam = Pose(1, 0, 0, 5, 0.05, 0.0, 0.1);
  const Rigid3d base_from_target = Pose(0, 0, 1, 10, 1.0, 0.2, 0.0);
  json pairs = json::array(), a = json::array(), b = json::array();
  const std::vector<Rigid3d> base_from_tcp = {
      Pose(1, 0, 0, 30, 0.8, 0, 0.5), Pose(0, 1, 0, 40, 0.7, 0.1, 0.6),
      Pose(0, 0, 1, 50, 0.9, -0.1, 0.5), Pose(1, 1, 0, 35, 0.8, 0.2, 0.4)};
  for (const Rigid3d& tcp : base_from_tcp) {
    const Rigid3d cam_from_target = (tcp * tcp_from_cam).Inverse() * base_from_target;
    pairs.push_back({{"base_from_tcp", Matrix(tcp)}, {"cam_from_target", Matrix(cam_from_target)}});
    a.push_back(Matrix(tcp));
    b.push_back(Matrix(cam_from_target));
  }
  Write(dir / "pairs.json", json{{"configuration", "eye_in_hand"}, {"pairs", pairs}}.dump());
  Write(
      dir / "lists.json",
      json{{"configuration", "eye_to_hand"}, {"base_from_tcp", a}, {"cam_from_target", b}}.dump());
}

ImageFolderMetadata SmallMetadata() {
  ImageFolderMetadata metadata;
  metadata.geometry = testing::D415Geometry(4, 3);
  metadata.filters = {"spatial"};
  return metadata;
}

void IntrinsicsSeeds(const fs::path& dir) {
  const ImageFolderMetadata metadata = SmallMetadata();
  Write(dir / "intrinsics.json", IntrinsicsJsonText(metadata));
  Write(dir / "color.json", IntrinsicsToJson(metadata.geometry.color_intrinsics).dump());
}

void ImageFolderSeeds(const fs::path& dir) {
  const ImageFolderMetadata metadata = SmallMetadata();
  const std::string separator = "\n--rgbdcal-file--\n";
  const cv::Mat depth(3, 4, CV_16UC1, cv::Scalar(1000));
  const cv::Mat color(3, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  const std::string view = "intrinsics.json\n" + IntrinsicsJsonText(metadata) + separator +
                           "depth_0000.png\n" + Png(depth) + separator + "color_0000.png\n" +
                           Png(color);
  Write(dir / "one_frame", view);
  Write(dir / "two_frames", view + separator + "depth_0001.png\n" + Png(depth) + separator +
                                "color_0001.png\n" +
                                Png(cv::Mat(3, 4, CV_8UC4, cv::Scalar(1, 2, 3, 4))));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const fs::path root = argv[1];
  BagSeeds(root / "bag_reader_fuzz");
  Ros2Seeds(root / "ros2_recording_fuzz");
  Ros2Seeds(root / "mcap_storage_fuzz");
  CompressedImageSeeds(root / "compressed_image_fuzz");
  RobTargetSeeds(root / "robtarget_fuzz");
  RigSeeds(root / "rig_yaml_fuzz");
  DatasetConfigSeeds(root / "dataset_config_fuzz");
  DatasetTruthSeeds(root / "dataset_truth_fuzz");
  HandEyePairsSeeds(root / "hand_eye_pairs_fuzz");
  IntrinsicsSeeds(root / "intrinsics_json_fuzz");
  ImageFolderSeeds(root / "image_folder_fuzz");
  K4aSeeds(root / "k4a_recording_fuzz");
  std::printf("seeds written to %s\n", root.c_str());
  return 0;
}
