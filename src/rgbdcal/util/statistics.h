// Small statistics shared across modules.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace rgbdcal {

// The median of `values` (the upper of the two middle values when their count is even); NaN when
// there are none.
inline double Median(std::vector<double> values) {
  if (values.empty()) return NAN;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace rgbdcal
