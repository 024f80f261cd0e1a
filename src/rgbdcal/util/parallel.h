// Parallel loops over independent items (views, sets, image rows), on TBB.
#pragma once

#include <cstddef>
#include <functional>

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

}  // namespace rgbdcal
