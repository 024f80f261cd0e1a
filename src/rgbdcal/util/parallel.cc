#include "rgbdcal/util/parallel.h"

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

// What every item's body needs, on the calling thread's stack, filled before the job is
// published (HappensBefore(job)).
struct Job {
  const std::function<void(size_t)>* run_one;
  char done = 0;  // the address for the bodies' "happens before parallel_for returns"
};

// The body TBB copies into its task objects. Those are written by the spawning thread after the
// job was published, and handed over inside libtbb, so even reading the one pointer they hold
// looks racy to the sanitizer; that read is this function, the only one scripts/tsan.supp names
// (`race_top:PublishedJob`). Everything the body touches after it is ordered by HappensAfter(job).
__attribute__((noinline)) const Job* PublishedJob(const Job* const* slot) { return *slot; }

struct Body {
  const Job* job;
  void operator()(size_t i) const {
    const Job* published = PublishedJob(&job);
    HappensAfter(published);
    (*published->run_one)(i);
    HappensBefore(&published->done);
  }
};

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
  const std::function<void(size_t)> run_one_item = [&](size_t i) {
    try {
      fn(i);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  if (num_threads == 1 || count <= 1) {
    for (size_t i = 0; i < count; ++i) run_one_item(i);
  } else {
    // TBB caps its workers at the core count (and warns) unless told otherwise; --threads N above
    // the core count is the user's call.
    std::unique_ptr<tbb::global_control> allow;
    if (num_threads > tbb::info::default_concurrency()) {
      allow = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<size_t>(num_threads));
    }
    tbb::task_arena arena(num_threads);
    Job job;
    job.run_one = &run_one_item;
    HappensBefore(&job);
    // Step 1, TBB's default grain of one item: items are coarse (a whole view or set), so
    // balance beats amortised scheduling. The index form: TBB's inline code reads the ranges.
    arena.execute([&] { tbb::parallel_for(size_t{0}, count, size_t{1}, Body{&job}); });
    HappensAfter(&job.done);
  }
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

struct ProcessThreadLimit::Control {
  explicit Control(size_t threads)
      : control(tbb::global_control::max_allowed_parallelism, threads) {}
  tbb::global_control control;
};

ProcessThreadLimit::ProcessThreadLimit(int num_threads) {
  THROW_CHECK(num_threads >= 0) << "num_threads must be >= 0, got " << num_threads;
  if (num_threads > 0) control_ = std::make_unique<Control>(static_cast<size_t>(num_threads));
}

ProcessThreadLimit::~ProcessThreadLimit() = default;

}  // namespace rgbdcal
