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
// Each returns 1 if a hole may be filled, else 0. kKind and kMask describe the same rule to the
// hand-written vector kernel.
enum class RuleKind { kNever, kAlways, kAllEight, kAtLeastTwo, kAtLeastOne };
struct RuleNever {
  static constexpr RuleKind kKind = RuleKind::kNever;
  [[maybe_unused]] static constexpr int kMask = 0;
  int operator()(int) const { return 0; }
};
struct RuleAlways {
  static constexpr RuleKind kKind = RuleKind::kAlways;
  [[maybe_unused]] static constexpr int kMask = 0;
  int operator()(int) const { return 1; }
};
struct RuleAllEight {
  static constexpr RuleKind kKind = RuleKind::kAllEight;
  [[maybe_unused]] static constexpr int kMask = 0xFF;
  int operator()(int h) const { return h == 0xFF; }
};
template <int kBits>
struct RuleAtLeastTwo {
  static constexpr RuleKind kKind = RuleKind::kAtLeastTwo;
  static constexpr int kMask = kBits;
  int operator()(int h) const {
    const int x = h & kMask;
    return (x & (x - 1)) != 0;
  }
};
template <int kBits>
struct RuleAtLeastOne {
  static constexpr RuleKind kKind = RuleKind::kAtLeastOne;
  static constexpr int kMask = kBits;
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

// A run of `count` consecutive pixels. The flags are ints (0/1) and the history update is bit
// arithmetic rather than nested selects: in that form the compiler vectorises the loop even with
// plain SSE2.
template <typename T, typename Rule>
RGBDCAL_KERNEL void FilterSpan(T* __restrict frame, T* __restrict last, uint8_t* __restrict history,
                               size_t count, float alpha, float one_minus_alpha, float delta,
                               Rule rule) {
  for (size_t i = 0; i < count; ++i) {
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
    // An unfilled hole keeps its own value (0, or -0.0 in float), as the SDK leaves it.
    const T if_hole = fill ? p : c;
    const T out = valid_c ? if_valid : if_hole;
    frame[i] = out;
    last[i] = valid_c ? out : p;
    // valid & consistent: (h << 1) | 1;  valid & jump/new: 1;  hole: h << 1.
    const int keep_history = -(consistent | (valid_c ^ 1));
    history[i] = static_cast<uint8_t>(((h << 1) & keep_history) | valid_c);
  }
}

// The state and settings one frame is filtered with. The state arrays are contiguous, one entry
// per pixel in row-major order.
template <typename T>
struct Job {
  cv::Mat* frame;
  T* last;
  uint8_t* history;
  float alpha;
  float delta;
  TemporalPersistence mode;
};

// Calls span(frame, last, history, count) over the whole image: once when the frame's rows are
// contiguous (the usual case), else once per row.
template <typename T, typename Span>
RGBDCAL_KERNEL void ForEachSpan(const Job<T>& job, const Span& span) {
  cv::Mat& frame = *job.frame;
  if (frame.isContinuous()) {
    span(frame.ptr<T>(), job.last, job.history, frame.total());
    return;
  }
  const size_t width = static_cast<size_t>(frame.cols);
  for (int v = 0; v < frame.rows; ++v) {
    const size_t offset = static_cast<size_t>(v) * width;
    span(frame.ptr<T>(v), job.last + offset, job.history + offset, width);
  }
}

// Runs Kernel<Rule>::Run(job) with the rule of job.mode.
template <template <typename> class Kernel, typename T>
RGBDCAL_KERNEL void WithRule(const Job<T>& job) {
  switch (job.mode) {
    case TemporalPersistence::kDisabled:
      return Kernel<RuleNever>::Run(job);
    case TemporalPersistence::kValid8Of8:
      return Kernel<RuleAllEight>::Run(job);
    case TemporalPersistence::kValid2OfLast3:
      return Kernel<RuleAtLeastTwo<0x07>>::Run(job);
    case TemporalPersistence::kValid2OfLast4:
      return Kernel<RuleAtLeastTwo<0x0F>>::Run(job);
    case TemporalPersistence::kValid2Of8:
      return Kernel<RuleAtLeastTwo<0xFF>>::Run(job);
    case TemporalPersistence::kValid1OfLast2:
      return Kernel<RuleAtLeastOne<0x03>>::Run(job);
    case TemporalPersistence::kValid1OfLast5:
      return Kernel<RuleAtLeastOne<0x1F>>::Run(job);
    case TemporalPersistence::kValid1Of8:
      return Kernel<RuleAtLeastOne<0xFF>>::Run(job);
    case TemporalPersistence::kAlways:
      return Kernel<RuleAlways>::Run(job);
  }
}

template <typename Rule>
struct PortableKernel {
  template <typename T>
  RGBDCAL_KERNEL static void Run(const Job<T>& job) {
    const float alpha = job.alpha, one_minus_alpha = 1.0f - job.alpha, delta = job.delta;
    ForEachSpan(
        job, [=](T * frame, T * last, uint8_t * history, size_t count)
                 __attribute__((always_inline)) {
                   FilterSpan(frame, last, history, count, alpha, one_minus_alpha, delta, Rule{});
                 });
  }
};

void FilterPortable(const Job<float>& job) { WithRule<PortableKernel>(job); }
void FilterPortable(const Job<uint16_t>& job) { WithRule<PortableKernel>(job); }

#if defined(__x86_64__)
#define RGBDCAL_HAVE_X86_KERNELS 1

__attribute__((target("avx2"))) void FilterAvx2(const Job<uint16_t>& job) {
  WithRule<PortableKernel>(job);
}

#define RGBDCAL_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq")))

// Whether the persistence rule holds for each of 16 histories h (one per 32-bit lane, bits 8 and
// up clear), in the lanes set in `within` (the others are clear in the result).
template <typename Rule>
RGBDCAL_AVX512 inline __mmask16 RuleHolds(__mmask16 within, __m512i h) {
  if constexpr (Rule::kKind == RuleKind::kNever) {
    return 0;
  } else if constexpr (Rule::kKind == RuleKind::kAlways) {
    return within;
  } else if constexpr (Rule::kKind == RuleKind::kAllEight) {
    return _mm512_mask_cmpeq_epi32_mask(within, h, _mm512_set1_epi32(0xFF));
  } else if constexpr (Rule::kKind == RuleKind::kAtLeastOne) {
    return _mm512_mask_test_epi32_mask(within, h, _mm512_set1_epi32(Rule::kMask));
  } else {
    const __m512i x = _mm512_and_si512(h, _mm512_set1_epi32(Rule::kMask));
    return _mm512_mask_test_epi32_mask(within, x, _mm512_sub_epi32(x, _mm512_set1_epi32(1)));
  }
}

// The disparity path with AVX-512, 16 pixels per step. What limits a per-pixel temporal filter
// is the memory it moves (here 9 bytes per pixel each way: the frame, the last value, the
// history byte; a running average moves 8 in and 4 out) and, once the data is in cache, the
// number of instructions per pixel, of which mask-register operations are the dearest. So: one
// pass over contiguous spans; the history stays a byte in memory and is widened to the float
// lanes in registers; four compares per 16 pixels, ANDs folded into masked compares where
// possible, selects as blends; the last value is a masked store. The same operations in the same
// order as FilterSpan, so the results are bit-identical (the library builds without FP
// contraction).
template <typename Rule>
struct Avx512Kernel {
  RGBDCAL_AVX512 static void Run(const Job<float>& job) {
    const float alpha = job.alpha, one_minus_alpha = 1.0f - job.alpha, delta = job.delta;
    ForEachSpan(job, [=](float* frame, float* last, uint8_t* history, size_t count) {
      Span(frame, last, history, count, alpha, one_minus_alpha, delta);
    });
  }

  RGBDCAL_AVX512 static void Span(float* __restrict frame, float* __restrict last,
                                  uint8_t* __restrict history, size_t count, float alpha_value,
                                  float one_minus_alpha_value, float delta_value) {
    const __m512 alpha = _mm512_set1_ps(alpha_value);
    const __m512 one_minus_alpha = _mm512_set1_ps(one_minus_alpha_value);
    const __m512 delta = _mm512_set1_ps(delta_value);
    const __m512 zero = _mm512_setzero_ps();
    const __m512 abs_mask = _mm512_castsi512_ps(_mm512_set1_epi32(0x7FFFFFFF));
    const __m512i one = _mm512_set1_epi32(1);
    // The widening and narrowing moves in their zero-masked form with every lane kept: the plain
    // intrinsics trip GCC 12's -Wmaybe-uninitialized on their undefined pass-through operand.
    constexpr __mmask16 kAll = 0xFFFF;
    size_t i = 0;
    for (; i + 16 <= count; i += 16) {
      const __m512 c = _mm512_loadu_ps(frame + i);
      const __m512 p = _mm512_loadu_ps(last + i);
      const __m512i h = _mm512_maskz_cvtepu8_epi32(
          kAll, _mm_loadu_si128(reinterpret_cast<const __m128i*>(history + i)));
      // "!= 0" is true for NaN, as C's truthiness in FilterSpan.
      const __mmask16 valid_c = _mm512_cmp_ps_mask(c, zero, _CMP_NEQ_UQ);
      const __mmask16 valid_p = _mm512_cmp_ps_mask(p, zero, _CMP_NEQ_UQ);
      const __m512 diff = _mm512_and_ps(_mm512_sub_ps(c, p), abs_mask);
      const __mmask16 consistent =
          _mm512_mask_cmp_ps_mask(_kand_mask16(valid_c, valid_p), diff, delta, _CMP_LT_OQ);
      // p where it exists and the rule holds, then c again where valid (a jump or a new surface;
      // cheaper as a blend than as one more mask operation), then the blend where consistent.
      // Unfilled holes keep c.
      __m512 out = c;
      if constexpr (Rule::kKind != RuleKind::kNever) {
        out = _mm512_mask_mov_ps(out, RuleHolds<Rule>(valid_p, h), p);
        out = _mm512_mask_mov_ps(out, valid_c, c);
      }
      out = _mm512_mask_add_ps(out, consistent, _mm512_mul_ps(alpha, c),
                               _mm512_mul_ps(one_minus_alpha, p));
      _mm512_storeu_ps(frame + i, out);
      _mm512_mask_storeu_ps(last + i, valid_c, out);
      // Hole: h << 1; valid: 1, or (h << 1) | 1 if consistent. Narrowed by truncation.
      const __m512i doubled = _mm512_add_epi32(h, h);
      __m512i next = _mm512_mask_mov_epi32(doubled, valid_c, one);
      next = _mm512_mask_or_epi32(next, consistent, doubled, one);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(history + i),
                       _mm512_maskz_cvtepi32_epi8(kAll, next));
    }
    FilterSpan(frame + i, last + i, history + i, count - i, alpha_value, one_minus_alpha_value,
               delta_value, Rule{});
  }
};

void FilterAvx512(const Job<float>& job) { WithRule<Avx512Kernel>(job); }

#define RGBDCAL_AVX2 __attribute__((target("avx2")))

// The rule of RuleHolds for 8 histories in 32-bit lanes, as all-ones / all-zero lanes.
template <typename Rule>
RGBDCAL_AVX2 inline __m256i RuleHolds8(__m256i h) {
  if constexpr (Rule::kKind == RuleKind::kNever) {
    return _mm256_setzero_si256();
  } else if constexpr (Rule::kKind == RuleKind::kAlways) {
    return _mm256_set1_epi32(-1);
  } else if constexpr (Rule::kKind == RuleKind::kAllEight) {
    return _mm256_cmpeq_epi32(h, _mm256_set1_epi32(0xFF));
  } else {
    __m256i x = _mm256_and_si256(h, _mm256_set1_epi32(Rule::kMask));
    if constexpr (Rule::kKind == RuleKind::kAtLeastTwo) {
      x = _mm256_and_si256(x, _mm256_sub_epi32(x, _mm256_set1_epi32(1)));
    }
    // x != 0.
    return _mm256_xor_si256(_mm256_cmpeq_epi32(x, _mm256_setzero_si256()), _mm256_set1_epi32(-1));
  }
}

// The disparity path with AVX2, 8 pixels per step: Avx512Kernel's scheme with vector masks and
// blends instead of mask registers. Bit-identical to FilterSpan as well.
template <typename Rule>
struct Avx2Kernel {
  RGBDCAL_AVX2 static void Run(const Job<float>& job) {
    const float alpha = job.alpha, one_minus_alpha = 1.0f - job.alpha, delta = job.delta;
    ForEachSpan(job, [=](float* frame, float* last, uint8_t* history, size_t count) {
      Span(frame, last, history, count, alpha, one_minus_alpha, delta);
    });
  }

  RGBDCAL_AVX2 static void Span(float* __restrict frame, float* __restrict last,
                                uint8_t* __restrict history, size_t count, float alpha_value,
                                float one_minus_alpha_value, float delta_value) {
    const __m256 alpha = _mm256_set1_ps(alpha_value);
    const __m256 one_minus_alpha = _mm256_set1_ps(one_minus_alpha_value);
    const __m256 delta = _mm256_set1_ps(delta_value);
    const __m256 zero = _mm256_setzero_ps();
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
    const __m256i one = _mm256_set1_epi32(1);
    // Byte 0 of each 32-bit lane, within each 128-bit half: the narrowing by truncation.
    const __m256i low_bytes =
        _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 4, 8, 12,
                         -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    size_t i = 0;
    for (; i + 8 <= count; i += 8) {
      const __m256 c = _mm256_loadu_ps(frame + i);
      const __m256 p = _mm256_loadu_ps(last + i);
      const __m256i h =
          _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(history + i)));
      const __m256 valid_c = _mm256_cmp_ps(c, zero, _CMP_NEQ_UQ);
      const __m256 valid_p = _mm256_cmp_ps(p, zero, _CMP_NEQ_UQ);
      const __m256 diff = _mm256_and_ps(_mm256_sub_ps(c, p), abs_mask);
      const __m256 consistent =
          _mm256_and_ps(_mm256_and_ps(valid_c, valid_p), _mm256_cmp_ps(diff, delta, _CMP_LT_OQ));
      const __m256 filtered =
          _mm256_add_ps(_mm256_mul_ps(alpha, c), _mm256_mul_ps(one_minus_alpha, p));
      __m256 out = c;
      if constexpr (Rule::kKind != RuleKind::kNever) {
        const __m256 fill = _mm256_andnot_ps(
            valid_c, _mm256_and_ps(valid_p, _mm256_castsi256_ps(RuleHolds8<Rule>(h))));
        out = _mm256_blendv_ps(out, p, fill);
      }
      out = _mm256_blendv_ps(out, filtered, consistent);
      _mm256_storeu_ps(frame + i, out);
      _mm256_storeu_ps(last + i, _mm256_blendv_ps(p, out, valid_c));
      // Hole: h << 1; valid: 1, or (h << 1) | 1 if consistent.
      const __m256i doubled = _mm256_add_epi32(h, h);
      __m256i next = _mm256_blendv_epi8(doubled, one, _mm256_castps_si256(valid_c));
      next =
          _mm256_blendv_epi8(next, _mm256_or_si256(doubled, one), _mm256_castps_si256(consistent));
      const __m256i bytes = _mm256_shuffle_epi8(next, low_bytes);
      const __m128i packed =
          _mm_unpacklo_epi32(_mm256_castsi256_si128(bytes), _mm256_extracti128_si256(bytes, 1));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(history + i), packed);
    }
    FilterSpan(frame + i, last + i, history + i, count - i, alpha_value, one_minus_alpha_value,
               delta_value, Rule{});
  }
};

void FilterAvx2(const Job<float>& job) { WithRule<Avx2Kernel>(job); }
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
