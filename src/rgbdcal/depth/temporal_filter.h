// Temporal filter with the semantics of the RealSense SDK's temporal_filter (realsense.md D): a
// per-pixel exponential moving average over frames that restarts on jumps, and a "persistence"
// rule that fills a momentary hole with the last value if the pixel was valid often enough lately.
//
// Per pixel, with c the current value (0 = no data) and p the stored last value:
//   c != 0, p != 0 and |c - p| < delta:  out = last = alpha * c + (1 - alpha) * p
//                                        (Z16: truncated toward zero; disparity: as is)
//   c != 0 otherwise (new surface/jump): out = last = c, and the validity history restarts
//   c == 0:                               out = p if p != 0 and the persistence rule holds over
//                                         the previous frames' validity, else 0; last keeps p.
// The history is "valid in frame t-1, t-2, ... t-8"; a jump clears the older frames.
// `delta` is in data units: 1/32 px in disparity (delta 20 = 0.625 px), depth units on Z16.
//
// The state (last values, histories) is reset when the frame format (Z16 vs disparity) or size
// changes and whenever options are set, as the SDK does. Meant for static scenes: it smears moving
// objects. Not thread-safe: one filter per stream.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include "rgbdcal/depth/disparity.h"
#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// The SDK's persistence modes (RS2_OPTION_HOLES_FILL of the temporal filter) and their rules,
// evaluated over the previous frames' validity before the current frame is added.
enum class TemporalPersistence : int {
  kDisabled = 0,       // never fill
  kValid8Of8 = 1,      // valid in all of the last 8 frames
  kValid2OfLast3 = 2,  // valid in at least 2 of the last 3
  kValid2OfLast4 = 3,  // valid in at least 2 of the last 4 (the default)
  kValid2Of8 = 4,      // valid in at least 2 of the last 8
  kValid1OfLast2 = 5,  // valid in at least 1 of the last 2
  kValid1OfLast5 = 6,  // valid in at least 1 of the last 5
  kValid1Of8 = 7,      // valid in at least 1 of the last 8
  kAlways = 8,         // "persist indefinitely": fill whenever a last value exists
};

// The SDK's option description of a mode, e.g. "Valid in 2/last 4".
std::string_view TemporalPersistenceName(TemporalPersistence mode);

// Option names, ranges and defaults as the SDK's (RS2_OPTION_FILTER_SMOOTH_ALPHA, _SMOOTH_DELTA,
// _HOLES_FILL).
struct TemporalFilterOptions {
  float alpha = 0.4f;   // weight of the current frame, [0, 1]
  int delta = 20;       // jump threshold in data units, [1, 100]
  int persistence = 3;  // TemporalPersistence value, [0, 8]

  static constexpr int kMinDelta = 1, kMaxDelta = 100;
  static constexpr int kMaxPersistence = 8;

  bool Check(std::string* why = nullptr) const;
  TemporalPersistence persistence_mode() const {
    return static_cast<TemporalPersistence>(persistence);
  }
  // "alpha=0.4 delta=20 persistence=3".
  std::string ToString() const;
};

namespace internal {

// A std::allocator on 64-byte (cache-line) boundaries: the filter's state arrays then line up with
// OpenCV's image buffers, and whole-vector loads and stores never straddle two lines.
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlignment)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlignment); }
  template <typename U>
  bool operator==(const CacheLineAllocator<U>&) const {
    return true;
  }
  template <typename U>
  bool operator!=(const CacheLineAllocator<U>&) const {
    return false;
  }
};
template <typename T>
using CacheLineVector = std::vector<T, CacheLineAllocator<T>>;

}  // namespace internal

class TemporalFilter {
 public:
  // Throws std::logic_error if the options fail Check().
  explicit TemporalFilter(const TemporalFilterOptions& options = {});

  const TemporalFilterOptions& options() const { return options_; }
  // Sets the options and resets the state. Throws std::logic_error if they fail Check().
  void SetOptions(const TemporalFilterOptions& options);
  // Forgets every previous frame.
  void Reset();

  // Filters the next frame of the sequence in place. Throws std::logic_error on a wrong type
  // (CV_32FC1 resp. CV_16UC1).
  void Apply(DisparityImage* disparity);
  void Apply(DepthImage* depth);

  // Frames filtered since the last reset.
  int64_t frames_since_reset() const { return frames_; }

 private:
  enum class Format { kNone, kZ16, kDisparity };
  void PrepareState(Format format, int width, int height);

  TemporalFilterOptions options_;
  Format format_ = Format::kNone;
  int width_ = 0;
  int height_ = 0;
  internal::CacheLineVector<uint16_t> last_z16_;
  internal::CacheLineVector<float> last_disparity_;
  // Bit k set = the pixel was valid in frame t-1-k.
  internal::CacheLineVector<uint8_t> history_;
  int64_t frames_ = 0;
};

namespace internal {

// The implementations behind TemporalFilter::Apply; they give bit-identical results. Apply picks
// the best one the CPU supports unless one is forced. On disparity kAvx2 and kAvx512 are
// hand-written; on Z16 kAvx2 is the portable kernel compiled for AVX2, and kAvx512 runs it too.
// For tests and benchmarks; process-wide.
enum class TemporalKernel { kBest, kPortable, kAvx2, kAvx512 };
bool TemporalKernelSupported(TemporalKernel kernel);
// Throws std::logic_error if the CPU does not support `kernel`.
void ForceTemporalKernel(TemporalKernel kernel);
// The kernel Apply uses now (never kBest).
TemporalKernel ActiveTemporalKernel();

}  // namespace internal

}  // namespace rgbdcal
