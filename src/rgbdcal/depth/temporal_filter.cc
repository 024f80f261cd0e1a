#include "rgbdcal/depth/temporal_filter.h"

#include <atomic>
#include <cmath>
#include <sstream>
#include <type_traits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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

// The portable kernels are written so that the compiler vectorises them, and are also compiled
// for AVX2 (same source, wider vectors). Everything down to the row loop is force-inlined so that
// the AVX2 entry point really gets AVX2 code.
#define RGBDCAL_KERNEL inline __attribute__((always_inline))

// One row of the filter. The flags are ints (0/1) and the history update is bit arithmetic rather
// than nested selects: in that form the compiler vectorises the loop even with plain SSE2.
template <typename T, typename Rule>
RGBDCAL_KERNEL void FilterRow(T* __restrict frame, T* __restrict last, uint8_t* __restrict history,
                              int count, float alpha, float one_minus_alpha, float delta,
                              Rule rule) {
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

// The state and settings one frame is filtered with.
template <typename T>
struct Job {
  cv::Mat* frame;
  T* last;
  uint8_t* history;
  float alpha;
  float delta;
  TemporalPersistence mode;
};

template <typename T, typename Rule>
RGBDCAL_KERNEL void FilterImage(const Job<T>& job, Rule rule) {
  const int width = job.frame->cols;
  const float one_minus_alpha = 1.0f - job.alpha;
  for (int v = 0; v < job.frame->rows; ++v) {
    const size_t offset = static_cast<size_t>(v) * width;
    FilterRow(job.frame->template ptr<T>(v), job.last + offset, job.history + offset, width,
              job.alpha, one_minus_alpha, job.delta, rule);
  }
}

template <typename T>
RGBDCAL_KERNEL void FilterWithMode(const Job<T>& job) {
  switch (job.mode) {
    case TemporalPersistence::kDisabled:
      return FilterImage(job, RuleNever{});
    case TemporalPersistence::kValid8Of8:
      return FilterImage(job, RuleAllEight{});
    case TemporalPersistence::kValid2OfLast3:
      return FilterImage(job, RuleAtLeastTwo<0x07>{});
    case TemporalPersistence::kValid2OfLast4:
      return FilterImage(job, RuleAtLeastTwo<0x0F>{});
    case TemporalPersistence::kValid2Of8:
      return FilterImage(job, RuleAtLeastTwo<0xFF>{});
    case TemporalPersistence::kValid1OfLast2:
      return FilterImage(job, RuleAtLeastOne<0x03>{});
    case TemporalPersistence::kValid1OfLast5:
      return FilterImage(job, RuleAtLeastOne<0x1F>{});
    case TemporalPersistence::kValid1Of8:
      return FilterImage(job, RuleAtLeastOne<0xFF>{});
    case TemporalPersistence::kAlways:
      return FilterImage(job, RuleAlways{});
  }
}

void FilterPortable(const Job<float>& job) { FilterWithMode(job); }
void FilterPortable(const Job<uint16_t>& job) { FilterWithMode(job); }

#if defined(__x86_64__)
#define RGBDCAL_HAVE_X86_KERNELS 1

__attribute__((target("avx2"))) void FilterAvx2(const Job<float>& job) { FilterWithMode(job); }
__attribute__((target("avx2"))) void FilterAvx2(const Job<uint16_t>& job) { FilterWithMode(job); }

// Every rule of the table as one branch-free test on the history h, for the vector kernel:
// y = (h ^ flip) & mask; holds = ((y & (y - sub)) != 0) != negate. sub = 1 asks for two bits of
// y, sub = 0 for one; "8 of 8" is "no invalid frame among the last 8" (flip, negate).
struct RuleParams {
  int32_t flip, mask, sub, negate;
};
RuleParams ParamsOf(TemporalPersistence mode) {
  switch (mode) {
    case TemporalPersistence::kDisabled:
      return {0, 0, 0, 0};
    case TemporalPersistence::kValid8Of8:
      return {0xFF, 0xFF, 0, 1};
    case TemporalPersistence::kValid2OfLast3:
      return {0, 0x07, 1, 0};
    case TemporalPersistence::kValid2OfLast4:
      return {0, 0x0F, 1, 0};
    case TemporalPersistence::kValid2Of8:
      return {0, 0xFF, 1, 0};
    case TemporalPersistence::kValid1OfLast2:
      return {0, 0x03, 0, 0};
    case TemporalPersistence::kValid1OfLast5:
      return {0, 0x1F, 0, 0};
    case TemporalPersistence::kValid1Of8:
      return {0, 0xFF, 0, 0};
    case TemporalPersistence::kAlways:
      return {0, 0, 0, 1};
  }
  return {0, 0, 0, 0};
}

// The disparity path with AVX-512 mask registers, 64 pixels per step: the floats 16 at a time,
// the 8-bit histories all 64 at once in byte lanes (no widening). The filter moves 9 bytes per
// pixel each way against a plain running average's 8 in and 4 out; with these kernels it is
// bound by memory like that average, not by arithmetic as the portable kernel is. The same
// operations in the same order as FilterRow, so the results are bit-identical (the library
// builds without FP contraction).
__attribute__((target("avx512f,avx512bw,avx512vl,avx512dq"))) void FilterAvx512(
    const Job<float>& job) {
  const RuleParams rule = ParamsOf(job.mode);
  const __m512 alpha = _mm512_set1_ps(job.alpha);
  const __m512 one_minus_alpha = _mm512_set1_ps(1.0f - job.alpha);
  const __m512 delta = _mm512_set1_ps(job.delta);
  const __m512 zero = _mm512_setzero_ps();
  const __m512 abs_mask = _mm512_castsi512_ps(_mm512_set1_epi32(0x7FFFFFFF));
  const __m512i flip = _mm512_set1_epi8(static_cast<char>(rule.flip));
  const __m512i mask = _mm512_set1_epi8(static_cast<char>(rule.mask));
  const __m512i sub = _mm512_set1_epi8(static_cast<char>(rule.sub));
  const __m512i one = _mm512_set1_epi8(1);
  const int width = job.frame->cols;
  for (int v = 0; v < job.frame->rows; ++v) {
    float* frame = job.frame->ptr<float>(v);
    float* last = job.last + static_cast<size_t>(v) * width;
    uint8_t* history = job.history + static_cast<size_t>(v) * width;
    int i = 0;
    for (; i + 64 <= width; i += 64) {
      const __m512i h = _mm512_loadu_si512(history + i);
      // The persistence rule for all 64 pixels, on their byte histories.
      const __m512i y = _mm512_and_si512(_mm512_xor_si512(h, flip), mask);
      __mmask64 holds = _mm512_test_epi8_mask(y, _mm512_sub_epi8(y, sub));
      if (rule.negate) holds = ~holds;
      __mmask64 valid_c64 = 0, consistent64 = 0;
      for (int q = 0; q < 4; ++q) {
        float* f = frame + i + 16 * q;
        float* l = last + i + 16 * q;
        const __m512 c = _mm512_loadu_ps(f);
        const __m512 p = _mm512_loadu_ps(l);
        // "!= 0" is true for NaN, as C's truthiness in FilterRow.
        const __mmask16 valid_c = _mm512_cmp_ps_mask(c, zero, _CMP_NEQ_UQ);
        const __mmask16 valid_p = _mm512_cmp_ps_mask(p, zero, _CMP_NEQ_UQ);
        const __m512 diff = _mm512_and_ps(_mm512_sub_ps(c, p), abs_mask);
        const __mmask16 consistent =
            _mm512_mask_cmp_ps_mask(valid_c & valid_p, diff, delta, _CMP_LT_OQ);
        const __m512 filtered =
            _mm512_add_ps(_mm512_mul_ps(alpha, c), _mm512_mul_ps(one_minus_alpha, p));
        const __mmask16 fill =
            static_cast<__mmask16>(holds >> (16 * q)) & valid_p & static_cast<__mmask16>(~valid_c);
        // Holes are 0, so "c, or p where filled" is the hole branch and, where valid, the jump
        // one; the blend replaces it where consistent.
        __m512 out = _mm512_mask_mov_ps(c, fill, p);
        out = _mm512_mask_mov_ps(out, consistent, filtered);
        _mm512_storeu_ps(f, out);
        _mm512_storeu_ps(l, _mm512_mask_mov_ps(p, valid_c, out));
        valid_c64 |= static_cast<__mmask64>(valid_c) << (16 * q);
        consistent64 |= static_cast<__mmask64>(consistent) << (16 * q);
      }
      // Shifted history (h + h), cleared on a jump or new surface, plus the current frame's bit.
      __m512i next = _mm512_maskz_add_epi8(~(valid_c64 & ~consistent64), h, h);
      next = _mm512_mask_add_epi8(next, valid_c64, next, one);
      _mm512_storeu_si512(history + i, next);
    }
    // The row's tail through the scalar kernel.
    if (i < width) {
      cv::Mat tail = job.frame->row(v).colRange(i, width);
      Job<float> rest = job;
      rest.frame = &tail;
      rest.last = last + i;
      rest.history = history + i;
      FilterPortable(rest);
    }
  }
}
#endif

internal::TemporalKernel BestKernel() {
#if defined(RGBDCAL_HAVE_X86_KERNELS)
  static const internal::TemporalKernel best = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq")) {
      return internal::TemporalKernel::kAvx512;
    }
    if (__builtin_cpu_supports("avx2")) return internal::TemporalKernel::kAvx2;
    return internal::TemporalKernel::kPortable;
  }();
  return best;
#else
  return internal::TemporalKernel::kPortable;
#endif
}

std::atomic<int> forced_kernel{static_cast<int>(internal::TemporalKernel::kBest)};

internal::TemporalKernel ActiveKernel() {
  const auto forced = static_cast<internal::TemporalKernel>(forced_kernel.load());
  return forced == internal::TemporalKernel::kBest ? BestKernel() : forced;
}

template <typename T>
void Filter(const Job<T>& job) {
  const internal::TemporalKernel kernel = ActiveKernel();
#if defined(RGBDCAL_HAVE_X86_KERNELS)
  if constexpr (std::is_same_v<T, float>) {
    if (kernel == internal::TemporalKernel::kAvx512) return FilterAvx512(job);
  }
  if (kernel == internal::TemporalKernel::kAvx2 || kernel == internal::TemporalKernel::kAvx512) {
    return FilterAvx2(job);
  }
#endif
  FilterPortable(job);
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
  // The SDK compares against delta converted to the data type.
  Filter(Job<float>{&disparity->data, last_disparity_.data(), history_.data(), options_.alpha,
                    static_cast<float>(options_.delta), options_.persistence_mode()});
  ++frames_;
}

void TemporalFilter::Apply(DepthImage* depth) {
  THROW_CHECK(depth != nullptr);
  THROW_CHECK(depth->data.type() == CV_16UC1) << "depth must be CV_16UC1";
  PrepareState(Format::kZ16, depth->width(), depth->height());
  Filter(Job<uint16_t>{&depth->data, last_z16_.data(), history_.data(), options_.alpha,
                       static_cast<float>(static_cast<uint16_t>(options_.delta)),
                       options_.persistence_mode()});
  ++frames_;
}

namespace internal {

bool TemporalKernelSupported(TemporalKernel kernel) {
  switch (kernel) {
    case TemporalKernel::kBest:
    case TemporalKernel::kPortable:
      return true;
    case TemporalKernel::kAvx2:
      return BestKernel() == TemporalKernel::kAvx2 || BestKernel() == TemporalKernel::kAvx512;
    case TemporalKernel::kAvx512:
      return BestKernel() == TemporalKernel::kAvx512;
  }
  return false;
}

void ForceTemporalKernel(TemporalKernel kernel) {
  THROW_CHECK(TemporalKernelSupported(kernel)) << "this CPU lacks the instructions of that kernel";
  forced_kernel.store(static_cast<int>(kernel));
}

TemporalKernel ActiveTemporalKernel() { return ActiveKernel(); }

}  // namespace internal

}  // namespace rgbdcal
