// Test helpers for io/: writes small recordings, regular and deliberately broken (tests only).
#pragma once

#include <filesystem>
#include <random>
#include <string>

#include "rgbdcal/io/realsense_bag.h"

namespace rgbdcal::testing {

// A D415-like geometry at `width` x `height` (depth fx ~ 0.737 * width, colour offset 15 mm).
RgbdGeometry D415Geometry(int width, int height);

// Random pixels of `cv_type` (fixed seed per call site).
cv::Mat RandomPixels(int width, int height, int cv_type, std::mt19937& rng);

// The same size, type and bytes (row by row, whatever the strides).
bool SameBits(const cv::Mat& a, const cv::Mat& b);

// `count` depth + colour frames with random pixels, stamps at 30 fps.
std::vector<RgbdFrame> RandomRgbdFrames(const RgbdGeometry& geometry, int count, unsigned seed);

// A folder under the system temp dir, removed with its contents on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& name);
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Ways to break a hand-built recording (each writes an otherwise valid file).
struct BrokenBagSpec {
  bool depth_stream = true;
  bool color_stream = true;
  bool depth_camera_info = true;
  std::string color_encoding = "rgb8";  // StreamInfo encoding of the colour stream
  int depth_data_bytes_delta = 0;       // image data length - step * height for depth frames
  int depth_image_width_delta = 0;      // depth image width - camera_info width
  bool file_version = true;
};

// Writes a 32x24 recording by hand with the ROS bag library, following `spec`.
void WriteHandBuiltBag(const std::filesystem::path& path, const BrokenBagSpec& spec);

}  // namespace rgbdcal::testing
