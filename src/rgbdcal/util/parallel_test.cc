#include "rgbdcal/util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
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

}  // namespace
}  // namespace rgbdcal
