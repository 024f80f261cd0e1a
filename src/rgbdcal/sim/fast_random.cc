#include "rgbdcal/sim/fast_random.h"

#include <cmath>
#include <vector>

namespace rgbdcal::sim {
namespace {

uint64_t SplitMix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// The standard normal quantile function by bisection on erfc (exact to double precision; run once
// per table entry at start-up).
double NormalQuantile(double p) {
  double low = -10, high = 10;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (low + high);
    const double cdf = 0.5 * std::erfc(-mid / std::sqrt(2.0));
    (cdf < p ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

const std::vector<float>& QuantileTable() {
  static const std::vector<float> table = [] {
    constexpr int kSize = 1 << 16;
    std::vector<float> values(kSize);
    for (int i = 0; i < kSize; ++i) {
      values[static_cast<size_t>(i)] = static_cast<float>(NormalQuantile((i + 0.5) / kSize));
    }
    return values;
  }();
  return table;
}

}  // namespace

FastRandom::FastRandom(uint64_t seed) {
  for (uint64_t& word : state_) word = SplitMix64(seed);
  QuantileTable();  // built once, before any concurrent use
}

uint64_t FastRandom::NextBits() {
  const uint64_t result = Rotl(state_[1] * 5, 7) * 9;
  const uint64_t t = state_[1] << 17;
  state_[2] ^= state_[0];
  state_[3] ^= state_[1];
  state_[1] ^= state_[2];
  state_[0] ^= state_[3];
  state_[2] ^= t;
  state_[3] = Rotl(state_[3], 45);
  return result;
}

float FastRandom::Normal() {
  if (buffered_count_ == 0) {
    buffered_ = NextBits();
    buffered_count_ = 4;
  }
  const uint32_t index = static_cast<uint32_t>(buffered_ & 0xFFFF);
  buffered_ >>= 16;
  --buffered_count_;
  return QuantileTable()[index];
}

}  // namespace rgbdcal::sim
