// A fast, deterministic random source for per-pixel image noise.
//
// std::normal_distribution on std::mt19937_64 costs ~20 ns a sample; a 1280x720 colour frame needs
// 2.8 million of them. Here: xoshiro256** (Blackman & Vigna, 2018) for bits, and normals by inverse
// transform through a table of 2^16 equal-probability quantiles of N(0, 1) (the midpoint of each
// quantile bin), so the marginal distribution is N(0, 1) to within the bin width (tails beyond
// +-4.3 sigma, probability 2e-5, are clipped there). The output is the same on every platform.
#pragma once

#include <array>
#include <cstdint>

namespace rgbdcal::sim {

class FastRandom {
 public:
  explicit FastRandom(uint64_t seed);

  uint64_t NextBits();
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(NextBits() >> 11) * 0x1.0p-53; }
  // N(0, 1).
  float Normal();

 private:
  std::array<uint64_t, 4> state_;
  uint64_t buffered_ = 0;  // spare 16-bit table indices of the last NextBits()
  int buffered_count_ = 0;
};

}  // namespace rgbdcal::sim
