#include "rgbdcal/depth/spatial_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace rgbdcal {
namespace {

DisparityImage FloatImage(int width, int height, const std::vector<float>& values) {
  DisparityImage image;
  image.depth_to_disparity = 1.0f;
  image.data.create(height, width, CV_32FC1);
  for (int i = 0; i < width * height; ++i) image.data.at<float>(i / width, i % width) = values[i];
  return image;
}

std::vector<float> Values(const DisparityImage& image) {
  std::vector<float> values;
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) values.push_back(image.at(u, v));
  }
  return values;
}

DepthImage Z16Image(int width, int height, const std::vector<uint16_t>& values) {
  DepthImage image(width, height, 0.001);
  for (int i = 0; i < width * height; ++i) {
    image.data.at<uint16_t>(i / width, i % width) = values[i];
  }
  return image;
}

std::vector<uint16_t> Values(const DepthImage& image) {
  std::vector<uint16_t> values;
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) values.push_back(image.at(u, v));
  }
  return values;
}

SpatialFilterOptions Options(float alpha, int delta, int magnitude, int holes_fill = 0) {
  SpatialFilterOptions options;
  options.alpha = alpha;
  options.delta = delta;
  options.magnitude = magnitude;
  options.holes_fill = holes_fill;
  return options;
}

// All expected values below are worked out by hand from realsense.md C (and are exact in float:
// the inputs and alphas are dyadic).

TEST(SpatialFilterFloat, OneRowAlphaBlendsForwardThenBackward) {
  // L->R: 101 -> 0.5*101 + 0.5*100 = 100.5; 103 -> 0.5*103 + 0.5*100.5 = 101.75.
  // R->L: 100.5 -> 0.5*100.5 + 0.5*101.75 = 101.125; 100 -> 0.5*100 + 0.5*101.125 = 100.5625.
  DisparityImage image = FloatImage(3, 1, {100, 101, 103});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{100.5625f, 101.125f, 101.75f}));
}

TEST(SpatialFilterFloat, AlphaIsTheWeightOfTheCurrentPixel) {
  // alpha 0.25: L->R 101 -> 0.25*101 + 0.75*100 = 100.25; 103 -> 25.75 + 75.1875 = 100.9375.
  // R->L 100.25 -> 25.0625 + 75.703125 = 100.765625; 100 -> 25 + 75.57421875 = 100.57421875.
  DisparityImage image = FloatImage(3, 1, {100, 101, 103});
  SpatialFilter(Options(0.25f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{100.57421875f, 100.765625f, 100.9375f}));
  // alpha 1 keeps every value.
  DisparityImage same = FloatImage(3, 1, {100, 101, 103});
  SpatialFilter(Options(1.0f, 20, 1), &same);
  EXPECT_EQ(Values(same), (std::vector<float>{100, 101, 103}));
}

TEST(SpatialFilterFloat, MagnitudeRepeatsTheIteration) {
  // Second iteration on {100.5625, 101.125, 101.75}:
  // L->R 101.125 -> 100.84375; 101.75 -> 0.5*101.75 + 0.5*100.84375 = 101.296875.
  // R->L 100.84375 -> 101.0703125; 100.5625 -> 100.81640625.
  DisparityImage image = FloatImage(3, 1, {100, 101, 103});
  SpatialFilter(Options(0.5f, 20, 2), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{100.81640625f, 101.0703125f, 101.296875f}));
}

TEST(SpatialFilterFloat, DeltaGatesOnRawNeighboursNotOnTheFilteredState) {
  // Raw steps 19 and 19 are both < 20, although the filtered state (109.5) is 28.5 from 138.
  // L->R: 119 -> 109.5; 138 -> 0.5*138 + 0.5*109.5 = 123.75.
  // R->L: 109.5 vs raw 123.75 -> 116.625; 100 vs raw 109.5 -> 108.3125.
  DisparityImage image = FloatImage(3, 1, {100, 119, 138});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{108.3125f, 116.625f, 123.75f}));
}

TEST(SpatialFilterFloat, AStepOfDeltaOrMoreRestartsTheScan) {
  // 100 -> 130 is 30 >= 20: an edge. L->R: 130 kept, 131 -> 130.5, 132 -> 131.25.
  // R->L: 130.5 -> 130.875, 130 -> 130.4375, 100 vs 130: edge, kept.
  DisparityImage image = FloatImage(4, 1, {100, 130, 131, 132});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{100, 130.4375f, 130.875f, 131.25f}));
  // Exactly delta is an edge too (the test is "< delta").
  DisparityImage exact = FloatImage(2, 1, {100, 120});
  SpatialFilter(Options(0.5f, 20, 1), &exact);
  EXPECT_EQ(Values(exact), (std::vector<float>{100, 120}));
}

TEST(SpatialFilterFloat, HolesStayHolesAndSplitTheScan) {
  DisparityImage image = FloatImage(5, 1, {100, 0, 104, 105, 0});
  SpatialFilter(Options(0.5f, 20, 2), &image);
  // 104/105 blend only with each other: L->R 105 -> 104.5; R->L 104 -> 104.25 (per iteration).
  // Iteration 2 from {104.25, 104.5}: L->R 104.5 -> 104.375; R->L 104.25 -> 104.3125.
  EXPECT_EQ(Values(image), (std::vector<float>{100, 0, 104.3125f, 104.375f, 0}));
}

TEST(SpatialFilterFloat, TwoByTwoHorizontalThenVertical) {
  // Rows: {100, 104} -> L->R {100, 102} -> R->L {101, 102}; {108, 112} -> {109, 110}.
  // Columns: {101, 109} -> T->B {101, 105} -> B->T {103, 105}; {102, 110} -> {104, 106}.
  DisparityImage image = FloatImage(2, 2, {100, 104, 108, 112});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{103, 104, 105, 106}));
}

TEST(SpatialFilterFloat, TwoByTwoWithAlphaAQuarter) {
  // Rows: {100, 104}: L->R 104 -> 26 + 75 = 101; R->L 100 -> 25 + 75.75 = 100.75.
  //       {108, 112}: L->R 112 -> 28 + 81 = 109; R->L 108 -> 27 + 81.75 = 108.75.
  // Columns: {100.75, 108.75}: T->B 108.75 -> 27.1875 + 75.5625 = 102.75;
  //          B->T 100.75 -> 25.1875 + 77.0625 = 102.25.
  //          {101, 109}: T->B 109 -> 27.25 + 75.75 = 103; B->T 101 -> 25.25 + 77.25 = 102.5.
  DisparityImage image = FloatImage(2, 2, {100, 104, 108, 112});
  SpatialFilter(Options(0.25f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{102.25f, 102.5f, 102.75f, 103}));
}

TEST(SpatialFilterFloat, TwoByTwoSecondIterationStartsFromTheFirstsOutput) {
  // Iteration 1 gives {103, 104, 105, 106} (TwoByTwoHorizontalThenVertical). Iteration 2:
  // rows {103, 104} -> L->R 103.5 -> R->L 103.25; {105, 106} -> 105.5 -> 105.25;
  // columns {103.25, 105.25} -> T->B 104.25 -> B->T 103.75; {103.5, 105.5} -> 104.5 -> 104.
  DisparityImage image = FloatImage(2, 2, {100, 104, 108, 112});
  SpatialFilter(Options(0.5f, 20, 2), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{103.75f, 104, 104.25f, 104.5f}));
}

TEST(SpatialFilterFloat, TwoByTwoVerticalEdgeIsKept) {
  // Rows become {101, 102} and {151, 152}; columns differ by 50 >= 20: no vertical blend.
  DisparityImage image = FloatImage(2, 2, {100, 104, 150, 154});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<float>{101, 102, 151, 152}));
}

TEST(SpatialFilterFloat, ThreeByThreeWithAHoleInTheCentre) {
  // alpha 1 would hide the order; use 0.5 and a centre hole. Rows (holes split them):
  //   {100, 100, 100} stays; {100, 0, 100} stays; {100, 100, 100} stays.
  // Columns 0 and 2 are constant; column 1 is {100, 0, 100}: stays. With holes_fill 1 (radius 2)
  // the row pass then copies the left neighbour into the hole.
  DisparityImage image = FloatImage(3, 3, {100, 100, 100, 100, 0, 100, 100, 100, 100});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(image.at(1, 1), 0.0f);
  DisparityImage filled = FloatImage(3, 3, {100, 100, 100, 120, 0, 90, 100, 100, 100});
  SpatialFilter(Options(1.0f, 20, 1, 1), &filled);
  EXPECT_EQ(filled.at(1, 1), 120.0f);  // from the left first
}

// The hole pass of realsense.md C: for an interior gap of g zeros, min(g, R-1) are filled from
// the left and then min(g - that, R-1) from the right; at the row start only from the right (and
// never pixel 0), at the row end only from the left.
TEST(SpatialFilterFloat, HoleFillRadiiFillExactlyWhatTheSpecSays) {
  const int radii[6] = {0, 2, 4, 8, 16, 255};
  for (int mode = 1; mode <= 5; ++mode) {
    const int r = radii[mode];
    for (int gap = 1; gap <= 40; ++gap) {
      // Layout: [lead zeros (gap)] 10 [gap zeros] 20 [tail zeros (gap)]
      const int width = 3 * gap + 2;
      std::vector<float> row(width, 0.0f);
      row[gap] = 10;
      row[2 * gap + 1] = 20;
      DisparityImage image = FloatImage(width, 1, row);
      SpatialFilter(Options(1.0f, 1, 1, mode), &image);
      std::vector<float> expected = row;
      // Row start: from the right, at most R-1 pixels and never pixel 0.
      for (int k = 1; k <= std::min(gap - 1, r - 1); ++k) expected[gap - k] = 10;
      // Interior gap.
      const int from_left = std::min(gap, r - 1);
      const int from_right = std::min(gap - from_left, r - 1);
      for (int k = 0; k < from_left; ++k) expected[gap + 1 + k] = 10;
      for (int k = 0; k < from_right; ++k) expected[2 * gap - k] = 20;
      // Row end: from the left only.
      for (int k = 0; k < std::min(gap, r - 1); ++k) expected[2 * gap + 2 + k] = 20;
      ASSERT_EQ(Values(image), expected) << "holes_fill " << mode << " gap " << gap;
    }
  }
}

TEST(SpatialFilterFloat, HoleFillIsRowOnlyAndRunsAfterTheIterations) {
  // A vertical gap (a hole column in a 1-wide image) is never filled.
  DisparityImage column = FloatImage(1, 3, {100, 0, 100});
  SpatialFilter(Options(0.5f, 20, 1, 5), &column);
  EXPECT_EQ(column.at(0, 1), 0.0f);
  // The filled pixel is not smoothed afterwards: with alpha 0.5 a smoothed copy would differ.
  DisparityImage row = FloatImage(3, 1, {100, 0, 110});
  SpatialFilter(Options(0.5f, 20, 1, 1), &row);
  EXPECT_EQ(Values(row), (std::vector<float>{100, 100, 110}));
}

// Noise reduction on a flat board: without edges every scan is the linear recursion
// y[k] = a x[k] + (1 - a) y[k-1]; forward + backward has the power response
// G(w) = a^2 / (1 - 2 (1 - a) cos w + (1 - a)^2), and M iterations of rows and columns scale
// white noise variance by [ (1/2pi) Int G(w)^(2M) dw ]^2. The RMS must drop by the square root.
double ExpectedRmsFactor(double alpha, int magnitude) {
  const int n = 1 << 16;
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    const double w = 2 * M_PI * k / n;
    const double g =
        alpha * alpha / (1 - 2 * (1 - alpha) * std::cos(w) + (1 - alpha) * (1 - alpha));
    sum += std::pow(g, 2 * magnitude);
  }
  const double per_axis = sum / n;
  return std::sqrt(per_axis * per_axis);
}

TEST(SpatialFilterFloat, ReducesNoiseOnAFlatBoardByTheExpectedFactor) {
  // A D415-sized board; the output noise is correlated over the filter's width, so the variance
  // is pooled over several noise draws to keep the estimate's own error near 1 %.
  for (const auto& [alpha, magnitude] :
       {std::pair{0.5f, 2}, std::pair{0.4f, 3}, std::pair{0.8f, 1}}) {
    const int width = 1280, height = 720;
    double sum2 = 0;
    int64_t count = 0;
    for (uint32_t seed = 1; seed <= 4; ++seed) {
      std::mt19937 rng(seed);
      std::normal_distribution<float> noise(0.0f, 1.0f);
      std::vector<float> values(width * height);
      for (float& v : values) v = 1000.0f + noise(rng);
      DisparityImage image = FloatImage(width, height, values);
      SpatialFilter(Options(alpha, 20, magnitude), &image);
      // Away from the borders, where the recursion has not settled.
      for (int v = 60; v < height - 60; ++v) {
        for (int u = 60; u < width - 60; ++u) {
          sum2 += std::pow(image.at(u, v) - 1000.0, 2);
          ++count;
        }
      }
    }
    const double rms = std::sqrt(sum2 / count);  // the input RMS is 1
    const double expected = ExpectedRmsFactor(alpha, magnitude);
    EXPECT_NEAR(rms, expected, 0.05 * expected) << "alpha " << alpha << " magnitude " << magnitude;
  }
}

TEST(SpatialFilterFloat, AStepLargerThanDeltaStaysAStep) {
  // Two flat halves 40 apart (delta 20) with unit noise: each half is smoothed, the step is not.
  const int width = 320, height = 240;
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::vector<float> values(width * height);
  for (int i = 0; i < width * height; ++i)
    values[i] = (i % width < width / 2 ? 1000 : 1040) + noise(rng);
  DisparityImage image = FloatImage(width, height, values);
  SpatialFilter(Options(0.5f, 20, 2), &image);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const float level = u < width / 2 ? 1000.0f : 1040.0f;
      // Raw noise stays within 5.5 sigma here; smoothing only shrinks it. A blend across the
      // step would pull pixels next to it ~10 or more towards the other side.
      ASSERT_NEAR(image.at(u, v), level, 5.5) << u << "," << v;
    }
  }
}

// realsense.md C's float path, written as the spec states it: one element at a time, every scan
// in place, the two-state scan with its raw-neighbour edge test, then the row-only hole pass.
void ScanAsTheSpecSays(std::vector<float>& line, float alpha, float delta) {
  float state = line[0], prev_raw = state;
  bool valid = state > 0;
  for (size_t k = 1; k < line.size(); ++k) {
    const float v = line[k];
    if (!(v > 0)) {
      valid = false;
      prev_raw = v;
    } else if (!valid) {
      state = prev_raw = v;
      valid = true;
    } else {
      if (std::fabs(prev_raw - v) < delta) {
        const float current = v * alpha;
        const float previous = state * (1.0f - alpha);
        line[k] = state = current + previous;
      } else {
        state = v;
      }
      prev_raw = v;
    }
  }
}

void SpatialFilterAsTheSpecSays(const SpatialFilterOptions& options, DisparityImage* image) {
  cv::Mat& data = image->data;
  const int width = data.cols, height = data.rows;
  const float delta = static_cast<float>(options.delta);
  auto scan = [&](int count, auto&& at) {
    std::vector<float> line(static_cast<size_t>(count));
    for (int k = 0; k < count; ++k) line[static_cast<size_t>(k)] = at(k);
    ScanAsTheSpecSays(line, options.alpha, delta);
    for (int k = 0; k < count; ++k) at(k) = line[static_cast<size_t>(k)];
  };
  for (int i = 0; i < options.magnitude; ++i) {
    for (int y = 0; y < height; ++y) {
      scan(width, [&](int k) -> float& { return data.at<float>(y, k); });
      scan(width, [&](int k) -> float& { return data.at<float>(y, width - 1 - k); });
    }
    for (int x = 0; x < width; ++x) {
      scan(height, [&](int k) -> float& { return data.at<float>(k, x); });
      scan(height, [&](int k) -> float& { return data.at<float>(height - 1 - k, x); });
    }
  }
  if (options.holes_fill == 0) return;
  const int radius = options.HoleFillRadius();
  for (int y = 0; y < height; ++y) {
    int fill = 0;
    for (int x = 1; x < width; ++x) {
      float& value = data.at<float>(y, x);
      if (value == 0 && !std::signbit(value)) {
        if (++fill < radius) value = data.at<float>(y, x - 1);
      } else {
        fill = 0;
      }
    }
    fill = 0;
    for (int x = width - 1; x >= 1; --x) {
      float& value = data.at<float>(y, x);
      if (value == 0 && !std::signbit(value)) {
        if (++fill < radius) value = x + 1 < width ? data.at<float>(y, x + 1) : 0.0f;
      } else {
        fill = 0;
      }
    }
  }
}

TEST(SpatialFilterFloat, EqualsTheSpecWrittenOutOnEveryImageShape) {
  // Widths and heights around the fast path's blocks (4 x 4 transposes, 16-row strips):
  // bit-identical output on noisy disparity with holes and steps larger than delta.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> level(60.0f, 70.0f), noise(-3.0f, 3.0f);
  std::uniform_int_distribution<int> pick(0, 9);
  for (int width : {1, 2, 3, 4, 5, 7, 8, 15, 16, 17, 33, 70}) {
    for (int height : {1, 2, 3, 4, 5, 15, 16, 17, 19, 33}) {
      std::vector<float> values(static_cast<size_t>(width * height));
      for (float& v : values) {
        const int kind = pick(rng);
        v = kind == 0 ? 0.0f : kind == 1 ? level(rng) + 30.0f : level(rng) + noise(rng);
      }
      for (const SpatialFilterOptions& options :
           {Options(0.4f, 4, 3, 1), Options(0.5f, 20, 2, 0), Options(0.25f, 6, 1, 5)}) {
        DisparityImage fast = FloatImage(width, height, values);
        DisparityImage spec = FloatImage(width, height, values);
        SpatialFilter(options, &fast);
        SpatialFilterAsTheSpecSays(options, &spec);
        ASSERT_EQ(Values(fast), Values(spec))
            << width << "x" << height << " " << options.ToString();
      }
    }
  }
}

TEST(SpatialFilterZ16, OneRowWithHoleFillingInsideTheScans) {
  // realsense.md C, integer path, holes_fill 1 (R = 2), alpha 0.5, delta 20:
  // L->R over x = 1..4: 104 -> (104 + 100)/2 + 0.5 -> 102; x2 hole next to 102 -> 102 (1st fill);
  //   x3 hole: fill count 2 is not < 2 -> stays 0; x4: left is 0 -> nothing. x5 untouched.
  // R->L over x = 4..0: x4 hole next to 110 -> 110; x3 hole: count 2 -> 0; x2 102 vs right 0
  //   -> nothing; x1 102 vs 102 -> 102; x0 100 vs 102 -> 101.
  DepthImage image = Z16Image(6, 1, {100, 104, 0, 0, 0, 110});
  SpatialFilter(Options(0.5f, 20, 1, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{101, 102, 102, 0, 110, 110}));
}

// The Z16 path fills inside its horizontal scans (realsense.md C, integer path): left->right over
// x = 1..W-2 a zero copies its (already filled) left neighbour, at most R-1 times in a row, and
// the count restarts at a pair of valid neighbours; then right->left over x = W-2..0 the same from
// the right. With alpha 1 and values 1000 apart (delta 1) nothing blends, so on
//   [lead zeros (g)] A A [gap (g)] B B [tail zeros (g)]
// the lead gets min(g, R-1) copies of A from the right (pixel 0 included), the gap min(g, R-1)
// copies of A and then up to R-1 of B, the tail min(g-1, R-1) copies of B from the left (the last
// pixel is never visited), and nothing else changes.
TEST(SpatialFilterZ16, HoleFillRadiiFillExactlyWhatTheSpecSays) {
  const int radii[6] = {0, 2, 4, 8, 16, 255};
  constexpr uint16_t kA = 1000, kB = 2000;
  for (int mode = 1; mode <= 5; ++mode) {
    const int r = radii[mode];
    for (int gap = 1; gap <= 40; ++gap) {
      const int width = 3 * gap + 4;
      std::vector<uint16_t> row(width, 0);
      row[gap] = row[gap + 1] = kA;
      row[2 * gap + 2] = row[2 * gap + 3] = kB;
      DepthImage image = Z16Image(width, 1, row);
      SpatialFilter(Options(1.0f, 1, 1, mode), &image);
      std::vector<uint16_t> expected = row;
      for (int k = 1; k <= std::min(gap, r - 1); ++k) expected[gap - k] = kA;
      const int from_left = std::min(gap, r - 1);
      const int from_right = std::min(gap - from_left, r - 1);
      for (int k = 0; k < from_left; ++k) expected[gap + 2 + k] = kA;
      for (int k = 0; k < from_right; ++k) expected[2 * gap + 1 - k] = kB;
      for (int k = 0; k < std::min(gap - 1, r - 1); ++k) expected[2 * gap + 4 + k] = kB;
      ASSERT_EQ(Values(image), expected) << "holes_fill " << mode << " gap " << gap;
    }
  }
}

TEST(SpatialFilterZ16, LeftToRightBlendsUpToDeltaInclusiveAndSkipsTheLastPixel) {
  // 100 -> 120 differ by exactly delta 20: blended on Z16 (<=): 110; 140 is the last pixel:
  // untouched by L->R. R->L: x1 110 vs 140: 30 > 20: kept; x0 100 vs 110 -> 105.
  DepthImage image = Z16Image(3, 1, {100, 120, 140});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{105, 110, 140}));
}

TEST(SpatialFilterZ16, RightToLeftTreatsOneAsAHole) {
  // A 1 is valid L->R (>= 1) but a hole R->L (must be > 1): with hole filling it is overwritten
  // by its right neighbour. L->R: x1 = 1 vs 50: |diff| 49 > delta: kept. R->L: x1 = 1 is a hole
  // next to 60 -> 60; x0 50 vs 60 -> 0.5*50 + 0.5*60 + 0.5 -> 55.
  DepthImage image = Z16Image(3, 1, {50, 1, 60});
  SpatialFilter(Options(0.5f, 20, 1, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{55, 60, 60}));
}

TEST(SpatialFilterZ16, TopToBottomHasNoValidityTest) {
  // Column {10, 0}: |10 - 0| < 20, so T->B blends into the hole: 0.5*0 + 0.5*10 + 0.5 -> 5; then
  // B->T (both valid now): 0.5*10 + 0.5*5 + 0.5 -> 8.
  DepthImage image = Z16Image(1, 2, {10, 0});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{8, 5}));
  // Large depths next to a hole are far more than delta away: the hole stays.
  DepthImage far = Z16Image(1, 2, {1000, 0});
  SpatialFilter(Options(0.5f, 20, 1), &far);
  EXPECT_EQ(Values(far), (std::vector<uint16_t>{1000, 0}));
}

TEST(SpatialFilterZ16, RoundsToNearest) {
  // 101 -> 0.5*101 + 0.5*100 + 0.5 = 101.0 -> 101; then R->L 100 vs 101 -> 100.5 + 0.5 -> 101.
  DepthImage image = Z16Image(3, 1, {100, 101, 500});
  SpatialFilter(Options(0.5f, 20, 1), &image);
  EXPECT_EQ(Values(image), (std::vector<uint16_t>{101, 101, 500}));
}

TEST(SpatialFilterOptions, RangesAndDefaultsAreTheSdks) {
  const SpatialFilterOptions defaults;
  EXPECT_EQ(defaults.alpha, 0.5f);
  EXPECT_EQ(defaults.delta, 20);
  EXPECT_EQ(defaults.magnitude, 2);
  EXPECT_EQ(defaults.holes_fill, 0);
  EXPECT_TRUE(defaults.Check());
  std::string why;
  EXPECT_FALSE(Options(0.24f, 20, 2).Check(&why));
  EXPECT_NE(why.find("alpha"), std::string::npos);
  EXPECT_FALSE(Options(1.01f, 20, 2).Check());
  EXPECT_FALSE(Options(NAN, 20, 2).Check());
  EXPECT_FALSE(Options(0.5f, 0, 2).Check());
  EXPECT_FALSE(Options(0.5f, 51, 2).Check());
  EXPECT_FALSE(Options(0.5f, 20, 0).Check());
  EXPECT_FALSE(Options(0.5f, 20, 6).Check());
  EXPECT_FALSE(Options(0.5f, 20, 2, -1).Check());
  EXPECT_FALSE(Options(0.5f, 20, 2, 6).Check());
  EXPECT_TRUE(Options(0.25f, 1, 1, 0).Check());
  EXPECT_TRUE(Options(1.0f, 50, 5, 5).Check());
  const int radii[6] = {0, 2, 4, 8, 16, 255};
  for (int mode = 0; mode <= 5; ++mode)
    EXPECT_EQ(Options(0.5f, 20, 2, mode).HoleFillRadius(), radii[mode]);
  DisparityImage image = FloatImage(2, 1, {1, 2});
  EXPECT_THROW(SpatialFilter(Options(0.1f, 20, 2), &image), std::logic_error);
  DepthImage depth(2, 2, 0.001);
  EXPECT_THROW(SpatialFilter(Options(0.5f, 20, 9), &depth), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
