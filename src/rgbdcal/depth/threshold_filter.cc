#include "rgbdcal/depth/threshold_filter.h"

#include <cstdint>
#include <sstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {

bool ThresholdOptions::Check(std::string* why) const {
  if (!(min_m >= 0 && min_m <= max_m && max_m <= kMaxDistanceM)) {
    if (why) {
      std::ostringstream out;
      out << "need 0 <= min_m <= max_m <= 16, got min_m=" << min_m << " max_m=" << max_m;
      *why = out.str();
    }
    return false;
  }
  return true;
}

std::string ThresholdOptions::ToString() const {
  std::ostringstream out;
  out << "min_m=" << min_m << " max_m=" << max_m;
  return out.str();
}

void ThresholdFilter(const ThresholdOptions& options, DepthImage* depth) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "ThresholdOptions: " << why;
  THROW_CHECK(depth != nullptr);
  THROW_CHECK(depth->data.type() == CV_16UC1) << "depth must be CV_16UC1";
  // The SDK keeps a pixel if min <= units * value <= max in float. That product is monotonic in
  // the value, so the kept values are one integer range [lo, hi]: find it once, then the loop is a
  // pair of integer compares.
  const float units = static_cast<float>(depth->depth_units_m);
  const float min_m = static_cast<float>(options.min_m);
  const float max_m = static_cast<float>(options.max_m);
  auto keep = [&](int value) {
    const float dist = units * static_cast<float>(value);
    return dist >= min_m && dist <= max_m;
  };
  // Smallest kept value >= 1 and largest kept value <= 65535, by bisection on the monotone test.
  int lo = 1, hi = 65535;
  {
    int a = 1, b = 65536;  // first value with dist >= min_m lies in [a, b]
    while (a < b) {
      const int m = a + (b - a) / 2;
      if (units * static_cast<float>(m) >= min_m) {
        b = m;
      } else {
        a = m + 1;
      }
    }
    lo = a;
    a = 0;
    b = 65535;  // last value with dist <= max_m lies in [a, b]
    while (a < b) {
      const int m = a + (b - a + 1) / 2;
      if (units * static_cast<float>(m) <= max_m) {
        a = m;
      } else {
        b = m - 1;
      }
    }
    hi = a;
  }
  const bool any = lo <= hi && lo <= 65535 && keep(lo);
  for (int v = 0; v < depth->height(); ++v) {
    uint16_t* row = depth->data.ptr<uint16_t>(v);
    for (int u = 0; u < depth->width(); ++u) {
      const int value = row[u];
      row[u] = (any && value >= lo && value <= hi) ? row[u] : uint16_t{0};
    }
  }
}

}  // namespace rgbdcal
