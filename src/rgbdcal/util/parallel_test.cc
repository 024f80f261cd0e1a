#include "rgbdcal/util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace rgbdcal {
namespace {

TEST(ParallelFor, VisitsEveryItemOnceForAnyThreadCount) {
  for (int threads : {0, 1, 2, 4}) {
    std::vector<std::atomic<int>> visits(1000);
    ParallelFor(visits.size(), [&](size_t i) { visits[i].fetch_add(1); }, {threads});
    for (size_t i = 0; i < visits.size(); ++i) ASSERT_EQ(visits[i].load(), 1) << "item " << i;
  }
}

TEST(ParallelFor, OneThreadRunsInOrderOnCaller) {
  std::vector<size_t> order;
  const std::thread::id caller = std::this_thread::get_id();
  ParallelFor(5,
              [&](size_t i) {
                EXPECT_EQ(std::this_thread::get_id(), caller);
                order.push_back(i);
              },
              {1});
  EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2, 3, 4}));
}

TEST(ParallelFor, UsesNoMoreThreadsThanAsked) {
  std::mutex mutex;
  std::set<std::thread::id> ids;
  ParallelFor(200,
              [&](size_t) {
                std::this_thread::sleep_for(std::chrono::microseconds(200));
                std::lock_guard<std::mutex> lock(mutex);
                ids.insert(std::this_thread::get_id());
              },
              {2});
  EXPECT_LE(ids.size(), 2u);
}

TEST(ParallelFor, RunsAllItemsThenRethrowsLowestFailure) {
  std::atomic<int> ran{0};
  try {
    ParallelFor(50,
                [&](size_t i) {
                  ran.fetch_add(1);
                  if (i == 7 || i == 30) throw std::runtime_error("item " + std::to_string(i));
                },
                {2});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "item 7");
  }
  EXPECT_EQ(ran.load(), 50);
}

TEST(ParallelFor, RejectsNegativeThreadCount) {
  EXPECT_THROW(ParallelFor(1, [](size_t) {}, {-1}), std::logic_error);
  EXPECT_GE(EffectiveNumThreads({}), 1);
  EXPECT_EQ(EffectiveNumThreads({3}), 3);
}

// The threads OpenCV's parallel_for_ runs 64 items on (OpenCV runs them on TBB, in an arena of its
// own). The first item waits (up to 2 s) for a second thread to take one, so that whether one
// joins does not depend on how busy the machine is: where none may, the wait runs out.
std::set<std::thread::id> OpenCvLoopThreads() {
  std::mutex mutex;
  std::condition_variable joined;
  std::set<std::thread::id> ids;
  cv::parallel_for_(cv::Range(0, 64), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      std::unique_lock<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
      joined.notify_all();
      if (i == 0) joined.wait_for(lock, std::chrono::seconds(2), [&] { return ids.size() >= 2; });
    }
  });
  return ids;
}

TEST(ProcessThreadLimit, BoundsOpenCvsOwnLoops) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "needs two cores to tell";
  // Uncapped, OpenCV spreads the loop over the cores: the cap below has something to stop.
  EXPECT_GE(OpenCvLoopThreads().size(), 2u);
  {
    const ProcessThreadLimit limit(1);
    const std::set<std::thread::id> ids = OpenCvLoopThreads();
    EXPECT_EQ(ids, std::set<std::thread::id>{std::this_thread::get_id()});
  }
  {
    const ProcessThreadLimit no_limit(0);
    EXPECT_GE(OpenCvLoopThreads().size(), 2u);
  }
  EXPECT_THROW(ProcessThreadLimit(-1), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
