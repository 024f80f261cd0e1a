#include "rgbdcal/eval/error_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace rgbdcal {
namespace {

TEST(ErrorStats, HandComputedValues) {
  // Errors 1, 2, 3, 4 mm: MAE 2.5, MSE 7.5, RMSE sqrt(7.5), median 2.5, P95 3.85, max 4.
  const ErrorStats stats = ComputeErrorStats({0.004, 0.001, 0.003, 0.002});
  EXPECT_EQ(stats.pairs, 4u);
  EXPECT_NEAR(stats.mae_mm, 2.5, 1e-12);
  EXPECT_NEAR(stats.mse_mm2, 7.5, 1e-12);
  EXPECT_NEAR(stats.rmse_mm, std::sqrt(7.5), 1e-12);
  EXPECT_NEAR(stats.median_mm, 2.5, 1e-12);
  EXPECT_NEAR(stats.p95_mm, 3.85, 1e-12);
  EXPECT_NEAR(stats.max_mm, 4.0, 1e-12);
  const ErrorStats empty = ComputeErrorStats({});
  EXPECT_EQ(empty.pairs, 0u);
  EXPECT_EQ(empty.rmse_mm, 0);
}

TEST(ErrorStats, RmseIsNeverBelowMaeAndMeanOfSetsAveragesPerSetValues) {
  std::mt19937 rng(9);
  std::exponential_distribution<double> error(500.0);  // mean 2 mm
  std::vector<ErrorStats> sets;
  for (int s = 0; s < 20; ++s) {
    std::vector<double> errors(50 + 10 * s);
    for (double& e : errors) e = error(rng);
    sets.push_back(ComputeErrorStats(errors));
    EXPECT_GE(sets.back().rmse_mm, sets.back().mae_mm);
  }
  const ErrorStats mean = MeanOfSets(sets);
  double mae = 0;
  size_t pairs = 0;
  for (const ErrorStats& set : sets) {
    mae += set.mae_mm / 20;
    pairs += set.pairs;
  }
  EXPECT_NEAR(mean.mae_mm, mae, 1e-12);
  EXPECT_EQ(mean.pairs, pairs);
  EXPECT_GE(mean.rmse_mm, mean.mae_mm);
}

}  // namespace
}  // namespace rgbdcal
