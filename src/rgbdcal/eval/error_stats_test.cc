#include "rgbdcal/eval/error_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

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

TEST(ErrorDistribution, QuantilesAndHistogramByHand) {
  // 1, 2, 3, 4 mm and 20 mm with 1 mm bins, 10 of them: quartiles at 1, 2, 3, 4, 20 mm; the
  // 20 mm error overflows.
  const ErrorDistribution d = ComputeErrorDistribution({0.004, 0.001, 0.020, 0.003, 0.002}, 4,
                                                       /*bin_mm=*/1.0, /*bins=*/10);
  ASSERT_EQ(d.quantiles_mm.size(), 5u);
  EXPECT_NEAR(d.quantiles_mm[0], 1, 1e-12);
  EXPECT_NEAR(d.quantiles_mm[1], 2, 1e-12);
  EXPECT_NEAR(d.quantiles_mm[2], 3, 1e-12);
  EXPECT_NEAR(d.quantiles_mm[4], 20, 1e-12);
  EXPECT_EQ(d.bin_mm, 1.0);
  ASSERT_EQ(d.counts.size(), 10u);
  EXPECT_EQ(d.counts[0], 0u);
  EXPECT_EQ(d.counts[1], 1u);  // [1, 2) mm
  EXPECT_EQ(d.counts[4], 1u);
  EXPECT_EQ(d.overflow, 1u);
  const ErrorDistribution empty = ComputeErrorDistribution({});
  EXPECT_TRUE(empty.quantiles_mm.empty());
  EXPECT_EQ(empty.counts.size(), 60u);
  EXPECT_THROW(ComputeErrorDistribution({0.001}, 0), std::logic_error);
}

TEST(ErrorDistribution, MedianQuantileMatchesTheStatistics) {
  std::mt19937 rng(3);
  std::exponential_distribution<double> error(500.0);
  std::vector<double> errors(333);
  for (double& e : errors) e = error(rng);
  const ErrorStats stats = ComputeErrorStats(errors);
  const ErrorDistribution d = ComputeErrorDistribution(errors, 100);
  EXPECT_NEAR(d.quantiles_mm[50], stats.median_mm, 1e-12);
  EXPECT_NEAR(d.quantiles_mm[95], stats.p95_mm, 1e-12);
  EXPECT_NEAR(d.quantiles_mm[100], stats.max_mm, 1e-12);
  size_t total = d.overflow;
  for (size_t c : d.counts) total += c;
  EXPECT_EQ(total, errors.size());
}

}  // namespace
}  // namespace rgbdcal
