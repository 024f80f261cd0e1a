// Error statistics of labelled-point distances (paper §2.1, eq. 8-9): MAE = mean(e),
// MSE = mean(e^2), RMSE = sqrt(MSE), plus median, 95th percentile and maximum, in millimetres.
//
// Two aggregations, always named: `pooled` (all pairs together) and `mean_of_sets` (each statistic
// computed per set, then averaged over the sets, as the paper's program does). Pooled statistics
// always satisfy RMSE >= MAE; the mean of per-set RMSEs is also >= the mean of per-set MAEs.
#pragma once

#include <cstddef>
#include <vector>

namespace rgbdcal {

struct ErrorStats {
  size_t pairs = 0;
  double mae_mm = 0;
  double mse_mm2 = 0;
  double rmse_mm = 0;
  double median_mm = 0;
  double p95_mm = 0;
  double max_mm = 0;
};

// From distances in metres. An empty input gives pairs = 0 and zeros.
ErrorStats ComputeErrorStats(std::vector<double> errors_m);

// The paper's mean of per-set statistics (sets with no pairs are skipped); pairs is the total.
ErrorStats MeanOfSets(const std::vector<ErrorStats>& per_set);

// The shape of a set of errors for plots (reports): quantiles_mm[k] is the k/steps quantile (R-7,
// as ComputeErrorStats), so quantiles_mm.front() is the minimum and .back() the maximum; histogram
// counts errors in bins of bin_mm from 0 (bin k: [k, k+1) * bin_mm), errors at or beyond
// bins * bin_mm in `overflow`. Empty input: no quantiles, all counts 0.
struct ErrorDistribution {
  std::vector<double> quantiles_mm;
  double bin_mm = 0;
  std::vector<size_t> counts;
  size_t overflow = 0;
};

// From distances in metres. Preconditions (std::logic_error): steps >= 1, bin_mm > 0, bins >= 1.
ErrorDistribution ComputeErrorDistribution(std::vector<double> errors_m, int steps = 100,
                                           double bin_mm = 0.25, int bins = 60);

}  // namespace rgbdcal
