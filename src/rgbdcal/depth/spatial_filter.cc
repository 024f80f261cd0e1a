#include "rgbdcal/depth/spatial_filter.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <vector>

#include "rgbdcal/util/error.h"

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace rgbdcal {
namespace {

// Rows per horizontal strip. The horizontal scans run on a transposed strip so that, like the
// vertical scans, they update many independent lines per instruction; 16 lanes hide the latency
// of the recursive blend.
constexpr int kStripLanes = 16;

// One recursive scan over `num_steps` lines of `lanes` independent floats each; line k starts at
// base + k * step (step < 0 scans backwards). Line 0 is the seed and never modified.
//
// This is the SDK's two-state (valid / invalid) scan in closed form: the filter state equals the
// previous element's output whenever a blend happens, and a blend happens exactly when the current
// and previous raw values are both valid and differ by less than delta. So
//   out[k] = blend ? alpha * raw[k] + (1 - alpha) * out[k-1] : raw[k].
// `prev_raw` is scratch of `lanes` floats holding the previous line's raw values.
void ScanLines(float* base, std::ptrdiff_t step, int num_steps, int lanes, float alpha, float delta,
               float* __restrict prev_raw) {
  std::memcpy(prev_raw, base, sizeof(float) * lanes);
  const float beta = 1.0f - alpha;
  for (int k = 1; k < num_steps; ++k) {
    float* __restrict cur = base + k * step;
    const float* __restrict prev_out = cur - step;
    for (int l = 0; l < lanes; ++l) {
      const float v = cur[l];
      const float p = prev_raw[l];
      const float diff = p - v;
      const bool blend = (v > 0.0f) & (p > 0.0f) & (diff < delta) & (diff > -delta);
      // The SDK's expression and operation order: innovation * alpha + state * (1 - alpha).
      const float filtered = v * alpha + prev_out[l] * beta;
      cur[l] = blend ? filtered : v;
      prev_raw[l] = v;
    }
  }
}

// Same scan, fixed lane count, for the transposed horizontal strips (lets the compiler unroll).
template <int kLanes>
void ScanStrip(float* base, std::ptrdiff_t step, int num_steps, float alpha, float delta,
               float* __restrict prev_raw) {
  ScanLines(base, step, num_steps, kLanes, alpha, delta, prev_raw);
}

// Rows y0 .. y0 + rows - 1 of `image` into the strip (strip[x * lanes + r] = image(y0 + r, x)), or
// back (to_strip false). Pure data movement: with SSE, 4 x 4 blocks are transposed in registers
// (one element at a time, the strided accesses were most of the filter's time).
void TransposeStrip(cv::Mat& image, int y0, int rows, float* strip, bool to_strip) {
  const int width = image.cols;
  int r = 0;
#if defined(__SSE2__)
  for (; r + 4 <= rows; r += 4) {
    float* row[4];
    for (int i = 0; i < 4; ++i) row[i] = image.ptr<float>(y0 + r + i);
    int x = 0;
    for (; x + 4 <= width; x += 4) {
      float* block = strip + static_cast<size_t>(x) * kStripLanes + r;
      __m128 a0, a1, a2, a3;
      if (to_strip) {
        a0 = _mm_loadu_ps(row[0] + x);
        a1 = _mm_loadu_ps(row[1] + x);
        a2 = _mm_loadu_ps(row[2] + x);
        a3 = _mm_loadu_ps(row[3] + x);
        _MM_TRANSPOSE4_PS(a0, a1, a2, a3);
        _mm_storeu_ps(block, a0);
        _mm_storeu_ps(block + kStripLanes, a1);
        _mm_storeu_ps(block + 2 * kStripLanes, a2);
        _mm_storeu_ps(block + 3 * kStripLanes, a3);
      } else {
        a0 = _mm_loadu_ps(block);
        a1 = _mm_loadu_ps(block + kStripLanes);
        a2 = _mm_loadu_ps(block + 2 * kStripLanes);
        a3 = _mm_loadu_ps(block + 3 * kStripLanes);
        _MM_TRANSPOSE4_PS(a0, a1, a2, a3);
        _mm_storeu_ps(row[0] + x, a0);
        _mm_storeu_ps(row[1] + x, a1);
        _mm_storeu_ps(row[2] + x, a2);
        _mm_storeu_ps(row[3] + x, a3);
      }
    }
    for (; x < width; ++x) {
      float* column = strip + static_cast<size_t>(x) * kStripLanes + r;
      for (int i = 0; i < 4; ++i) {
        if (to_strip) {
          column[i] = row[i][x];
        } else {
          row[i][x] = column[i];
        }
      }
    }
  }
#endif
  for (; r < rows; ++r) {
    float* row = image.ptr<float>(y0 + r);
    for (int x = 0; x < width; ++x) {
      float& lane = strip[static_cast<size_t>(x) * kStripLanes + r];
      if (to_strip) {
        lane = row[x];
      } else {
        row[x] = lane;
      }
    }
  }
}

void HorizontalPassFloat(cv::Mat& image, float alpha, float delta, std::vector<float>& strip,
                         std::vector<float>& scratch) {
  const int width = image.cols, height = image.rows;
  if (width < 2) return;
  strip.resize(static_cast<size_t>(width) * kStripLanes);
  scratch.resize(kStripLanes);
  for (int y0 = 0; y0 < height; y0 += kStripLanes) {
    const int rows = std::min(kStripLanes, height - y0);
    // Missing rows are zeros, which are holes and never change.
    if (rows < kStripLanes) std::fill(strip.begin(), strip.end(), 0.0f);
    TransposeStrip(image, y0, rows, strip.data(), /*to_strip=*/true);
    ScanStrip<kStripLanes>(strip.data(), kStripLanes, width, alpha, delta, scratch.data());
    ScanStrip<kStripLanes>(strip.data() + static_cast<size_t>(width - 1) * kStripLanes,
                           -kStripLanes, width, alpha, delta, scratch.data());
    TransposeStrip(image, y0, rows, strip.data(), /*to_strip=*/false);
  }
}

void VerticalPassFloat(cv::Mat& image, float alpha, float delta, std::vector<float>& scratch) {
  const int width = image.cols, height = image.rows;
  if (height < 2) return;
  scratch.resize(width);
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(image.step1());
  float* top = image.ptr<float>(0);
  ScanLines(top, stride, height, width, alpha, delta, scratch.data());
  ScanLines(top + (height - 1) * stride, -stride, height, width, alpha, delta, scratch.data());
}

bool IsPositiveZero(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits == 0;
}

// The disparity path's hole pass (realsense.md C): rows only, from the left then from the right,
// at most radius - 1 consecutive copies. "Empty" is exactly +0.0, as in the SDK.
void HoleFillRowsFloat(cv::Mat& image, int radius) {
  const int width = image.cols;
  for (int y = 0; y < image.rows; ++y) {
    float* row = image.ptr<float>(y);
    int fill = 0;
    for (int x = 1; x < width; ++x) {
      if (IsPositiveZero(row[x])) {
        if (++fill < radius) row[x] = row[x - 1];
      } else {
        fill = 0;
      }
    }
    fill = 0;
    for (int x = width - 1; x >= 1; --x) {
      if (IsPositiveZero(row[x])) {
        // The right neighbour of the last pixel does not exist: no data.
        if (++fill < radius) row[x] = x + 1 < width ? row[x + 1] : 0.0f;
      } else {
        fill = 0;
      }
    }
  }
}

// Z16 rounding of the SDK: the float blend + 0.5, truncated.
inline uint16_t RoundBlend(float filtered) { return static_cast<uint16_t>(filtered + 0.5f); }

void HorizontalPassZ16(cv::Mat& image, float alpha, uint16_t delta, int radius) {
  const int width = image.cols;
  const float beta = 1.0f - alpha;
  for (int y = 0; y < image.rows; ++y) {
    uint16_t* row = image.ptr<uint16_t>(y);
    // Left to right over x = 1 .. width-2 against the filtered left neighbour.
    int fill = 0;
    uint16_t left = row[0];
    for (int x = 1; x < width - 1; ++x) {
      uint16_t cur = row[x];
      if (left >= 1) {
        if (cur >= 1) {
          fill = 0;
          const int diff = std::abs(static_cast<int>(cur) - static_cast<int>(left));
          if (diff >= 1 && diff <= delta) {
            cur = RoundBlend(cur * alpha + left * beta);
            row[x] = cur;
          }
        } else if (radius != 0 && ++fill < radius) {
          row[x] = cur = left;
        }
      }
      left = cur;
    }
    // Right to left over x = width-2 .. 0; here the current pixel must be > 1 to be valid.
    if (width < 2) continue;
    fill = 0;
    uint16_t right = row[width - 1];
    for (int x = width - 2; x >= 0; --x) {
      uint16_t cur = row[x];
      if (right >= 1) {
        if (cur > 1) {
          fill = 0;
          const int diff = std::abs(static_cast<int>(right) - static_cast<int>(cur));
          if (diff <= delta) {
            cur = RoundBlend(cur * alpha + right * beta);
            row[x] = cur;
          }
        } else if (radius != 0 && ++fill < radius) {
          row[x] = cur = right;
        }
      }
      right = cur;
    }
  }
}

void VerticalPassZ16(cv::Mat& image, float alpha, uint16_t delta) {
  const int width = image.cols;
  const float beta = 1.0f - alpha;
  // Top to bottom: no validity test (an SDK quirk kept on purpose).
  for (int y = 1; y < image.rows; ++y) {
    const uint16_t* __restrict upper = image.ptr<uint16_t>(y - 1);
    uint16_t* __restrict lower = image.ptr<uint16_t>(y);
    for (int x = 0; x < width; ++x) {
      const int diff = std::abs(static_cast<int>(upper[x]) - static_cast<int>(lower[x]));
      if (diff < delta) lower[x] = RoundBlend(lower[x] * alpha + upper[x] * beta);
    }
  }
  // Bottom to top: both pixels valid.
  for (int y = image.rows - 2; y >= 0; --y) {
    uint16_t* __restrict upper = image.ptr<uint16_t>(y);
    const uint16_t* __restrict lower = image.ptr<uint16_t>(y + 1);
    for (int x = 0; x < width; ++x) {
      const int diff = std::abs(static_cast<int>(upper[x]) - static_cast<int>(lower[x]));
      if (upper[x] >= 1 && lower[x] >= 1 && diff < delta) {
        upper[x] = RoundBlend(upper[x] * alpha + lower[x] * beta);
      }
    }
  }
}

void CheckOptions(const SpatialFilterOptions& options) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "SpatialFilterOptions: " << why;
}

}  // namespace

bool SpatialFilterOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (!(alpha >= kMinAlpha && alpha <= kMaxAlpha)) {
    return fail("alpha " + std::to_string(alpha) + " is outside [0.25, 1]");
  }
  if (delta < kMinDelta || delta > kMaxDelta) {
    return fail("delta " + std::to_string(delta) + " is outside [1, 50]");
  }
  if (magnitude < kMinMagnitude || magnitude > kMaxMagnitude) {
    return fail("magnitude " + std::to_string(magnitude) + " is outside [1, 5]");
  }
  if (holes_fill < 0 || holes_fill > kMaxHolesFill) {
    return fail("holes_fill " + std::to_string(holes_fill) + " is outside [0, 5]");
  }
  return true;
}

int SpatialFilterOptions::HoleFillRadius() const {
  if (holes_fill <= 0) return 0;
  if (holes_fill >= kMaxHolesFill) return 255;
  return 1 << holes_fill;
}

std::string SpatialFilterOptions::ToString() const {
  std::ostringstream out;
  out << "alpha=" << alpha << " delta=" << delta << " magnitude=" << magnitude
      << " holes_fill=" << holes_fill;
  return out.str();
}

void SpatialFilter(const SpatialFilterOptions& options, DisparityImage* disparity) {
  CheckOptions(options);
  THROW_CHECK(disparity != nullptr);
  THROW_CHECK(disparity->data.type() == CV_32FC1) << "disparity must be CV_32FC1";
  if (disparity->empty()) return;
  const float delta = static_cast<float>(options.delta);
  // Scratch buffers live for the call; a frame needs ~1280 * 16 floats of them.
  std::vector<float> strip, scratch;
  for (int i = 0; i < options.magnitude; ++i) {
    HorizontalPassFloat(disparity->data, options.alpha, delta, strip, scratch);
    VerticalPassFloat(disparity->data, options.alpha, delta, scratch);
  }
  if (options.holes_fill != 0) HoleFillRowsFloat(disparity->data, options.HoleFillRadius());
}

void SpatialFilter(const SpatialFilterOptions& options, DepthImage* depth) {
  CheckOptions(options);
  THROW_CHECK(depth != nullptr);
  THROW_CHECK(depth->data.type() == CV_16UC1) << "depth must be CV_16UC1";
  if (depth->empty()) return;
  const uint16_t delta = static_cast<uint16_t>(options.delta);
  for (int i = 0; i < options.magnitude; ++i) {
    HorizontalPassZ16(depth->data, options.alpha, delta, options.HoleFillRadius());
    VerticalPassZ16(depth->data, options.alpha, delta);
  }
}

}  // namespace rgbdcal
