#include "rgbdcal/eval/error_stats.h"

#include <algorithm>
#include <cmath>

namespace rgbdcal {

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
  // Linear interpolation between order statistics (the "R-7" definition numpy uses by default).
  auto quantile = [&](double q) {
    const double position = q * (n - 1);
    const size_t below = static_cast<size_t>(std::floor(position));
    const size_t above = std::min(below + 1, errors_m.size() - 1);
    const double fraction = position - static_cast<double>(below);
    return 1e3 * (errors_m[below] * (1 - fraction) + errors_m[above] * fraction);
  };
  stats.median_mm = quantile(0.5);
  stats.p95_mm = quantile(0.95);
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

}  // namespace rgbdcal
