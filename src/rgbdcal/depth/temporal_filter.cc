#include "rgbdcal/depth/temporal_filter.h"

#include <cmath>
#include <sstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// The persistence rules in branch-free form on the history widened to int, so the per-pixel loop
// vectorises (a 256-entry table lookup would not). "At least two bits of x" is x & (x - 1) != 0.
// Each returns 1 if a hole may be filled, else 0.
struct RuleNever {
  int operator()(int) const { return 0; }
};
struct RuleAlways {
  int operator()(int) const { return 1; }
};
struct RuleAllEight {
  int operator()(int h) const { return h == 0xFF; }
};
template <int kMask>
struct RuleAtLeastTwo {
  int operator()(int h) const {
    const int x = h & kMask;
    return (x & (x - 1)) != 0;
  }
};
template <int kMask>
struct RuleAtLeastOne {
  int operator()(int h) const { return (h & kMask) != 0; }
};

// Absolute difference in the SDK's terms: in int for Z16 (then it always fits), in float else.
inline float AbsDiff(float a, float b) { return std::fabs(a - b); }
inline int AbsDiff(uint16_t a, uint16_t b) {
  const int d = static_cast<int>(a) - static_cast<int>(b);
  return d < 0 ? -d : d;
}
// The blend's conversion back to the data type: truncation for Z16.
inline float FromBlend(float value, float) { return value; }
inline uint16_t FromBlend(float value, uint16_t) {
  return static_cast<uint16_t>(static_cast<int>(value));
}

// One row of the filter. The flags are ints (0/1) and the history update is bit arithmetic rather
// than nested selects: in that form the compiler vectorises the loop even with plain SSE2.
template <typename T, typename Rule>
void FilterRow(T* __restrict frame, T* __restrict last, uint8_t* __restrict history, int count,
               float alpha, float one_minus_alpha, float delta, Rule rule) {
  for (int i = 0; i < count; ++i) {
    const T c = frame[i];
    const T p = last[i];
    const int h = history[i];
    const int valid_c = c != 0;
    const int valid_p = p != 0;
    const int consistent = valid_c & valid_p & (AbsDiff(c, p) < delta);
    // The SDK's expression: alpha * cur + (1 - alpha) * prev, in float.
    const T filtered = FromBlend(alpha * c + one_minus_alpha * p, T{});
    const int fill = valid_p & rule(h);
    const T if_valid = consistent ? filtered : c;
    const T if_hole = fill ? p : T{0};
    const T out = valid_c ? if_valid : if_hole;
    frame[i] = out;
    last[i] = valid_c ? out : p;
    // valid & consistent: (h << 1) | 1;  valid & jump/new: 1;  hole: h << 1.
    const int keep_history = -(consistent | (valid_c ^ 1));
    history[i] = static_cast<uint8_t>(((h << 1) & keep_history) | valid_c);
  }
}

template <typename T, typename Rule>
void FilterImage(cv::Mat& frame, std::vector<T>& last, std::vector<uint8_t>& history, float alpha,
                 float delta, Rule rule) {
  const int width = frame.cols;
  const float one_minus_alpha = 1.0f - alpha;
  for (int v = 0; v < frame.rows; ++v) {
    const size_t offset = static_cast<size_t>(v) * width;
    FilterRow(frame.ptr<T>(v), last.data() + offset, history.data() + offset, width, alpha,
              one_minus_alpha, delta, rule);
  }
}

template <typename T>
void FilterWithMode(cv::Mat& frame, std::vector<T>& last, std::vector<uint8_t>& history,
                    const TemporalFilterOptions& options) {
  // The SDK compares against delta converted to the data type.
  const float delta = static_cast<float>(static_cast<T>(options.delta));
  const float alpha = options.alpha;
  switch (options.persistence_mode()) {
    case TemporalPersistence::kDisabled:
      return FilterImage(frame, last, history, alpha, delta, RuleNever{});
    case TemporalPersistence::kValid8Of8:
      return FilterImage(frame, last, history, alpha, delta, RuleAllEight{});
    case TemporalPersistence::kValid2OfLast3:
      return FilterImage(frame, last, history, alpha, delta, RuleAtLeastTwo<0x07>{});
    case TemporalPersistence::kValid2OfLast4:
      return FilterImage(frame, last, history, alpha, delta, RuleAtLeastTwo<0x0F>{});
    case TemporalPersistence::kValid2Of8:
      return FilterImage(frame, last, history, alpha, delta, RuleAtLeastTwo<0xFF>{});
    case TemporalPersistence::kValid1OfLast2:
      return FilterImage(frame, last, history, alpha, delta, RuleAtLeastOne<0x03>{});
    case TemporalPersistence::kValid1OfLast5:
      return FilterImage(frame, last, history, alpha, delta, RuleAtLeastOne<0x1F>{});
    case TemporalPersistence::kValid1Of8:
      return FilterImage(frame, last, history, alpha, delta, RuleAtLeastOne<0xFF>{});
    case TemporalPersistence::kAlways:
      return FilterImage(frame, last, history, alpha, delta, RuleAlways{});
  }
}

}  // namespace

std::string_view TemporalPersistenceName(TemporalPersistence mode) {
  switch (mode) {
    case TemporalPersistence::kDisabled:
      return "Disabled";
    case TemporalPersistence::kValid8Of8:
      return "Valid in 8/8";
    case TemporalPersistence::kValid2OfLast3:
      return "Valid in 2/last 3";
    case TemporalPersistence::kValid2OfLast4:
      return "Valid in 2/last 4";
    case TemporalPersistence::kValid2Of8:
      return "Valid in 2/8";
    case TemporalPersistence::kValid1OfLast2:
      return "Valid in 1/last 2";
    case TemporalPersistence::kValid1OfLast5:
      return "Valid in 1/last 5";
    case TemporalPersistence::kValid1Of8:
      return "Valid in 1/8";
    case TemporalPersistence::kAlways:
      return "Always on";
  }
  return "Unknown";
}

bool TemporalFilterOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (!(alpha >= 0.0f && alpha <= 1.0f)) {
    return fail("alpha " + std::to_string(alpha) + " is outside [0, 1]");
  }
  if (delta < kMinDelta || delta > kMaxDelta) {
    return fail("delta " + std::to_string(delta) + " is outside [1, 100]");
  }
  if (persistence < 0 || persistence > kMaxPersistence) {
    return fail("persistence " + std::to_string(persistence) + " is outside [0, 8]");
  }
  return true;
}

std::string TemporalFilterOptions::ToString() const {
  std::ostringstream out;
  out << "alpha=" << alpha << " delta=" << delta << " persistence=" << persistence;
  return out.str();
}

TemporalFilter::TemporalFilter(const TemporalFilterOptions& options) { SetOptions(options); }

void TemporalFilter::SetOptions(const TemporalFilterOptions& options) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "TemporalFilterOptions: " << why;
  options_ = options;
  Reset();
}

void TemporalFilter::Reset() {
  format_ = Format::kNone;
  width_ = height_ = 0;
  last_z16_.clear();
  last_disparity_.clear();
  history_.clear();
  frames_ = 0;
}

void TemporalFilter::PrepareState(Format format, int width, int height) {
  if (format == format_ && width == width_ && height == height_) return;
  Reset();
  format_ = format;
  width_ = width;
  height_ = height;
  const size_t pixels = static_cast<size_t>(width) * height;
  if (format == Format::kZ16) {
    last_z16_.assign(pixels, 0);
  } else {
    last_disparity_.assign(pixels, 0.0f);
  }
  history_.assign(pixels, 0);
}

void TemporalFilter::Apply(DisparityImage* disparity) {
  THROW_CHECK(disparity != nullptr);
  THROW_CHECK(disparity->data.type() == CV_32FC1) << "disparity must be CV_32FC1";
  PrepareState(Format::kDisparity, disparity->width(), disparity->height());
  FilterWithMode(disparity->data, last_disparity_, history_, options_);
  ++frames_;
}

void TemporalFilter::Apply(DepthImage* depth) {
  THROW_CHECK(depth != nullptr);
  THROW_CHECK(depth->data.type() == CV_16UC1) << "depth must be CV_16UC1";
  PrepareState(Format::kZ16, depth->width(), depth->height());
  FilterWithMode(depth->data, last_z16_, history_, options_);
  ++frames_;
}

}  // namespace rgbdcal
