#include "rgbdcal/depth/hole_filling_filter.h"

#include <cstdint>
#include <cstring>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

inline bool IsEmpty(uint16_t value) { return value == 0; }
inline bool IsEmpty(float value) {
  // The SDK tests the bit pattern: only +0.0 is a hole.
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits == 0;
}

template <typename T>
void FillFromLeft(cv::Mat& image) {
  for (int y = 0; y < image.rows; ++y) {
    T* row = image.ptr<T>(y);
    for (int x = 1; x < image.cols; ++x) {
      if (IsEmpty(row[x])) row[x] = row[x - 1];
    }
  }
}

template <typename T, bool kFarthest>
void FillFromAround(cv::Mat& image) {
  for (int y = 1; y + 1 < image.rows; ++y) {
    const T* up = image.ptr<T>(y - 1);
    T* row = image.ptr<T>(y);
    const T* down = image.ptr<T>(y + 1);
    for (int x = 1; x < image.cols; ++x) {
      if (!IsEmpty(row[x])) continue;
      const T neighbours[4] = {up[x - 1], row[x - 1], down[x - 1], down[x]};
      T value = up[x];
      for (T n : neighbours) {
        if (kFarthest) {
          if (n > value) value = n;
        } else if (!IsEmpty(n) && n < value) {
          value = n;
        }
      }
      row[x] = value;
    }
  }
}

template <typename T>
void Fill(const HoleFillingOptions& options, cv::Mat& image) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "HoleFillingOptions: " << why;
  switch (options.hole_filling_mode()) {
    case HoleFillingMode::kFillFromLeft:
      return FillFromLeft<T>(image);
    case HoleFillingMode::kFarthestFromAround:
      return FillFromAround<T, true>(image);
    case HoleFillingMode::kNearestFromAround:
      return FillFromAround<T, false>(image);
  }
}

}  // namespace

std::string_view HoleFillingModeName(HoleFillingMode mode) {
  switch (mode) {
    case HoleFillingMode::kFillFromLeft:
      return "fill_from_left";
    case HoleFillingMode::kFarthestFromAround:
      return "farthest";
    case HoleFillingMode::kNearestFromAround:
      return "nearest";
  }
  return "unknown";
}

bool HoleFillingOptions::Check(std::string* why) const {
  if (mode < 0 || mode > 2) {
    if (why) *why = "mode " + std::to_string(mode) + " is outside [0, 2]";
    return false;
  }
  return true;
}

std::string HoleFillingOptions::ToString() const {
  return "mode=" + std::string(HoleFillingModeName(hole_filling_mode()));
}

void HoleFillingFilter(const HoleFillingOptions& options, DepthImage* depth) {
  THROW_CHECK(depth != nullptr);
  THROW_CHECK(depth->data.type() == CV_16UC1) << "depth must be CV_16UC1";
  Fill<uint16_t>(options, depth->data);
}

void HoleFillingFilter(const HoleFillingOptions& options, DisparityImage* disparity) {
  THROW_CHECK(disparity != nullptr);
  THROW_CHECK(disparity->data.type() == CV_32FC1) << "disparity must be CV_32FC1";
  Fill<float>(options, disparity->data);
}

}  // namespace rgbdcal
