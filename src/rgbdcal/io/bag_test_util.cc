#include "rgbdcal/io/bag_test_util.h"

#include <diagnostic_msgs/KeyValue.h>
#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <std_msgs/Float32.h>
#include <std_msgs/UInt32.h>

#include <unistd.h>

#include <cstring>

#include "rgbdcal/io/realsense_msgs.h"

namespace rgbdcal::testing {
namespace fs = std::filesystem;

RgbdGeometry D415Geometry(int width, int height) {
  RgbdGeometry geometry;
  Intrinsics& depth = geometry.depth_intrinsics;
  depth.width = width;
  depth.height = height;
  depth.fx = 0.7366 * width;
  depth.fy = 0.7366 * width;
  depth.cx = 0.5 * width - 0.3;
  depth.cy = 0.5 * height + 0.7;
  depth.model = DistortionModel::kBrownConrady;
  Intrinsics& color = geometry.color_intrinsics;
  color = depth;
  color.fx = 0.7198 * width;
  color.fy = 0.7191 * width;
  color.cx = 0.5 * width + 1.9;
  color.cy = 0.5 * height - 1.1;
  color.model = DistortionModel::kInverseBrownConrady;
  geometry.color_from_depth = Rigid3d::FromTranslationEulerXyzDeg(
      Eigen::Vector3d(0.01486, 0.00012, 0.00031), 0.21, -0.13, 0.05);
  return geometry;
}

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int row = 0; row < a.rows; ++row) {
    if (std::memcmp(a.ptr(row), b.ptr(row), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

cv::Mat RandomPixels(int width, int height, int cv_type, std::mt19937& rng) {
  cv::Mat pixels(height, width, cv_type);
  std::uniform_int_distribution<int> byte(0, 255);
  uint8_t* data = pixels.ptr();
  for (size_t i = 0; i < pixels.total() * pixels.elemSize(); ++i)
    data[i] = static_cast<uint8_t>(byte(rng));
  return pixels;
}

std::vector<RgbdFrame> RandomRgbdFrames(const RgbdGeometry& geometry, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<RgbdFrame> frames(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    RgbdFrame& frame = frames[static_cast<size_t>(k)];
    frame.depth.data = RandomPixels(geometry.depth_intrinsics.width,
                                    geometry.depth_intrinsics.height, CV_16UC1, rng);
    frame.depth.depth_units_m = 0.001;
    frame.depth.stamp = {static_cast<uint64_t>(100 + k), 1000.0 + 33.0 * k};
    frame.color.data = RandomPixels(geometry.color_intrinsics.width,
                                    geometry.color_intrinsics.height, CV_8UC3, rng);
    frame.color.stamp = {static_cast<uint64_t>(200 + k), 1001.0 + 33.0 * k};
  }
  return frames;
}

TempDir::TempDir(const std::string& name) {
  path_ = fs::temp_directory_path() / ("rgbdcal_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

namespace {

void WriteStream(rosbag::Bag& bag, const std::string& prefix, const std::string& encoding,
                 int width, int height, bool camera_info) {
  const ros::Time t0(0, 1);
  internal::RsStreamInfo info;
  info.fps = 30;
  info.encoding = encoding;
  info.is_recommended = 1;
  bag.write(prefix + "/info", t0, info);
  if (camera_info) {
    sensor_msgs::CameraInfo ci;
    ci.width = static_cast<uint32_t>(width);
    ci.height = static_cast<uint32_t>(height);
    ci.distortion_model = "Brown Conrady";
    ci.D.assign(5, 0.0);
    ci.K = {25.0, 0, 16, 0, 25.0, 12, 0, 0, 1};
    bag.write(prefix + "/info/camera_info", t0, ci);
  }
  geometry_msgs::Transform tf;
  tf.rotation.w = 1;
  bag.write(prefix + "/tf/0", t0, tf);
}

}  // namespace

void WriteHandBuiltBag(const fs::path& path, const BrokenBagSpec& spec) {
  constexpr int kWidth = 32, kHeight = 24;
  rosbag::Bag bag(path.string(), rosbag::bagmode::Write);
  const ros::Time t0(0, 1);
  if (spec.file_version) {
    std_msgs::UInt32 version;
    version.data = 4;
    bag.write("/file_version", t0, version);
  }
  diagnostic_msgs::KeyValue name;
  name.key = "Name";
  name.value = "Stereo Module";
  bag.write("/device_0/sensor_0/info", t0, name);
  name.value = "RGB Camera";
  bag.write("/device_0/sensor_1/info", t0, name);
  if (spec.depth_stream) {
    WriteStream(bag, "/device_0/sensor_0/Depth_0", "mono16", kWidth, kHeight,
                spec.depth_camera_info);
  }
  if (spec.color_stream) {
    WriteStream(bag, "/device_0/sensor_1/Color_0", spec.color_encoding, kWidth, kHeight, true);
  }
  for (int k = 0; k < 2; ++k) {
    const ros::Time t(0, static_cast<uint32_t>(1000 + k * 33000000));
    if (spec.depth_stream) {
      internal::RsImage depth;
      depth.frame_id = "1";
      depth.width = static_cast<uint32_t>(kWidth + spec.depth_image_width_delta);
      depth.height = kHeight;
      depth.encoding = "mono16";
      depth.step = depth.width * 2;
      depth.pixels = cv::Mat(kHeight, static_cast<int>(depth.width), CV_16UC1, cv::Scalar(1000));
      depth.depth_units = 0.001f;
      if (spec.depth_data_bytes_delta == 0) {
        bag.write("/device_0/sensor_0/Depth_0/image/data", t, depth);
      } else {
        // Declare a step that disagrees with the data actually written.
        sensor_msgs::Image raw;
        raw.width = depth.width;
        raw.height = depth.height;
        raw.encoding = "mono16";
        raw.step = depth.step;
        raw.data.assign(static_cast<size_t>(raw.step * raw.height + spec.depth_data_bytes_delta),
                        0);
        bag.write("/device_0/sensor_0/Depth_0/image/data", t, raw);
      }
    }
    if (spec.color_stream) {
      sensor_msgs::Image color;
      color.width = kWidth;
      color.height = kHeight;
      color.encoding = spec.color_encoding;
      color.step = kWidth * 3;
      color.data.assign(static_cast<size_t>(color.step * kHeight), 128);
      bag.write("/device_0/sensor_1/Color_0/image/data", t + ros::Duration(0, 1000000), color);
    }
  }
  bag.close();
}

}  // namespace rgbdcal::testing
