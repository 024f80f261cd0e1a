#include "rgbdcal/depth/temporal_filter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace rgbdcal {
namespace {

TemporalFilterOptions Options(float alpha, int delta, int persistence) {
  TemporalFilterOptions options;
  options.alpha = alpha;
  options.delta = delta;
  options.persistence = persistence;
  return options;
}

// The persistence table of realsense.md D, written out from the mode labels: `previous` holds the
// validity of the frames before the current one, bit k = frame t-1-k (older frames than 8 are
// gone).
bool RuleFromTable(int mode, unsigned previous) {
  const std::bitset<8> last8(previous & 0xFF);
  auto valid_in_last = [&](int n) { return std::bitset<8>(previous & ((1u << n) - 1)).count(); };
  switch (mode) {
    case 0:  // Disabled
      return false;
    case 1:  // Valid in 8/8
      return last8.count() == 8;
    case 2:  // Valid in 2/last 3
      return valid_in_last(3) >= 2;
    case 3:  // Valid in 2/last 4
      return valid_in_last(4) >= 2;
    case 4:  // Valid in 2/8
      return last8.count() >= 2;
    case 5:  // Valid in 1/last 2
      return valid_in_last(2) >= 1;
    case 6:  // Valid in 1/last 5
      return valid_in_last(5) >= 1;
    case 7:  // Valid in 1/8
      return last8.count() >= 1;
    case 8:  // Always
      return true;
  }
  return false;
}

using internal::TemporalKernel;

// Each test below runs on every kernel the CPU supports (they must agree with the rules, not just
// with each other). Images are 35 pixels wide so that vector kernels run both their 16-pixel body
// and their scalar tail.
class TemporalFilterKernels : public ::testing::TestWithParam<TemporalKernel> {
 protected:
  void SetUp() override {
    if (!internal::TemporalKernelSupported(GetParam())) GTEST_SKIP() << "not on this CPU";
    internal::ForceTemporalKernel(GetParam());
  }
  void TearDown() override { internal::ForceTemporalKernel(TemporalKernel::kBest); }
};

constexpr int kWidth = 35;

DisparityImage Disparity(float value) {
  DisparityImage image;
  image.depth_to_disparity = 1;
  image.data = cv::Mat(1, kWidth, CV_32FC1, cv::Scalar(value));
  return image;
}

DepthImage Depth(uint16_t value) {
  DepthImage image(kWidth, 1, 0.001);
  image.data.setTo(value);
  return image;
}

// The single value every pixel of a uniform frame must have; fails if the pixels differ.
float Uniform(const DisparityImage& image) {
  for (int u = 1; u < image.width(); ++u) EXPECT_EQ(image.at(u, 0), image.at(0, 0)) << u;
  return image.at(0, 0);
}
int Uniform(const DepthImage& image) {
  for (int u = 1; u < image.width(); ++u) EXPECT_EQ(image.at(u, 0), image.at(0, 0)) << u;
  return image.at(0, 0);
}

// Every validity history of 11 frames (2048 pixels, one history each, constant value when valid
// so nothing jumps), checked at every frame: a valid frame passes through; a hole is filled with
// the last value iff a value exists and the mode's rule holds over the previous 8 frames.
// Frames 8..10 see full 8-frame windows with older frames already dropped.
// A one-row frame of `pixels` values: `value` where `valid(i)`, else 0.
template <typename Image>
Image HistoryFrame(int pixels, float value, const std::function<bool(int)>& valid);
template <>
DisparityImage HistoryFrame(int pixels, float value, const std::function<bool(int)>& valid) {
  DisparityImage frame;
  frame.depth_to_disparity = 1;
  frame.data.create(1, pixels, CV_32FC1);
  for (int i = 0; i < pixels; ++i) frame.data.at<float>(0, i) = valid(i) ? value : 0.0f;
  return frame;
}
template <>
DepthImage HistoryFrame(int pixels, float value, const std::function<bool(int)>& valid) {
  DepthImage frame(pixels, 1, 0.001);
  for (int i = 0; i < pixels; ++i) {
    frame.data.at<uint16_t>(0, i) = valid(i) ? static_cast<uint16_t>(value) : 0;
  }
  return frame;
}

// Every validity history of 11 frames (2048 pixels, one history each, constant value when valid
// so nothing jumps), checked at every frame: a valid frame passes through; a hole is filled with
// the last value iff a value exists and the mode's rule holds over the previous 8 frames.
// Frames 8..10 see full 8-frame windows with older frames already dropped.
template <typename Image>
void CheckEveryModeOverExhaustiveHistories() {
  constexpr int kFrames = 11;
  constexpr int kPixels = 1 << kFrames;
  constexpr float kValue = 1000.0f;
  for (int mode = 0; mode <= 8; ++mode) {
    TemporalFilter filter(Options(0.4f, 20, mode));
    for (int t = 0; t < kFrames; ++t) {
      Image frame = HistoryFrame<Image>(kPixels, kValue, [t](int i) { return (i >> t) & 1; });
      filter.Apply(&frame);
      for (int i = 0; i < kPixels; ++i) {
        const bool valid_now = (i >> t) & 1;
        // Bit k of `previous` = validity at frame t-1-k.
        unsigned previous = 0;
        for (int k = 0; k < t; ++k) previous |= ((i >> (t - 1 - k)) & 1u) << k;
        const bool ever_valid = (i & ((1 << t) - 1)) != 0;
        const float expected =
            valid_now ? kValue : (ever_valid && RuleFromTable(mode, previous) ? kValue : 0.0f);
        ASSERT_EQ(frame.at(i, 0), expected)
            << "mode " << mode << " ("
            << TemporalPersistenceName(static_cast<TemporalPersistence>(mode)) << ") frame " << t
            << " history " << std::bitset<kFrames>(i);
      }
    }
  }
}

TEST_P(TemporalFilterKernels, EachPersistenceModeFollowsItsRuleOverExhaustiveHistories) {
  CheckEveryModeOverExhaustiveHistories<DisparityImage>();
}

TEST_P(TemporalFilterKernels, EachPersistenceModeFollowsItsRuleOverExhaustiveHistoriesOnZ16) {
  CheckEveryModeOverExhaustiveHistories<DepthImage>();
}

TEST_P(TemporalFilterKernels, AJumpClearsTheOlderHistory) {
  // Valid 4 times at 1000, then a jump to 2000 (>= delta): the history restarts with one frame, so
  // "2 of 8" no longer holds at the following hole; without the jump it does.
  for (const bool jump : {true, false}) {
    TemporalFilter filter(Options(0.4f, 20, 4));
    for (int t = 0; t < 5; ++t) {
      DisparityImage frame = Disparity((jump && t == 4) ? 2000 : 1000);
      filter.Apply(&frame);
    }
    DisparityImage hole = Disparity(0);
    filter.Apply(&hole);
    EXPECT_EQ(Uniform(hole), jump ? 0 : 1000) << "jump " << jump;
    // The same on Z16.
    TemporalFilter z16(Options(0.4f, 20, 4));
    for (int t = 0; t < 5; ++t) {
      DepthImage frame = Depth((jump && t == 4) ? 2000 : 1000);
      z16.Apply(&frame);
    }
    DepthImage z16_hole = Depth(0);
    z16.Apply(&z16_hole);
    EXPECT_EQ(Uniform(z16_hole), jump ? 0 : 1000) << "jump " << jump;
  }
}

TEST_P(TemporalFilterKernels, HoleFillingKeepsTheLastValueUnchanged) {
  // Persist indefinitely: the filled value is the stored last value and does not decay.
  TemporalFilter filter(Options(0.5f, 20, 8));
  DisparityImage frame = Disparity(100);
  filter.Apply(&frame);
  frame = Disparity(110);
  filter.Apply(&frame);  // 0.5 * 110 + 0.5 * 100 = 105
  EXPECT_EQ(Uniform(frame), 105.0f);
  for (int t = 0; t < 20; ++t) {
    frame = Disparity(0);
    filter.Apply(&frame);
    EXPECT_EQ(Uniform(frame), 105.0f);
  }
  frame = Disparity(107);  // back: blends with the kept 105
  filter.Apply(&frame);
  EXPECT_EQ(Uniform(frame), 106.0f);
}

TEST_P(TemporalFilterKernels, ConstantPixelsStayConstant) {
  TemporalFilter filter(Options(0.1f, 20, 3));
  for (int t = 0; t < 30; ++t) {
    DisparityImage frame = Disparity(1659.33f);
    filter.Apply(&frame);
    EXPECT_NEAR(Uniform(frame), 1659.33f, 1e-3);
  }
}

// A drift slower than delta is tracked as the exponential moving average
// y_t = a c_t + (1 - a) y_{t-1}, y_0 = c_0, and settles at a lag of r (1 - a) / a behind a ramp of
// r per frame.
TEST_P(TemporalFilterKernels, DriftingPixelsFollowTheMovingAverageWithTheExpectedLag) {
  for (const float alpha : {0.1f, 0.4f, 0.8f}) {
    const double rate = 0.5;  // per frame; |c_t - y_{t-1}| = rate / alpha <= 5 < delta 20
    TemporalFilter filter(Options(alpha, 20, 3));
    double ema = 0;
    for (int t = 0; t < 300; ++t) {
      const double c = 1000 + rate * t;
      DisparityImage frame = Disparity(static_cast<float>(c));
      filter.Apply(&frame);
      ema = t == 0 ? c : alpha * c + (1 - alpha) * ema;
      ASSERT_NEAR(Uniform(frame), ema, 1e-3 * (1 + t * 0.01)) << "alpha " << alpha << " t " << t;
      if (t == 299) {
        EXPECT_NEAR(c - frame.at(0, 0), rate * (1 - alpha) / alpha, 1e-2);
      }
    }
  }
}

TEST_P(TemporalFilterKernels, JumpsOfDeltaOrMoreRestartAndSmallerOnesBlend) {
  struct Case {
    float jump;
    bool restart;
  };
  for (const Case& c : {Case{19.0f, false}, Case{19.9f, false}, Case{20.0f, true},
                        Case{25.0f, true}, Case{-20.0f, true}, Case{-19.0f, false}}) {
    TemporalFilter filter(Options(0.4f, 20, 3));
    DisparityImage frame = Disparity(500);
    filter.Apply(&frame);
    frame = Disparity(500 + c.jump);
    filter.Apply(&frame);
    const float expected = c.restart ? 500 + c.jump : 0.4f * (500 + c.jump) + 0.6f * 500;
    EXPECT_FLOAT_EQ(Uniform(frame), expected) << "jump " << c.jump;
  }
}

TEST_P(TemporalFilterKernels, Z16TruncatesTheBlend) {
  TemporalFilter filter(Options(0.5f, 20, 3));
  DepthImage frame = Depth(1000);
  filter.Apply(&frame);
  frame = Depth(1001);
  filter.Apply(&frame);
  EXPECT_EQ(Uniform(frame), 1000);  // 1000.5 truncated
  frame = Depth(1019);              // |1019 - 1000| = 19 < 20: 1009.5 -> 1009
  filter.Apply(&frame);
  EXPECT_EQ(Uniform(frame), 1009);
  frame = Depth(1029);  // exactly 20 from 1009: restart
  filter.Apply(&frame);
  EXPECT_EQ(Uniform(frame), 1029);
}

// Random sequences with holes, drifts and jumps, as `frames` frames of width x height; with
// `special`, some pixels also take the values a float image may hold besides plain disparities
// (-0.0, NaN, infinities, negative and subnormal numbers, which the kernels must treat exactly as
// C's `!= 0`, `fabs` and `<` do).
std::vector<DisparityImage> RandomDisparitySequence(int width, int height, int frames,
                                                    uint32_t seed, bool special) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> level(500, 3000);
  std::uniform_real_distribution<float> step(-30, 30);
  std::bernoulli_distribution hole(0.3);
  std::bernoulli_distribution odd(special ? 0.1 : 0.0);
  const float kSpecial[] = {-0.0f,
                            std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            -750.0f,
                            std::numeric_limits<float>::denorm_min(),
                            5.0f};
  std::uniform_int_distribution<int> which(0, 6);
  std::vector<DisparityImage> sequence(frames);
  std::vector<float> state(static_cast<size_t>(width) * height);
  for (float& v : state) v = level(rng);
  for (DisparityImage& frame : sequence) {
    frame.depth_to_disparity = 1;
    frame.data.create(height, width, CV_32FC1);
    for (int i = 0; i < width * height; ++i) {
      state[i] += step(rng);
      float value = hole(rng) ? 0.0f : state[i];
      if (odd(rng)) value = kSpecial[which(rng)];
      frame.data.at<float>(i / width, i % width) = value;
    }
  }
  return sequence;
}

std::vector<DepthImage> RandomDepthSequence(int width, int height, int frames, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(300, 60000);
  std::uniform_int_distribution<int> step(-30, 30);
  std::bernoulli_distribution hole(0.3);
  std::vector<DepthImage> sequence;
  std::vector<int> state(static_cast<size_t>(width) * height);
  for (int& v : state) v = level(rng);
  for (int t = 0; t < frames; ++t) {
    DepthImage frame(width, height, 0.001);
    for (int i = 0; i < width * height; ++i) {
      state[i] = std::clamp(state[i] + step(rng), 1, 65535);
      frame.data.at<uint16_t>(i / width, i % width) =
          hole(rng) ? 0 : static_cast<uint16_t>(state[i]);
    }
    sequence.push_back(frame);
  }
  return sequence;
}

// Filters `sequence` (copies of it) with the portable kernel and with the kernel under test,
// each frame as a `width`-column window of a wider image when `strided` (rows then do not follow
// each other in memory), and asserts bit-identical outputs.
template <typename Image>
void ExpectBitIdenticalToPortable(const std::vector<Image>& sequence, int mode, bool strided,
                                  TemporalKernel kernel) {
  auto filter_all = [&](TemporalKernel k) {
    internal::ForceTemporalKernel(k);
    TemporalFilter filter(Options(0.3f, 20, mode));
    std::vector<cv::Mat> outputs;
    for (const Image& frame : sequence) {
      Image work = frame.Clone();
      if (strided) {
        cv::Mat wide(frame.data.rows, frame.data.cols + 7, frame.data.type(), cv::Scalar(12345));
        work.data = wide.colRange(3, 3 + frame.data.cols);
        frame.data.copyTo(work.data);
        EXPECT_FALSE(work.data.isContinuous());
      }
      filter.Apply(&work);
      outputs.push_back(work.data.clone());
    }
    return outputs;
  };
  const std::vector<cv::Mat> expected = filter_all(TemporalKernel::kPortable);
  const std::vector<cv::Mat> actual = filter_all(kernel);
  for (size_t t = 0; t < sequence.size(); ++t) {
    const size_t bytes = expected[t].total() * expected[t].elemSize();
    ASSERT_EQ(std::memcmp(actual[t].data, expected[t].data, bytes), 0)
        << "mode " << mode << " frame " << t << (strided ? " (strided)" : "");
  }
}

// All kernels give bit-identical results on random sequences with holes, drifts and jumps, in
// every mode, on images whose width is not a multiple of any vector width, stored contiguously or
// not, in disparity (with and without special float values) and in Z16.
TEST_P(TemporalFilterKernels, MatchesThePortableKernelBitForBit) {
  for (int mode = 0; mode <= 8; ++mode) {
    for (const bool strided : {false, true}) {
      ExpectBitIdenticalToPortable(RandomDisparitySequence(1283, 5, 12, 100 + mode, false), mode,
                                   strided, GetParam());
      ExpectBitIdenticalToPortable(RandomDisparitySequence(131, 7, 12, 200 + mode, true), mode,
                                   strided, GetParam());
      ExpectBitIdenticalToPortable(RandomDepthSequence(1283, 5, 12, 300 + mode), mode, strided,
                                   GetParam());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernels, TemporalFilterKernels,
                         ::testing::Values(TemporalKernel::kPortable, TemporalKernel::kAvx2,
                                           TemporalKernel::kAvx512),
                         [](const auto& info) {
                           switch (info.param) {
                             case TemporalKernel::kPortable:
                               return std::string("portable");
                             case TemporalKernel::kAvx2:
                               return std::string("avx2");
                             case TemporalKernel::kAvx512:
                               return std::string("avx512");
                             default:
                               return std::string("best");
                           }
                         });

TEST(TemporalFilter, StateResetsOnSizeFormatAndOptionChanges) {
  auto hole_after_valid_frames = [](TemporalFilter& filter, auto change) {
    DepthImage frame(4, 4, 0.001);
    for (int t = 0; t < 4; ++t) {
      frame.data.setTo(1000);
      filter.Apply(&frame);
    }
    return change(filter);
  };
  TemporalFilter filter(Options(0.4f, 20, 8));
  // Same size and format: persisted.
  EXPECT_EQ(hole_after_valid_frames(filter,
                                    [](TemporalFilter& f) {
                                      DepthImage hole(4, 4, 0.001);
                                      f.Apply(&hole);
                                      return hole.at(2, 2);
                                    }),
            1000);
  // Another size.
  EXPECT_EQ(hole_after_valid_frames(filter,
                                    [](TemporalFilter& f) {
                                      DepthImage hole(5, 4, 0.001);
                                      f.Apply(&hole);
                                      EXPECT_EQ(f.frames_since_reset(), 1);
                                      return hole.at(2, 2);
                                    }),
            0);
  // Another format (disparity after Z16).
  EXPECT_EQ(hole_after_valid_frames(filter,
                                    [](TemporalFilter& f) {
                                      DisparityImage hole;
                                      hole.depth_to_disparity = 1;
                                      hole.data = cv::Mat(4, 4, CV_32FC1, cv::Scalar(0));
                                      f.Apply(&hole);
                                      return static_cast<uint16_t>(hole.at(2, 2));
                                    }),
            0);
  // Options set (even to the same values).
  EXPECT_EQ(hole_after_valid_frames(filter,
                                    [](TemporalFilter& f) {
                                      f.SetOptions(f.options());
                                      DepthImage hole(4, 4, 0.001);
                                      f.Apply(&hole);
                                      return hole.at(2, 2);
                                    }),
            0);
  EXPECT_EQ(hole_after_valid_frames(filter,
                                    [](TemporalFilter& f) {
                                      f.Reset();
                                      DepthImage hole(4, 4, 0.001);
                                      f.Apply(&hole);
                                      return hole.at(2, 2);
                                    }),
            0);
}

TEST(TemporalFilterOptions, RangesAndDefaultsAreTheSdks) {
  const TemporalFilterOptions defaults;
  EXPECT_EQ(defaults.alpha, 0.4f);
  EXPECT_EQ(defaults.delta, 20);
  EXPECT_EQ(defaults.persistence, 3);
  EXPECT_EQ(TemporalPersistenceName(defaults.persistence_mode()), "Valid in 2/last 4");
  EXPECT_TRUE(defaults.Check());
  EXPECT_TRUE(Options(0.0f, 1, 0).Check());
  EXPECT_TRUE(Options(1.0f, 100, 8).Check());
  std::string why;
  EXPECT_FALSE(Options(-0.01f, 20, 3).Check(&why));
  EXPECT_NE(why.find("alpha"), std::string::npos);
  EXPECT_FALSE(Options(1.01f, 20, 3).Check());
  EXPECT_FALSE(Options(0.4f, 0, 3).Check());
  EXPECT_FALSE(Options(0.4f, 101, 3).Check());
  EXPECT_FALSE(Options(0.4f, 20, -1).Check());
  EXPECT_FALSE(Options(0.4f, 20, 9).Check());
  EXPECT_THROW(TemporalFilter(Options(0.4f, 20, 9)), std::logic_error);
  TemporalFilter filter;
  EXPECT_THROW(filter.SetOptions(Options(2.0f, 20, 3)), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
