#include "rgbdcal/eval/error_stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rgbdcal {

namespace {

// Linear interpolation between order statistics (the "R-7" definition numpy uses by default), in
// mm, of sorted distances in metres.
double SortedQuantileMm(const std::vector<double>& sorted_m, double q) {
  const double position = q * static_cast<double>(sorted_m.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(below + 1, sorted_m.size() - 1);
  const double fraction = position - static_cast<double>(below);
  return 1e3 * (sorted_m[below] * (1 - fraction) + sorted_m[above] * fraction);
}

}  // namespace

ErrorStats ComputeErrorStats(std::vector<double> errors_m) {
  ErrorStats stats;
  stats.pairs = errors_m.size();
  if (errors_m.empty()) return stats;
  std::sort(errors_m.begin(), errors_m.end());
  double sum = 0, sum_sq = 0;
  for (double e : errors_m) {
    sum += e * 1e3;
    sum_sq += e * e * 1e6;
  }
  const double n = static_cast<double>(errors_m.size());
  stats.mae_mm = sum / n;
  stats.mse_mm2 = sum_sq / n;
  stats.rmse_mm = std::sqrt(stats.mse_mm2);
  stats.median_mm = SortedQuantileMm(errors_m, 0.5);
  stats.p95_mm = SortedQuantileMm(errors_m, 0.95);
  stats.max_mm = 1e3 * errors_m.back();
  return stats;
}

ErrorStats MeanOfSets(const std::vector<ErrorStats>& per_set) {
  ErrorStats mean;
  int sets = 0;
  for (const ErrorStats& set : per_set) {
    if (set.pairs == 0) continue;
    ++sets;
    mean.pairs += set.pairs;
    mean.mae_mm += set.mae_mm;
    mean.mse_mm2 += set.mse_mm2;
    mean.rmse_mm += set.rmse_mm;
    mean.median_mm += set.median_mm;
    mean.p95_mm += set.p95_mm;
    mean.max_mm += set.max_mm;
  }
  if (sets == 0) return mean;
  mean.mae_mm /= sets;
  mean.mse_mm2 /= sets;
  mean.rmse_mm /= sets;
  mean.median_mm /= sets;
  mean.p95_mm /= sets;
  mean.max_mm /= sets;
  return mean;
}

ErrorDistribution ComputeErrorDistribution(std::vector<double> errors_m, int steps, double bin_mm,
                                           int bins) {
  if (steps < 1 || !(bin_mm > 0) || bins < 1) {
    throw std::logic_error("ComputeErrorDistribution: steps >= 1, bin_mm > 0 and bins >= 1");
  }
  ErrorDistribution distribution;
  distribution.bin_mm = bin_mm;
  distribution.counts.assign(static_cast<size_t>(bins), 0);
  if (errors_m.empty()) return distribution;
  std::sort(errors_m.begin(), errors_m.end());
  for (int k = 0; k <= steps; ++k) {
    distribution.quantiles_mm.push_back(
        SortedQuantileMm(errors_m, static_cast<double>(k) / static_cast<double>(steps)));
  }
  for (double e : errors_m) {
    const double bin = std::floor(e * 1e3 / bin_mm);
    if (bin >= bins) {
      ++distribution.overflow;
    } else {
      ++distribution.counts[static_cast<size_t>(std::max(0.0, bin))];
    }
  }
  return distribution;
}

}  // namespace rgbdcal
