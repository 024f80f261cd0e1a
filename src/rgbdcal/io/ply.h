// Binary PLY for fused clouds: x, y, z (float32, metres), red, green, blue (uint8) and view
// (int32: which view a point came from), little-endian, as MeshLab, CloudCompare and Open3D read
// it (Open3D ignores the view property).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rgbdcal {

struct ViewCloud {
  std::vector<Eigen::Vector3f> points_m;
  std::vector<std::array<uint8_t, 3>> colors_rgb;  // one per point
  std::vector<int32_t> view;                       // one per point
  std::vector<std::string> view_names;             // view index -> name; written as comments

  size_t size() const { return points_m.size(); }
};

// Writes atomically (no half-written file on failure). Throws InputError naming `path` if it
// cannot be written, std::logic_error if the arrays differ in length.
void WritePly(const std::filesystem::path& path, const ViewCloud& cloud);

// Reads what WritePly writes (binary little-endian vertex element with exactly these properties;
// other elements after it are not allowed). Throws InputError naming `path` and the problem for
// anything else: missing file, ASCII or big-endian format, other properties, truncated data.
ViewCloud ReadPly(const std::filesystem::path& path);

}  // namespace rgbdcal
