// Parallel loops over independent items (views, sets, image rows), on TBB.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>

namespace rgbdcal {

struct ParallelOptions {
  // Number of worker threads; 0 = all hardware threads. 1 runs inline on the calling thread, in
  // order.
  int num_threads = 0;

  bool Check() const { return num_threads >= 0; }
};

// The thread count that `options` resolves to on this machine (>= 1).
int EffectiveNumThreads(const ParallelOptions& options);

// Calls `fn(i)` for every i in [0, count), spread over the threads of `options`. Items may run in
// any order and concurrently, so `fn` must only write to per-item state. The call returns when
// every item is done. If any call throws, the remaining items still run and the first exception
// (lowest index) is rethrown afterwards, so a batch can report every failure it collected itself.
void ParallelFor(size_t count, const std::function<void(size_t i)>& fn,
                 const ParallelOptions& options = {});

// Caps every TBB-based parallel loop in the process at `num_threads` threads (0: no cap) while it
// lives, the libraries' own ones included: OpenCV runs its loops (ArUco's thresholding, for one) on
// TBB in an arena of its own, which an item of ParallelFor does not bound, so without the cap
// "--threads 1" still ran detection on every core. For a program's main, not for a library: the cap
// is process-wide.
class ProcessThreadLimit {
 public:
  explicit ProcessThreadLimit(int num_threads);
  ~ProcessThreadLimit();
  ProcessThreadLimit(const ProcessThreadLimit&) = delete;
  ProcessThreadLimit& operator=(const ProcessThreadLimit&) = delete;

 private:
  struct Control;
  std::unique_ptr<Control> control_;
};

}  // namespace rgbdcal
