#include "rgbdcal/sim/fast_random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rgbdcal::sim {
namespace {

TEST(FastRandom, NormalHasUnitMomentsAndTheRightTails) {
  FastRandom random(12345);
  const int n = 2000000;
  double sum = 0, sum_sq = 0, sum_4 = 0;
  int beyond_2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = random.Normal();
    sum += x;
    sum_sq += x * x;
    sum_4 += x * x * x * x;
    beyond_2 += std::abs(x) > 2;
  }
  // Standard errors: mean 7e-4, variance 1e-3, kurtosis ~3.5e-3 * 3; P(|x| > 2) = 0.0455 +- 1.5e-4.
  EXPECT_NEAR(sum / n, 0, 0.004);
  EXPECT_NEAR(sum_sq / n, 1, 0.006);
  EXPECT_NEAR(sum_4 / n, 3, 0.05);
  EXPECT_NEAR(static_cast<double>(beyond_2) / n, 0.0455, 0.001);
}

TEST(FastRandom, UniformIsUniformAndSeedsDiffer) {
  FastRandom a(1), b(1), c(2);
  std::vector<int> bins(10);
  bool differ = false;
  for (int i = 0; i < 100000; ++i) {
    const double x = a.Uniform();
    ASSERT_GE(x, 0);
    ASSERT_LT(x, 1);
    ++bins[static_cast<size_t>(x * 10)];
    const uint64_t same = b.NextBits(), other = c.NextBits();
    differ = differ || same != other;
  }
  for (int count : bins) EXPECT_NEAR(count, 10000, 500);
  EXPECT_TRUE(differ);
  FastRandom d(7), e(7);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(d.Normal(), e.Normal());
}

}  // namespace
}  // namespace rgbdcal::sim
