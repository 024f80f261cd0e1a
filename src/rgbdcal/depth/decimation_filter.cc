#include "rgbdcal/depth/decimation_filter.h"

#include <algorithm>
#include <cstdint>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

int PaddedToFour(int size) { return (size + 3) / 4 * 4; }

// Median of the non-zero values of a block, the SDK's choice for an even count: sorted[(n-1)/2].
inline uint16_t MedianOfNonZero(uint16_t* values, int count) {
  if (count == 0) return 0;
  std::sort(values, values + count);
  return values[(count - 1) / 2];
}

}  // namespace

bool DecimationOptions::Check(std::string* why) const {
  if (factor < 1 || factor > kMaxFactor) {
    if (why) *why = "factor " + std::to_string(factor) + " is outside [1, 8]";
    return false;
  }
  return true;
}

std::string DecimationOptions::ToString() const { return "factor=" + std::to_string(factor); }

Intrinsics DecimatedIntrinsics(const Intrinsics& intrinsics, int factor) {
  THROW_CHECK(factor >= 1 && factor <= DecimationOptions::kMaxFactor) << factor;
  Intrinsics out = intrinsics;
  out.width = PaddedToFour(intrinsics.width / factor);
  out.height = PaddedToFour(intrinsics.height / factor);
  out.fx = intrinsics.fx / factor;
  out.fy = intrinsics.fy / factor;
  out.cx = intrinsics.cx / factor;
  out.cy = intrinsics.cy / factor;
  return out;
}

void DecimationFilter(const DecimationOptions& options, const DepthImage& depth,
                      DepthImage* decimated) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "DecimationOptions: " << why;
  THROW_CHECK(decimated != nullptr && decimated != &depth);
  THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1";
  const int f = options.factor;
  const int real_width = depth.width() / f, real_height = depth.height() / f;
  const int width = PaddedToFour(real_width), height = PaddedToFour(real_height);
  THROW_CHECK(width > 0 && height > 0) << "depth image smaller than the decimation factor";
  decimated->data.create(height, width, CV_16UC1);
  decimated->data.setTo(0);
  decimated->depth_units_m = depth.depth_units_m;
  decimated->stamp = depth.stamp;
  const bool median = f == 2 || f == 3;
  uint16_t block[DecimationOptions::kMaxFactor * DecimationOptions::kMaxFactor];
  for (int y = 0; y < real_height; ++y) {
    uint16_t* out = decimated->data.ptr<uint16_t>(y);
    for (int x = 0; x < real_width; ++x) {
      int count = 0;
      int sum = 0;
      for (int dy = 0; dy < f; ++dy) {
        const uint16_t* in = depth.data.ptr<uint16_t>(y * f + dy) + x * f;
        for (int dx = 0; dx < f; ++dx) {
          const uint16_t value = in[dx];
          if (value == 0) continue;
          block[count++] = value;
          sum += value;
        }
      }
      if (median) {
        out[x] = MedianOfNonZero(block, count);
      } else {
        out[x] = count == 0 ? 0 : static_cast<uint16_t>(sum / count);
      }
    }
  }
}

}  // namespace rgbdcal
