#include "rgbdcal/depth/sharpen.h"

#include <algorithm>
#include <cstdint>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// Reflect-101 index into [0, n): -1 -> 1, n -> n - 2 (n == 1 -> 0).
int Reflect101(int i, int n) {
  if (n == 1) return 0;
  if (i < 0) return -i;
  if (i >= n) return 2 * n - 2 - i;
  return i;
}

inline uint8_t Saturate(int value) {
  return static_cast<uint8_t>(std::min(255, std::max(0, value)));
}

}  // namespace

void SharpenColor(const ColorImage& color, ColorImage* sharpened) {
  THROW_CHECK(sharpened != nullptr && sharpened != &color);
  THROW_CHECK(color.data.type() == CV_8UC3) << "colour must be CV_8UC3";
  THROW_CHECK(sharpened->data.data == nullptr || sharpened->data.data != color.data.data)
      << "sharpened must not share pixels with colour";
  const int width = color.width(), height = color.height();
  sharpened->data.create(height, width, CV_8UC3);
  sharpened->stamp = color.stamp;
  if (color.empty()) return;
  for (int v = 0; v < height; ++v) {
    const uint8_t* up = color.data.ptr<uint8_t>(Reflect101(v - 1, height));
    const uint8_t* mid = color.data.ptr<uint8_t>(v);
    const uint8_t* down = color.data.ptr<uint8_t>(Reflect101(v + 1, height));
    uint8_t* out = sharpened->data.ptr<uint8_t>(v);
    // Border columns through the reflected indices.
    for (int u : {0, width - 1}) {
      const int left = 3 * Reflect101(u - 1, width), right = 3 * Reflect101(u + 1, width);
      for (int c = 0; c < 3; ++c) {
        const int centre = 3 * u + c;
        const int sum = up[left + c] + up[centre] + up[right + c] + mid[left + c] + mid[right + c] +
                        down[left + c] + down[centre] + down[right + c];
        out[centre] = Saturate(9 * mid[centre] - sum);
      }
    }
    // Interior, byte by byte across the interleaved channels (neighbours are 3 bytes away);
    // branch-free so it vectorises.
    for (int i = 3; i < 3 * (width - 1); ++i) {
      const int sum = up[i - 3] + up[i] + up[i + 3] + mid[i - 3] + mid[i + 3] + down[i - 3] +
                      down[i] + down[i + 3];
      out[i] = Saturate(9 * mid[i] - sum);
    }
  }
}

ColorImage SharpenColor(const ColorImage& color) {
  ColorImage sharpened;
  SharpenColor(color, &sharpened);
  return sharpened;
}

}  // namespace rgbdcal
