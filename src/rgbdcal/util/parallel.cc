#include "rgbdcal/util/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <exception>
#include <memory>
#include <vector>

#include "rgbdcal/util/error.h"

// ThreadSanitizer (GCC defines __SANITIZE_THREAD__, clang has the feature test).
#if defined(__SANITIZE_THREAD__)
#define RGBDCAL_THREAD_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define RGBDCAL_THREAD_SANITIZER 1
#endif
#endif
#ifdef RGBDCAL_THREAD_SANITIZER
#include <sanitizer/tsan_interface.h>
#endif

namespace rgbdcal {
namespace {

// TBB hands tasks to its workers inside libtbb, which is not built with ThreadSanitizer, so the
// sanitizer does not see that everything before tbb::parallel_for happens before each body, and
// each body before parallel_for returns; it then reports our own per-item state as racy. These
// state the two edges TBB guarantees (no-ops in other builds). Races between bodies stay visible.
inline void HappensBefore(const void* sync) {
#ifdef RGBDCAL_THREAD_SANITIZER
  __tsan_release(const_cast<void*>(sync));
#else
  (void)sync;
#endif
}
inline void HappensAfter(const void* sync) {
#ifdef RGBDCAL_THREAD_SANITIZER
  __tsan_acquire(const_cast<void*>(sync));
#else
  (void)sync;
#endif
}

}  // namespace

int EffectiveNumThreads(const ParallelOptions& options) {
  THROW_CHECK(options.Check()) << "num_threads must be >= 0, got " << options.num_threads;
  if (options.num_threads > 0) return options.num_threads;
  return std::max(1, tbb::info::default_concurrency());
}

void ParallelFor(size_t count, const std::function<void(size_t i)>& fn,
                 const ParallelOptions& options) {
  const int num_threads = EffectiveNumThreads(options);
  // One slot per item keeps exception capture free of locks and makes the rethrown one
  // deterministic.
  std::vector<std::exception_ptr> errors(count);
  auto run_one = [&](size_t i) {
    try {
      fn(i);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  if (num_threads == 1 || count <= 1) {
    for (size_t i = 0; i < count; ++i) run_one(i);
  } else {
    // TBB caps its workers at the core count (and warns) unless told otherwise; --threads N above
    // the core count is the user's call.
    std::unique_ptr<tbb::global_control> allow;
    if (num_threads > tbb::info::default_concurrency()) {
      allow = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<size_t>(num_threads));
    }
    tbb::task_arena arena(num_threads);
    const char start = 0, finish = 0;  // addresses for the sanitizer's happens-before edges
    HappensBefore(&start);
    arena.execute([&] {
      // Grain size 1: items are coarse (a whole view), so balance beats amortised scheduling.
      tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 1),
                        [&](const tbb::blocked_range<size_t>& range) {
                          HappensAfter(&start);
                          for (size_t i = range.begin(); i != range.end(); ++i) run_one(i);
                          HappensBefore(&finish);
                        });
    });
    HappensAfter(&finish);
  }
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace rgbdcal
