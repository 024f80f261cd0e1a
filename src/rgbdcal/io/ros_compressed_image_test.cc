#include "rgbdcal/io/ros_compressed_image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <ros/serialization.h>
#include <sensor_msgs/CompressedImage.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/realsense_msgs.h"
#include "rgbdcal/io/ros2_cdr.h"

namespace rgbdcal::internal {
namespace {
using ::testing::HasSubstr;
using testing::SameBits;

std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const MessageFormatError& e) {
    return e.what();
  }
  return "(no error)";
}

// --- Helpers -------------------------------------------------------------------------------------

// RVL bytes from a list of nibbles, packed as the header describes: eight nibbles to a 32-bit word
// from its most significant end, each word little-endian, the last padded with zero nibbles.
std::vector<uint8_t> PackNibbles(const std::vector<uint8_t>& nibbles) {
  std::vector<uint8_t> bytes;
  for (size_t i = 0; i < nibbles.size(); i += 8) {
    uint32_t word = 0;
    for (size_t k = 0; k < 8; ++k) {
      const uint32_t nibble = i + k < nibbles.size() ? nibbles[i + k] : 0;
      EXPECT_LT(nibble, 16u);
      word = word << 4 | nibble;
    }
    for (int b = 0; b < 4; ++b) bytes.push_back(static_cast<uint8_t>(word >> (8 * b)));
  }
  return bytes;
}

constexpr uint16_t kGuard = 0xBEEF;
constexpr size_t kGuardValues = 16;

// Decodes `count` values into a buffer with guard values after them, into which nothing may be
// written. `bytes` is copied into a buffer of its own size, so that the sanitizers see any read
// past it.
std::vector<uint16_t> DecodeGuarded(const std::vector<uint8_t>& bytes, size_t count) {
  const std::vector<uint8_t> exact(bytes);
  std::vector<uint16_t> out(count + kGuardValues, kGuard);
  DecodeRvl(exact.data(), exact.size(), out.data(), count);
  for (size_t i = count; i < out.size(); ++i) {
    EXPECT_EQ(out[i], kGuard) << "DecodeRvl wrote past its " << count << " values";
  }
  out.resize(count);
  return out;
}

void ExpectRvlRoundTrip(const std::vector<uint16_t>& values, const std::string& what) {
  const std::vector<uint8_t> bytes = EncodeRvl(values.data(), values.size());
  EXPECT_EQ(bytes.size() % 4, 0u) << what << ": RVL is whole 32-bit words";
  const std::vector<uint16_t> decoded = DecodeGuarded(bytes, values.size());
  ASSERT_EQ(decoded.size(), values.size()) << what;
  size_t first_difference = values.size();
  for (size_t i = 0; i < values.size(); ++i) {
    if (decoded[i] != values[i]) {
      first_difference = i;
      break;
    }
  }
  EXPECT_EQ(first_difference, values.size())
      << what << ": first differing value at " << first_difference << " of " << values.size();
}

// Runs of zeros of random lengths (0..30, now and then up to 300) between runs of non-zero
// depths (0..40 values) that either walk smoothly or jump anywhere in 1..65535.
std::vector<uint16_t> RandomDepthWithZeroRuns(size_t count, std::mt19937& rng) {
  std::vector<uint16_t> values;
  values.reserve(count);
  std::uniform_int_distribution<int> any(1, 65535);
  int walk = 1000;
  while (values.size() < count) {
    const size_t zeros = rng() % 10 == 0 ? rng() % 301 : rng() % 31;
    for (size_t i = 0; i < zeros && values.size() < count; ++i) values.push_back(0);
    const size_t nonzeros = rng() % 41;
    const bool jumps = rng() % 3 == 0;
    for (size_t i = 0; i < nonzeros && values.size() < count; ++i) {
      if (jumps) {
        values.push_back(static_cast<uint16_t>(any(rng)));
      } else {
        walk = std::clamp(walk + static_cast<int>(rng() % 21) - 10, 1, 65535);
        values.push_back(static_cast<uint16_t>(walk));
      }
    }
  }
  return values;
}

// A D415-like depth picture: a slanted plane in millimetres with noise, holes (rectangles of
// zeros) and scattered invalid pixels.
cv::Mat SyntheticDepth(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  cv::Mat depth(height, width, CV_16UC1);
  std::normal_distribution<double> noise(0, 2);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double z = 700 + 0.4 * x + 0.25 * y + 30 * std::sin(x / 37.0) + noise(rng);
      depth.at<uint16_t>(y, x) = rng() % 20 == 0 ? 0 : static_cast<uint16_t>(std::lround(z));
    }
  }
  for (int hole = 0; hole < 6; ++hole) {
    const int x = static_cast<int>(rng() % static_cast<unsigned>(width));
    const int y = static_cast<int>(rng() % static_cast<unsigned>(height));
    const cv::Rect rect =
        cv::Rect(x, y, 1 + width / 8, 1 + height / 10) & cv::Rect(0, 0, width, height);
    depth(rect).setTo(0);
  }
  return depth;
}

// A smooth rgb8 picture (sums of sines per channel), as JPEG compresses well.
cv::Mat SmoothColor(int width, int height) {
  cv::Mat rgb(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double r = 128 + 90 * std::sin(x / 23.0) * std::cos(y / 31.0);
      const double g = 128 + 80 * std::sin((x + y) / 41.0);
      const double b = 100 + 60 * std::cos(x / 17.0 - y / 29.0);
      rgb.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uint8_t>(r), cv::saturate_cast<uint8_t>(g),
                    cv::saturate_cast<uint8_t>(b));
    }
  }
  return rgb;
}

RsImage ImageOf(const std::string& encoding, const cv::Mat& pixels) {
  RsImage image;
  image.seq = 4711;
  image.stamp_sec = 1700000123;
  image.stamp_nsec = 987654321;
  image.frame_id = "camera_color_optical_frame";
  image.encoding = encoding;
  image.width = static_cast<uint32_t>(pixels.cols);
  image.height = static_cast<uint32_t>(pixels.rows);
  image.step = static_cast<uint32_t>(pixels.cols * pixels.elemSize());
  image.pixels = pixels;
  return image;
}

cv::Mat RgbToBgr(const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const cv::Mat differ = a.reshape(1) != b.reshape(1);
  return cv::countNonZero(differ) == 0;
}

// Mean absolute difference per channel value.
double MeanAbsoluteError(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

// The fields an uncompressed sensor_msgs/Image reader checks (CheckImageLayout), consistent with
// the pixels DecompressImage returns.
void ExpectConsistentLayout(const RsImage& image, int expected_type, int bytes_per_pixel) {
  EXPECT_EQ(image.pixels.type(), expected_type);
  EXPECT_EQ(image.pixels.cols, static_cast<int>(image.width));
  EXPECT_EQ(image.pixels.rows, static_cast<int>(image.height));
  EXPECT_EQ(image.step, image.width * static_cast<uint32_t>(bytes_per_pixel));
  EXPECT_TRUE(image.pixels.isContinuous());
  int layout_bytes = 0, layout_type = 0;
  EXPECT_NO_THROW(CheckImageLayout(image, static_cast<uint64_t>(image.step) * image.height,
                                   &layout_bytes, &layout_type))
      << image.encoding;
  EXPECT_EQ(layout_bytes, bytes_per_pixel) << image.encoding;
  EXPECT_EQ(layout_type, expected_type) << image.encoding;
}

void ExpectSameHeader(const RsImage& image, const RsCompressedImage& message) {
  EXPECT_EQ(message.seq, image.seq);
  EXPECT_EQ(message.stamp_sec, image.stamp_sec);
  EXPECT_EQ(message.stamp_nsec, image.stamp_nsec);
  EXPECT_EQ(message.frame_id, image.frame_id);
}

void ExpectSameHeader(const RsCompressedImage& message, const RsImage& image) {
  EXPECT_EQ(image.seq, message.seq);
  EXPECT_EQ(image.stamp_sec, message.stamp_sec);
  EXPECT_EQ(image.stamp_nsec, message.stamp_nsec);
  EXPECT_EQ(image.frame_id, message.frame_id);
}

uint32_t Crc32(const uint8_t* data, size_t size) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void PutBigEndian32(uint32_t value, uint8_t* at) {
  for (int i = 0; i < 4; ++i) at[i] = static_cast<uint8_t>(value >> (24 - 8 * i));
}

std::vector<uint8_t> Encode(const std::string& extension, const cv::Mat& pixels,
                            const std::vector<int>& params = {}) {
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(extension, pixels, bytes, params)) << extension;
  return bytes;
}

// --- RVL -----------------------------------------------------------------------------------------

TEST(Rvl, RoundTripsRandomDepthWithZeroRunsOfRandomLengths) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    const size_t count = 1 + rng() % 5000;
    ExpectRvlRoundTrip(RandomDepthWithZeroRuns(count, rng), "seed " + std::to_string(seed));
  }
}

TEST(Rvl, RoundTripsEdgeCases) {
  ExpectRvlRoundTrip(std::vector<uint16_t>(1000, 0), "all zeros");
  ExpectRvlRoundTrip(std::vector<uint16_t>(1, 0), "one zero");
  ExpectRvlRoundTrip({1}, "one pixel 1");
  ExpectRvlRoundTrip({65535}, "one pixel 65535");
  std::vector<uint16_t> no_zeros(3001);
  for (size_t i = 0; i < no_zeros.size(); ++i)
    no_zeros[i] = static_cast<uint16_t>(1 + i * 21 % 65535);
  ExpectRvlRoundTrip(no_zeros, "no zeros");

  // Nothing at all: no bytes, and no bytes needed to decode nothing.
  EXPECT_TRUE(EncodeRvl(nullptr, 0).empty());
  uint16_t untouched = kGuard;
  EXPECT_NO_THROW(DecodeRvl(nullptr, 0, &untouched, 0));
  EXPECT_EQ(untouched, kGuard);
}

TEST(Rvl, RoundTripsExtremeDeltas) {
  // The largest steps either way, 1 <-> 65535 (zigzag codes 131067 and 131068: six nibbles).
  std::vector<uint16_t> alternating;
  for (int i = 0; i < 501; ++i) alternating.push_back(i % 2 == 0 ? 1 : 65535);
  ExpectRvlRoundTrip(alternating, "1, 65535, 1, ...");
  std::vector<uint16_t> from_top;
  for (int i = 0; i < 500; ++i) from_top.push_back(i % 2 == 0 ? 65535 : 1);
  ExpectRvlRoundTrip(from_top, "65535, 1, 65535, ...");
  // With zeros in between: the difference is to the previous non-zero, not the previous value.
  ExpectRvlRoundTrip({65535, 0, 0, 1, 0, 65535, 0, 1, 1, 65535, 0}, "extremes across zeros");
}

TEST(Rvl, RoundTripsA1280x720DepthImage) {
  const cv::Mat depth = SyntheticDepth(1280, 720, 3);
  ASSERT_TRUE(depth.isContinuous());
  const uint16_t* begin = depth.ptr<uint16_t>();
  ExpectRvlRoundTrip(std::vector<uint16_t>(begin, begin + depth.total()), "1280x720");
}

TEST(Rvl, MatchesStreamsBuiltByHand) {
  {
    // {0, 0, 5, 6}: zeros 2, non-zeros 2, zigzag(5) = 10 = 0b001'010 as the groups 010 (more
    // follow: 0xA) and 001 (0x1), zigzag(6 - 5) = 2; then three padding nibbles.
    const std::vector<uint16_t> values = {0, 0, 5, 6};
    const std::vector<uint8_t> expected = {0x00, 0x20, 0xA1, 0x22};  // the word 0x22A12000
    EXPECT_EQ(PackNibbles({0x2, 0x2, 0xA, 0x1, 0x2}), expected);
    EXPECT_EQ(EncodeRvl(values.data(), values.size()), expected);
    EXPECT_EQ(DecodeGuarded(expected, values.size()), values);
  }
  {
    // All zeros: the zero run, then an empty run of non-zeros.
    const std::vector<uint16_t> values = {0, 0, 0, 0};
    const std::vector<uint8_t> expected = {0x00, 0x00, 0x00, 0x40};
    EXPECT_EQ(EncodeRvl(values.data(), values.size()), expected);
    EXPECT_EQ(DecodeGuarded(expected, values.size()), values);
  }
  {
    // Three words: {7, 0, 0, 0, 65535, 1}.
    //   zeros 0 -> 0; non-zeros 1 -> 1; zigzag(7) = 14 -> E 1;
    //   zeros 3 -> 3; non-zeros 2 -> 2;
    //   zigzag(65528) = 131056 = 0x1FFF0 -> 8 E F F F 3;
    //   zigzag(-65534) = 131067 = 0x1FFFB -> B F F F F 3.
    const std::vector<uint16_t> values = {7, 0, 0, 0, 65535, 1};
    const std::vector<uint8_t> nibbles = {0x0, 0x1, 0xE, 0x1, 0x3, 0x2, 0x8, 0xE, 0xF,
                                          0xF, 0xF, 0x3, 0xB, 0xF, 0xF, 0xF, 0xF, 0x3};
    // Words 0x01E1328E, 0xFFF3BFFF, 0xF3000000, each little-endian.
    const std::vector<uint8_t> expected = {0x8E, 0x32, 0xE1, 0x01, 0xFF, 0xBF,
                                           0xF3, 0xFF, 0x00, 0x00, 0x00, 0xF3};
    EXPECT_EQ(PackNibbles(nibbles), expected);
    EXPECT_EQ(EncodeRvl(values.data(), values.size()), expected);
    EXPECT_EQ(DecodeGuarded(expected, values.size()), values);
  }
}

TEST(Rvl, EveryPrefixIsAnErrorOrTheRightValues) {
  std::mt19937 rng(99);
  const std::vector<uint16_t> values = RandomDepthWithZeroRuns(3000, rng);
  const std::vector<uint8_t> bytes = EncodeRvl(values.data(), values.size());
  ASSERT_GT(bytes.size(), 64u);
  int errors = 0;
  for (size_t size = 0; size < bytes.size(); ++size) {
    const std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + size);
    try {
      const std::vector<uint16_t> decoded = DecodeGuarded(prefix, values.size());
      // Only possible when what was cut is padding: then the values are all there.
      EXPECT_EQ(decoded, values) << "prefix of " << size << " of " << bytes.size() << " bytes";
    } catch (const MessageFormatError& e) {
      EXPECT_THAT(e.what(), HasSubstr("RVL: the stream ends")) << "prefix of " << size;
      ++errors;
    }
  }
  // The encoder writes no whole word of padding, so every proper prefix lacks a needed nibble.
  EXPECT_EQ(errors, static_cast<int>(bytes.size()));

  // The same for a stream that ends in a zero run (its last code the empty non-zero run).
  std::vector<uint16_t> trailing_zeros = values;
  trailing_zeros.insert(trailing_zeros.end(), 77, 0);
  const std::vector<uint8_t> bytes2 = EncodeRvl(trailing_zeros.data(), trailing_zeros.size());
  for (size_t size = 0; size < bytes2.size(); ++size) {
    const std::vector<uint8_t> prefix(bytes2.begin(), bytes2.begin() + size);
    EXPECT_THAT(ErrorOf([&] { DecodeGuarded(prefix, trailing_zeros.size()); }),
                HasSubstr("RVL: the stream ends"))
        << "prefix of " << size << " of " << bytes2.size();
  }
}

TEST(Rvl, CorruptStreamsAreErrors) {
  const auto error = [](const std::vector<uint8_t>& nibbles, size_t count) {
    return ErrorOf([&] { DecodeGuarded(PackNibbles(nibbles), count); });
  };
  // A zero run longer than the image.
  EXPECT_THAT(error({0x5, 0x0}, 4), HasSubstr("RVL: a run of 5 zeros where 4 pixels are left"));
  // 2 zeros, then 3 non-zeros where 2 pixels are left.
  EXPECT_THAT(error({0x2, 0x3, 0x2, 0x2, 0x2}, 4),
              HasSubstr("RVL: a run of 3 values where 2 pixels are left"));
  // A second zero run past the end, after a valid first pair of runs.
  EXPECT_THAT(error({0x1, 0x1, 0x2, 0x3, 0x0}, 4),
              HasSubstr("RVL: a run of 3 zeros where 2 pixels are left"));
  // Values that leave 1..65535: zigzag 1 = -1 from 0; 5 then -5 = 0; 65535 then +1.
  EXPECT_THAT(error({0x0, 0x1, 0x1}, 1), HasSubstr("RVL: a value of -1 in a run of non-zero"));
  EXPECT_THAT(error({0x0, 0x2, 0xA, 0x1, 0x9, 0x1}, 2), HasSubstr("RVL: a value of 0 "));
  // zigzag(65535) = 131070 = 0x1FFFE -> E F F F F 3; zigzag(+1) = 2.
  EXPECT_THAT(error({0x0, 0x2, 0xE, 0xF, 0xF, 0xF, 0xF, 0x3, 0x2}, 2),
              HasSubstr("RVL: a value of 65536 "));
  // A huge difference (33 bits).
  EXPECT_THAT(error({0x0, 0x1, 0xE, 0xF, 0xF, 0xF, 0xF, 0xF, 0xF, 0xF, 0xF, 0xF, 0x7}, 1),
              HasSubstr("RVL: a value of 4294967295 "));
  // Twelve nibbles of one code.
  EXPECT_THAT(error(std::vector<uint8_t>(12, 0x8), 4),
              HasSubstr("RVL: a code longer than 11 nibbles"));
  EXPECT_THAT(error(std::vector<uint8_t>(40, 0xF), 1000000),
              HasSubstr("RVL: a code longer than 11 nibbles"));
  // No bytes for a non-empty image; three bytes are less than a word.
  EXPECT_THAT(ErrorOf([] {
                uint16_t out[1];
                DecodeRvl(nullptr, 0, out, 1);
              }),
              HasSubstr("RVL: the stream ends (0 bytes) before the image does"));
  EXPECT_THAT(ErrorOf([] {
                DecodeGuarded({0x00, 0x00, 0x40}, 4);
              }),
              HasSubstr("RVL: the stream ends (3 bytes)"));
  // Runs of nothing, over and over, run out of stream rather than loop.
  EXPECT_THAT(error(std::vector<uint8_t>(64, 0x0), 10), HasSubstr("RVL: the stream ends"));
}

TEST(Rvl, ReadsCodesOfUpToElevenNibbles) {
  // Zero run 4 written with 11 nibbles (4 with a continuation, 9 empty groups that continue,
  // a last empty group): the longest code, read; then 1 non-zero of zigzag 2 = +1.
  std::vector<uint8_t> nibbles = {0xC};
  nibbles.insert(nibbles.end(), 9, 0x8);
  nibbles.push_back(0x0);
  ASSERT_EQ(nibbles.size(), 11u);
  nibbles.push_back(0x1);
  nibbles.push_back(0x2);
  EXPECT_EQ(DecodeGuarded(PackNibbles(nibbles), 5), (std::vector<uint16_t>{0, 0, 0, 0, 1}));
  // One more continuation: twelve nibbles.
  nibbles.insert(nibbles.begin() + 1, 0x8);
  EXPECT_THAT(ErrorOf([&] { DecodeGuarded(PackNibbles(nibbles), 5); }),
              HasSubstr("RVL: a code longer than 11 nibbles"));
}

// --- Format strings ------------------------------------------------------------------------------

TEST(CompressedFormat, ParsesTheCompressedPluginsFormats) {
  CompressedFormat f = ParseCompressedFormat("rgb8; jpeg compressed bgr8");
  EXPECT_EQ(f.codec, ImageCodec::kJpeg);
  EXPECT_EQ(f.encoding, "rgb8");
  EXPECT_TRUE(f.decoded_bgr);
  EXPECT_FALSE(f.depth_transport);
  EXPECT_FALSE(f.lossless());

  f = ParseCompressedFormat("bgr8; png compressed rgb8");
  EXPECT_EQ(f.codec, ImageCodec::kPng);
  EXPECT_EQ(f.encoding, "bgr8");
  EXPECT_FALSE(f.decoded_bgr);
  EXPECT_FALSE(f.depth_transport);
  EXPECT_TRUE(f.lossless());

  for (const auto& [format, codec] :
       {std::pair{"jpeg", ImageCodec::kJpeg}, std::pair{"png", ImageCodec::kPng}}) {
    f = ParseCompressedFormat(format);
    EXPECT_EQ(f.codec, codec) << format;
    EXPECT_EQ(f.encoding, "bgr8") << format;
    EXPECT_TRUE(f.decoded_bgr) << format;
    EXPECT_FALSE(f.depth_transport) << format;
  }
}

TEST(CompressedFormat, ParsesTheCompressedDepthFormats) {
  for (const auto& [format, codec, encoding] :
       {std::tuple{"16UC1; compressedDepth", ImageCodec::kPng, "16UC1"},
        std::tuple{"16UC1; compressedDepth png", ImageCodec::kPng, "16UC1"},
        std::tuple{"16UC1; compressedDepth rvl", ImageCodec::kRvl, "16UC1"},
        std::tuple{"mono16; compressedDepth rvl", ImageCodec::kRvl, "mono16"},
        std::tuple{"mono16; compressedDepth png", ImageCodec::kPng, "mono16"}}) {
    const CompressedFormat f = ParseCompressedFormat(format);
    EXPECT_EQ(f.codec, codec) << format;
    EXPECT_EQ(f.encoding, encoding) << format;
    EXPECT_TRUE(f.depth_transport) << format;
    EXPECT_TRUE(f.lossless()) << format;
  }
}

TEST(CompressedFormat, RefusesWhatItDoesNotRead) {
  const auto error = [](const std::string& format) {
    return ErrorOf([&] { ParseCompressedFormat(format); });
  };
  EXPECT_THAT(error("theora"), HasSubstr("format 'theora' is not read (jpeg and png are)"));
  EXPECT_THAT(error(""), HasSubstr("format '' is not read"));
  EXPECT_THAT(error("rvl"), HasSubstr("format 'rvl' is not read"));
  EXPECT_THAT(error("rgb8; qoi compressed bgr8"),
              HasSubstr("compressed images in 'qoi' are not read (jpeg and png are)"));
  EXPECT_THAT(error("rgb8; rvl compressed bgr8"), HasSubstr("'rvl' are not read"));
  EXPECT_THAT(error("32FC1; compressedDepth png"),
              HasSubstr("32FC1 depth, which compressedDepth quantises as inverse depth"));
  EXPECT_THAT(error("32FC1; compressedDepth"), HasSubstr("32FC1 depth"));
  EXPECT_THAT(error("16UC1; compressedDepth jpeg"),
              HasSubstr("compressedDepth in 'jpeg' is not read (png and rvl are)"));
  EXPECT_THAT(error("16UC1; compressedDepth qoi"), HasSubstr("compressedDepth in 'qoi'"));
  EXPECT_THAT(error("rgb8; compressedDepth png"),
              HasSubstr("compressedDepth of 'rgb8' is not read (16UC1 and mono16 are)"));
}

// Corrupt format strings that name compressedDepth in the wrong place are format errors too (the
// header: "Throws MessageFormatError naming what is not read"), not other exceptions.
TEST(CompressedFormat, MisplacedCompressedDepthIsAFormatError) {
  for (const std::string format : {"compressedDepth", "compressedDepth; png",
                                   "16UC1 compressedDepth", "16UC1; rvl compressedDepth"}) {
    EXPECT_THROW(ParseCompressedFormat(format), MessageFormatError) << "'" << format << "'";
  }
  // And so through DecompressImage, whose callers catch MessageFormatError.
  RsCompressedImage message;
  message.format = "compressedDepth";
  message.data.assign(100, 0);
  EXPECT_THROW(DecompressImage(message), MessageFormatError);
}

TEST(CompressedFormat, DescribesCodecLossinessAndEncoding) {
  EXPECT_STREQ(ImageCodecName(ImageCodec::kJpeg), "jpeg");
  EXPECT_STREQ(ImageCodecName(ImageCodec::kPng), "png");
  EXPECT_STREQ(ImageCodecName(ImageCodec::kRvl), "rvl");
  const std::string jpeg = ParseCompressedFormat("rgb8; jpeg compressed bgr8").Describe();
  EXPECT_THAT(jpeg, ::testing::StartsWith("jpeg (lossy)"));
  EXPECT_THAT(jpeg, ::testing::EndsWith("rgb8"));
  const std::string png = ParseCompressedFormat("16UC1; compressedDepth png").Describe();
  EXPECT_THAT(png, ::testing::StartsWith("png"));
  EXPECT_THAT(png, ::testing::EndsWith("16UC1"));
  EXPECT_THAT(png, ::testing::Not(HasSubstr("lossy")));
}

// --- CompressImage and DecompressImage -----------------------------------------------------------

TEST(CompressImage, DepthAsPngRoundTripsBitExactly) {
  const RsImage image = ImageOf("16UC1", SyntheticDepth(320, 240, 5));
  const RsCompressedImage message = CompressImage(image, ImageCodec::kPng);
  EXPECT_EQ(message.format, "16UC1; compressedDepth png");
  ExpectSameHeader(image, message);
  ASSERT_GT(message.data.size(), 12u);
  EXPECT_EQ(std::vector<uint8_t>(message.data.begin(), message.data.begin() + 12),
            std::vector<uint8_t>(12, 0));
  // After the configuration, a standard 16-bit PNG.
  const std::vector<uint8_t> png(message.data.begin() + 12, message.data.end());
  EXPECT_TRUE(Identical(cv::imdecode(png, cv::IMREAD_UNCHANGED), image.pixels));

  const RsImage decoded = DecompressImage(message);
  ExpectSameHeader(message, decoded);
  EXPECT_EQ(decoded.encoding, "16UC1");
  EXPECT_TRUE(Identical(decoded.pixels, image.pixels));
  ExpectConsistentLayout(decoded, CV_16UC1, 2);
}

TEST(CompressImage, DepthAsRvlRoundTripsBitExactly) {
  const RsImage image = ImageOf("16UC1", SyntheticDepth(320, 240, 6));
  const RsCompressedImage message = CompressImage(image, ImageCodec::kRvl);
  EXPECT_EQ(message.format, "16UC1; compressedDepth rvl");
  ExpectSameHeader(image, message);
  // 12 bytes of configuration, width and height (uint32, little-endian), the RVL stream.
  const uint16_t* values = image.pixels.ptr<uint16_t>();
  const std::vector<uint8_t> rvl = EncodeRvl(values, image.pixels.total());
  std::vector<uint8_t> expected(12, 0);
  expected.insert(expected.end(), {0x40, 0x01, 0x00, 0x00, 0xF0, 0x00, 0x00, 0x00});
  expected.insert(expected.end(), rvl.begin(), rvl.end());
  EXPECT_EQ(message.data, expected);

  const RsImage decoded = DecompressImage(message);
  ExpectSameHeader(message, decoded);
  EXPECT_EQ(decoded.encoding, "16UC1");
  EXPECT_TRUE(Identical(decoded.pixels, image.pixels));
  ExpectConsistentLayout(decoded, CV_16UC1, 2);
}

TEST(CompressImage, DepthViewsWithRowGapsRoundTrip) {
  const cv::Mat whole = SyntheticDepth(100, 80, 7);
  const cv::Mat view = whole(cv::Rect(13, 5, 61, 47));
  ASSERT_FALSE(view.isContinuous());
  for (const ImageCodec codec : {ImageCodec::kPng, ImageCodec::kRvl}) {
    const RsImage decoded = DecompressImage(CompressImage(ImageOf("16UC1", view), codec));
    EXPECT_TRUE(Identical(decoded.pixels, view)) << ImageCodecName(codec);
    EXPECT_EQ(decoded.width, 61u);
    EXPECT_EQ(decoded.height, 47u);
  }
}

TEST(DecompressImage, ReadsMono16AndTheOldDepthFormat) {
  const RsImage image = ImageOf("16UC1", SyntheticDepth(40, 30, 8));
  RsCompressedImage rvl = CompressImage(image, ImageCodec::kRvl);
  rvl.format = "mono16; compressedDepth rvl";
  RsImage decoded = DecompressImage(rvl);
  EXPECT_EQ(decoded.encoding, "mono16");
  EXPECT_TRUE(Identical(decoded.pixels, image.pixels));
  ExpectConsistentLayout(decoded, CV_16UC1, 2);

  RsCompressedImage png = CompressImage(image, ImageCodec::kPng);
  png.format = "16UC1; compressedDepth";  // older plugins: PNG without saying so
  decoded = DecompressImage(png);
  EXPECT_EQ(decoded.encoding, "16UC1");
  EXPECT_TRUE(Identical(decoded.pixels, image.pixels));
}

TEST(CompressImage, ColourAsPngIsExactInTheOrderItsEncodingNames) {
  std::mt19937 rng(9);
  const cv::Mat rgb = testing::RandomPixels(64, 48, CV_8UC3, rng);
  const RsImage image = ImageOf("rgb8", rgb);
  const RsCompressedImage message = CompressImage(image, ImageCodec::kPng);
  EXPECT_EQ(message.format, "rgb8; png compressed bgr8");
  ExpectSameHeader(image, message);
  // A plain PNG of the picture (which OpenCV reads back in B, G, R order).
  EXPECT_TRUE(Identical(cv::imdecode(message.data, cv::IMREAD_UNCHANGED), RgbToBgr(rgb)));

  const RsImage decoded = DecompressImage(message);
  ExpectSameHeader(message, decoded);
  EXPECT_EQ(decoded.encoding, "bgr8");
  EXPECT_TRUE(Identical(decoded.pixels, RgbToBgr(rgb)));
  ExpectConsistentLayout(decoded, CV_8UC3, 3);
}

TEST(DecompressImage, ColourChannelOrderFollowsTheFormat) {
  std::mt19937 rng(10);
  const cv::Mat rgb = testing::RandomPixels(20, 10, CV_8UC3, rng);
  RsCompressedImage message;
  // The compressor given R, G, B (as if it were B, G, R): OpenCV decodes the same order back.
  message.format = "bgr8; png compressed rgb8";
  message.data = Encode(".png", rgb);
  RsImage decoded = DecompressImage(message);
  EXPECT_EQ(decoded.encoding, "rgb8");
  EXPECT_TRUE(Identical(decoded.pixels, rgb));
  ExpectConsistentLayout(decoded, CV_8UC3, 3);

  // Old plugins: the codec alone, the picture in B, G, R.
  const cv::Mat bgr = RgbToBgr(rgb);
  message.format = "png";
  message.data = Encode(".png", bgr);
  decoded = DecompressImage(message);
  EXPECT_EQ(decoded.encoding, "bgr8");
  EXPECT_TRUE(Identical(decoded.pixels, bgr));

  // A one-channel picture under an old format decodes as mono8.
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  message.data = Encode(".png", grey);
  decoded = DecompressImage(message);
  EXPECT_EQ(decoded.encoding, "mono8");
  EXPECT_TRUE(Identical(decoded.pixels, grey));
  ExpectConsistentLayout(decoded, CV_8UC1, 1);

  message.format = "jpeg";
  message.data = Encode(".jpg", grey, {cv::IMWRITE_JPEG_QUALITY, 100});
  decoded = DecompressImage(message);
  EXPECT_EQ(decoded.encoding, "mono8");
  EXPECT_LT(MeanAbsoluteError(decoded.pixels, grey), 1.0);

  // Four channels: bgra8 / rgba8.
  cv::Mat bgra;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  message.format = "bgra8; png compressed bgra8";
  message.data = Encode(".png", bgra);
  decoded = DecompressImage(message);
  EXPECT_EQ(decoded.encoding, "bgra8");
  EXPECT_TRUE(Identical(decoded.pixels, bgra));
  ExpectConsistentLayout(decoded, CV_8UC4, 4);
  message.format = "rgba8; png compressed rgba8";
  decoded = DecompressImage(message);
  EXPECT_EQ(decoded.encoding, "rgba8");
}

// Measured (OpenCV 4.6, libjpeg-turbo 2.1.5) on the 160x120 smooth picture: a mean absolute error
// of 0.62 grey levels per channel value at quality 95, 6.5 at quality 10 (10.5 times as much);
// compared in the wrong channel order, 42.7. Bounds: < 1.0 at 95; at 10 more
// than 4 times the error at 95 and < 12.
TEST(CompressImage, ColourAsJpegIsCloseAndWorseAtLowQuality) {
  const cv::Mat rgb = SmoothColor(160, 120);
  const RsImage image = ImageOf("rgb8", rgb);
  const RsCompressedImage q95 = CompressImage(image, ImageCodec::kJpeg, 95);
  EXPECT_EQ(q95.format, "rgb8; jpeg compressed bgr8");
  ExpectSameHeader(image, q95);
  ASSERT_GE(q95.data.size(), 4u);
  EXPECT_EQ(q95.data[0], 0xFF);
  EXPECT_EQ(q95.data[1], 0xD8);

  const RsImage decoded95 = DecompressImage(q95);
  ExpectSameHeader(q95, decoded95);
  EXPECT_EQ(decoded95.encoding, "bgr8");
  ExpectConsistentLayout(decoded95, CV_8UC3, 3);
  const double error95 = MeanAbsoluteError(decoded95.pixels, RgbToBgr(rgb));
  // In the wrong channel order the error would be tens of grey levels.
  const double swapped95 = MeanAbsoluteError(decoded95.pixels, rgb);

  const RsImage decoded10 = DecompressImage(CompressImage(image, ImageCodec::kJpeg, 10));
  const double error10 = MeanAbsoluteError(decoded10.pixels, RgbToBgr(rgb));
  RecordProperty("mae_q95", std::to_string(error95));
  RecordProperty("mae_q10", std::to_string(error10));
  RecordProperty("mae_q95_swapped", std::to_string(swapped95));
  EXPECT_LT(error95, 1.0);
  EXPECT_GT(swapped95, 10.0);
  EXPECT_GT(error10, 4 * error95);
  EXPECT_LT(error10, 12.0);

  // Some writers pad a JPEG with zeros after its end-of-image marker.
  RsCompressedImage padded = q95;
  padded.data.insert(padded.data.end(), 5, 0);
  EXPECT_TRUE(Identical(DecompressImage(padded).pixels, decoded95.pixels));
}

TEST(CompressImage, RefusesWhatThePluginsDoNotPublish) {
  const RsImage depth = ImageOf("16UC1", SyntheticDepth(8, 6, 1));
  const RsImage colour = ImageOf("rgb8", SmoothColor(8, 6));
  EXPECT_THROW(CompressImage(depth, ImageCodec::kJpeg), std::logic_error);
  EXPECT_THROW(CompressImage(colour, ImageCodec::kRvl), std::logic_error);
  EXPECT_THROW(CompressImage(colour, ImageCodec::kJpeg, 0), std::logic_error);
  EXPECT_THROW(CompressImage(colour, ImageCodec::kJpeg, 101), std::logic_error);
  EXPECT_THROW(CompressImage(ImageOf("bgr8", SmoothColor(8, 6)), ImageCodec::kPng),
               std::logic_error);
  EXPECT_THROW(
      CompressImage(ImageOf("16UC1", cv::Mat(6, 8, CV_8UC1, cv::Scalar(1))), ImageCodec::kPng),
      std::logic_error);
}

// --- CompressedImageSize -------------------------------------------------------------------------

TEST(CompressedImageSize, ReadsPngAndJpegHeaders) {
  for (const auto& [width, height] : {std::pair{1, 1}, std::pair{64, 48}, std::pair{300, 7},
                                      std::pair{1000, 3}, std::pair{3, 1001}}) {
    const cv::Mat colour(height, width, CV_8UC3, cv::Scalar(10, 200, 30));
    const cv::Mat depth(height, width, CV_16UC1, cv::Scalar(1234));
    for (const auto& [bytes, codec] :
         {std::pair{Encode(".png", colour), ImageCodec::kPng},
          std::pair{Encode(".png", depth), ImageCodec::kPng},
          std::pair{Encode(".jpg", colour), ImageCodec::kJpeg},
          std::pair{Encode(".jpg", colour, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}),
                    ImageCodec::kJpeg}}) {
      uint32_t w = 0, h = 0;
      CompressedImageSize(bytes.data(), bytes.size(), codec, &w, &h);
      EXPECT_EQ(w, static_cast<uint32_t>(width)) << ImageCodecName(codec);
      EXPECT_EQ(h, static_cast<uint32_t>(height)) << ImageCodecName(codec);
    }
  }
}

// The offset just past a JPEG's frame header (SOF0 or SOF2 as OpenCV writes), found by scanning
// the segments independently of the code under test.
size_t EndOfJpegFrameHeader(const std::vector<uint8_t>& jpeg) {
  size_t pos = 2;
  while (pos + 4 <= jpeg.size()) {
    const uint8_t marker = jpeg[pos + 1];
    const size_t length = static_cast<size_t>(jpeg[pos + 2]) << 8 | jpeg[pos + 3];
    if (marker == 0xC0 || marker == 0xC2) return pos + 2 + length;
    pos += 2 + length;
  }
  ADD_FAILURE() << "no frame header";
  return jpeg.size();
}

TEST(CompressedImageSize, CutHeadersThrow) {
  const cv::Mat colour(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
  const std::vector<uint8_t> png = Encode(".png", colour);
  for (size_t size = 0; size < png.size(); ++size) {
    const std::vector<uint8_t> prefix(png.begin(), png.begin() + size);
    uint32_t w = 0, h = 0;
    if (size < 24) {  // signature 8, IHDR length and type 8, width 4, height 4
      EXPECT_THAT(
          ErrorOf([&] { CompressedImageSize(prefix.data(), size, ImageCodec::kPng, &w, &h); }),
          ::testing::AnyOf(HasSubstr("not a PNG"), HasSubstr("PNG: cut before its header")))
          << size;
    } else {
      CompressedImageSize(prefix.data(), size, ImageCodec::kPng, &w, &h);
      EXPECT_EQ(w, 64u);
      EXPECT_EQ(h, 48u);
    }
  }
  const std::vector<uint8_t> jpeg = Encode(".jpg", colour);
  const size_t frame_end = EndOfJpegFrameHeader(jpeg);
  for (size_t size = 0; size <= frame_end + 2; ++size) {
    const std::vector<uint8_t> prefix(jpeg.begin(), jpeg.begin() + size);
    uint32_t w = 0, h = 0;
    if (size < frame_end) {
      EXPECT_THAT(
          ErrorOf([&] { CompressedImageSize(prefix.data(), size, ImageCodec::kJpeg, &w, &h); }),
          ::testing::AnyOf(HasSubstr("not a JPEG"), HasSubstr("JPEG: cut before")))
          << size;
    } else {
      CompressedImageSize(prefix.data(), size, ImageCodec::kJpeg, &w, &h);
      EXPECT_EQ(w, 64u);
      EXPECT_EQ(h, 48u);
    }
  }
  // Neither: the other codec's bytes, and text.
  uint32_t w = 0, h = 0;
  EXPECT_THAT(
      ErrorOf([&] { CompressedImageSize(jpeg.data(), jpeg.size(), ImageCodec::kPng, &w, &h); }),
      HasSubstr("not a PNG"));
  EXPECT_THAT(
      ErrorOf([&] { CompressedImageSize(png.data(), png.size(), ImageCodec::kJpeg, &w, &h); }),
      HasSubstr("not a JPEG"));
  // Image data before any frame header.
  const std::vector<uint8_t> scan_first = {0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x08, 0, 0, 0, 0, 0, 0};
  EXPECT_THAT(ErrorOf([&] {
                CompressedImageSize(scan_first.data(), scan_first.size(), ImageCodec::kJpeg, &w,
                                    &h);
              }),
              HasSubstr("JPEG: image data before any frame header"));
}

// --- DecompressImage of damaged messages ---------------------------------------------------------

struct Sample {
  std::string name;
  RsCompressedImage message;
  cv::Mat expected;     // the decoded pixels (JPEG: as decoded from the intact message)
  size_t header_bytes;  // bytes before the PNG or JPEG or RVL size (the configuration)
};

std::vector<Sample> SmallSamples() {
  const RsImage depth = ImageOf("16UC1", SyntheticDepth(64, 48, 11));
  const RsImage colour = ImageOf("rgb8", SmoothColor(64, 48));
  std::vector<Sample> samples = {
      {"depth-png", CompressImage(depth, ImageCodec::kPng), depth.pixels, 12},
      {"depth-rvl", CompressImage(depth, ImageCodec::kRvl), depth.pixels, 12},
      {"colour-png", CompressImage(colour, ImageCodec::kPng), RgbToBgr(colour.pixels), 0},
      {"colour-jpeg", CompressImage(colour, ImageCodec::kJpeg), cv::Mat(), 0}};
  samples[3].expected = DecompressImage(samples[3].message).pixels;
  return samples;
}

TEST(DecompressImage, EveryProperPrefixIsRefused) {
  for (const Sample& sample : SmallSamples()) {
    const RsImage whole = DecompressImage(sample.message);
    EXPECT_TRUE(Identical(whole.pixels, sample.expected)) << sample.name;
    EXPECT_EQ(whole.width, 64u);
    EXPECT_EQ(whole.height, 48u);
    size_t accepted = 0;
    for (size_t size = 0; size < sample.message.data.size(); ++size) {
      RsCompressedImage cut = sample.message;
      cut.data.resize(size);
      cut.data.shrink_to_fit();
      try {
        DecompressImage(cut);
        ADD_FAILURE() << sample.name << ": a prefix of " << size << " of "
                      << sample.message.data.size() << " bytes decoded";
        ++accepted;
      } catch (const MessageFormatError&) {
      }
    }
    EXPECT_EQ(accepted, 0u) << sample.name;
  }
}

TEST(DecompressImage, CorruptBytesAreErrorsOrImagesOfTheDeclaredSize) {
  std::mt19937 rng(2024);
  for (const Sample& sample : SmallSamples()) {
    const ImageCodec codec = ParseCompressedFormat(sample.message.format).codec;
    int decoded = 0, refused = 0;
    for (int trial = 0; trial < 300; ++trial) {
      RsCompressedImage message = sample.message;
      std::vector<uint8_t>& data = message.data;
      bool header_only = true;  // only the (ignored) configuration was changed
      for (int flips = 1 + static_cast<int>(rng() % 3); flips > 0; --flips) {
        const size_t at = rng() % data.size();
        data[at] ^= static_cast<uint8_t>(1 + rng() % 255);  // always a change
        header_only = header_only && at < sample.header_bytes;
      }
      // The size the damaged message declares.
      uint32_t width = 0, height = 0;
      bool declared = data.size() >= sample.header_bytes + 8;
      if (declared && codec == ImageCodec::kRvl) {
        std::memcpy(&width, data.data() + 12, 4);
        std::memcpy(&height, data.data() + 16, 4);
      } else if (declared) {
        try {
          CompressedImageSize(data.data() + sample.header_bytes, data.size() - sample.header_bytes,
                              codec, &width, &height);
        } catch (const MessageFormatError&) {
          declared = false;
        }
      }
      try {
        const RsImage image = DecompressImage(message);
        ++decoded;
        ASSERT_TRUE(declared) << sample.name << " trial " << trial;
        EXPECT_EQ(image.width, width) << sample.name << " trial " << trial;
        EXPECT_EQ(image.height, height) << sample.name << " trial " << trial;
        EXPECT_EQ(image.pixels.cols, static_cast<int>(width));
        EXPECT_EQ(image.pixels.rows, static_cast<int>(height));
        EXPECT_EQ(image.step, static_cast<uint32_t>(image.pixels.cols * image.pixels.elemSize()));
        if (codec != ImageCodec::kJpeg) {
          EXPECT_EQ(image.pixels.type(), sample.expected.type()) << sample.name;
        }
        // PNG's CRCs protect every byte: only a change in the configuration may decode, and then
        // to the same picture.
        if (codec == ImageCodec::kPng) {
          EXPECT_TRUE(header_only) << sample.name << " trial " << trial;
          EXPECT_TRUE(Identical(image.pixels, sample.expected))
              << sample.name << " trial " << trial;
        }
      } catch (const MessageFormatError&) {
        ++refused;
        EXPECT_FALSE(header_only) << sample.name << " trial " << trial
                                  << ": the configuration carries nothing";
      }
    }
    // The configuration alone changed, any way: the same picture.
    for (size_t at = 0; at < sample.header_bytes; ++at) {
      RsCompressedImage message = sample.message;
      for (size_t i = 0; i <= at; ++i) message.data[i] = static_cast<uint8_t>(0xFF - i * at);
      const RsImage image = DecompressImage(message);
      EXPECT_TRUE(Identical(image.pixels, sample.expected)) << sample.name << " byte " << at;
    }
    RecordProperty(sample.name + "_decoded", decoded);
    RecordProperty(sample.name + "_refused", refused);
    EXPECT_GT(refused, 0) << sample.name;
  }
}

TEST(DecompressImage, RefusesSizesAboveTheLimitBeforeDecoding) {
  for (const Sample& sample : SmallSamples()) {
    const std::string name = ImageCodecName(ParseCompressedFormat(sample.message.format).codec);
    EXPECT_THAT(ErrorOf([&] { DecompressImage(sample.message, 32, 32); }),
                HasSubstr(name + " image of 64x48 pixels (at most 32x32 is read)"))
        << sample.name;
    EXPECT_THAT(ErrorOf([&] { DecompressImage(sample.message, 63, 4096); }),
                HasSubstr("64x48 pixels"))
        << sample.name;
    EXPECT_THAT(ErrorOf([&] { DecompressImage(sample.message, 4096, 47); }),
                HasSubstr("64x48 pixels"))
        << sample.name;
    EXPECT_EQ(DecompressImage(sample.message, 64, 48).width, 64u) << sample.name;
    // Before decoding: a message cut just after its size is refused for its size, not its cut.
    RsCompressedImage header_only = sample.message;
    const size_t keep =
        sample.header_bytes +
        (sample.name == "colour-jpeg" ? EndOfJpegFrameHeader(sample.message.data) : 24);
    header_only.data.resize(keep);
    EXPECT_THAT(ErrorOf([&] { DecompressImage(header_only, 32, 32); }),
                HasSubstr("image of 64x48 pixels"))
        << sample.name;
  }

  // An RVL header claiming 5000 x 3 pixels and no stream.
  RsCompressedImage rvl;
  rvl.format = "16UC1; compressedDepth rvl";
  rvl.data.assign(12, 0);
  rvl.data.insert(rvl.data.end(), {0x88, 0x13, 0, 0, 3, 0, 0, 0});
  EXPECT_THAT(ErrorOf([&] { DecompressImage(rvl); }),
              HasSubstr("rvl image of 5000x3 pixels (at most 4096x4096 is read)"));
  // And 0 x 3.
  rvl.data[12] = rvl.data[13] = 0;
  EXPECT_THAT(ErrorOf([&] { DecompressImage(rvl); }), HasSubstr("rvl image of 0x3 pixels"));
}

TEST(DecompressImage, RefusesAPngClaiming100000x100000) {
  const RsImage depth = ImageOf("16UC1", SyntheticDepth(64, 48, 12));
  RsCompressedImage message = CompressImage(depth, ImageCodec::kPng);
  uint8_t* ihdr = message.data.data() + 12 + 8;  // length 4, "IHDR", width, height, ..., CRC
  ASSERT_EQ(std::memcmp(ihdr + 4, "IHDR", 4), 0);
  PutBigEndian32(100000, ihdr + 8);
  PutBigEndian32(100000, ihdr + 12);
  PutBigEndian32(Crc32(ihdr + 4, 4 + 13), ihdr + 8 + 13);  // a valid CRC for the patched header
  uint32_t w = 0, h = 0;
  CompressedImageSize(message.data.data() + 12, message.data.size() - 12, ImageCodec::kPng, &w, &h);
  EXPECT_EQ(w, 100000u);
  EXPECT_EQ(h, 100000u);
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }),
              HasSubstr("png image of 100000x100000 pixels (at most 4096x4096 is read)"));
  // Allowed by the caller's limit, the codec still does not decode 10^10 pixels from 4 kB.
  EXPECT_THROW(DecompressImage(message, 100000, 100000), MessageFormatError);
}

TEST(DecompressImage, RefusesJpegDepth) {
  const cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(77));
  RsCompressedImage message;
  message.format = "16UC1; jpeg compressed mono8";
  message.data = Encode(".jpg", grey);
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }),
              HasSubstr("16UC1 compressed as jpeg decodes to a picture of 1 channel(s) of 8 bits, "
                        "not one of 16 bits"));
  // An 8-bit PNG under compressedDepth is refused likewise.
  message.format = "16UC1; compressedDepth png";
  message.data.assign(12, 0);
  const std::vector<uint8_t> png = Encode(".png", grey);
  message.data.insert(message.data.end(), png.begin(), png.end());
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }), HasSubstr("of 8 bits, not one of 16"));
}

TEST(DecompressImage, RefusesMessagesWithoutTheirParts) {
  RsCompressedImage message;
  message.format = "16UC1; compressedDepth png";
  message.data.assign(11, 0);
  EXPECT_THAT(
      ErrorOf([&] { DecompressImage(message); }),
      HasSubstr("compressedDepth data of 11 bytes is shorter than its 12-byte configuration"));
  message.format = "16UC1; compressedDepth rvl";
  message.data.assign(19, 0);
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }),
              HasSubstr("RVL data of 7 bytes, without its size"));
  message.format = "theora";
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }), HasSubstr("'theora' is not read"));
  // A cut JPEG that would otherwise decode to grey.
  message.format = "rgb8; jpeg compressed bgr8";
  message.data = Encode(".jpg", SmoothColor(64, 48));
  message.data.resize(message.data.size() - 100);
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }), HasSubstr("no end-of-image marker"));
  // An RVL image whose stream holds fewer pixels than its header says.
  const std::vector<uint16_t> four = {0, 0, 5, 6};
  const std::vector<uint8_t> rvl = EncodeRvl(four.data(), four.size());
  message.format = "16UC1; compressedDepth rvl";
  message.data.assign(12, 0);
  message.data.insert(message.data.end(), {3, 0, 0, 0, 2, 0, 0, 0});
  message.data.insert(message.data.end(), rvl.begin(), rvl.end());
  EXPECT_THAT(ErrorOf([&] { DecompressImage(message); }), HasSubstr("RVL: the stream ends"));
  message.data[12] = 2;  // 2 x 2: exactly the four values
  const RsImage decoded = DecompressImage(message);
  EXPECT_EQ(decoded.pixels.at<uint16_t>(1, 0), 5);
  EXPECT_EQ(decoded.pixels.at<uint16_t>(1, 1), 6);
  EXPECT_EQ(decoded.pixels.at<uint16_t>(0, 0), 0);
}

// --- ROS 2 (CDR) ---------------------------------------------------------------------------------

RsCompressedImage SampleMessage(size_t frame_chars, size_t format_chars, size_t data_bytes) {
  RsCompressedImage m;
  m.stamp_sec = 1700000000;
  m.stamp_nsec = 123456789;
  m.frame_id = std::string(frame_chars, 'f');
  m.format = std::string(format_chars, 'x');
  for (size_t i = 0; i < data_bytes; ++i) m.data.push_back(static_cast<uint8_t>(i * 7 + 3));
  return m;
}

void ExpectSameMessage(const RsCompressedImage& expected, const RsCompressedImage& actual,
                       bool with_seq) {
  EXPECT_EQ(actual.seq, with_seq ? expected.seq : 0u);
  EXPECT_EQ(actual.stamp_sec, expected.stamp_sec);
  EXPECT_EQ(actual.stamp_nsec, expected.stamp_nsec);
  EXPECT_EQ(actual.frame_id, expected.frame_id);
  EXPECT_EQ(actual.format, expected.format);
  EXPECT_EQ(actual.data, expected.data);
}

TEST(Ros2CompressedImage, RoundTripsWithEveryStringPadding) {
  for (size_t frame_chars = 0; frame_chars <= 4; ++frame_chars) {
    for (size_t format_chars = 0; format_chars <= 4; ++format_chars) {
      for (size_t data_bytes : {0, 1, 5, 1000}) {
        RsCompressedImage m = SampleMessage(frame_chars, format_chars, data_bytes);
        m.seq = 99;  // not in ROS 2's header
        const std::vector<uint8_t> bytes = EncodeRos2CompressedImage(m);
        ExpectSameMessage(m, DecodeRos2CompressedImage(bytes.data(), bytes.size()), false);
      }
    }
  }
  // A real one.
  const RsCompressedImage real =
      CompressImage(ImageOf("16UC1", SyntheticDepth(32, 24, 2)), ImageCodec::kRvl);
  const std::vector<uint8_t> bytes = EncodeRos2CompressedImage(real);
  const RsCompressedImage decoded = DecodeRos2CompressedImage(bytes.data(), bytes.size());
  ExpectSameMessage(real, decoded, false);
  EXPECT_TRUE(Identical(DecompressImage(decoded).pixels, DecompressImage(real).pixels));
}

// Little-endian CDR built byte by byte.
std::vector<uint8_t> HandBuiltCdr(uint32_t data_count) {
  std::vector<uint8_t> b = {0x00, 0x01, 0x00, 0x00};  // encapsulation: CDR little-endian
  const auto u32 = [&b](uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  const auto str = [&b, &u32](const std::string& s) {
    u32(static_cast<uint32_t>(s.size() + 1));
    b.insert(b.end(), s.begin(), s.end());
    b.push_back(0);
  };
  u32(1700000000);                    // body 0: stamp.sec (int32)
  u32(123456789);                     // body 4: stamp.nanosec
  str("cam");                         // body 8..15
  str("rgb8; jpeg compressed bgr8");  // body 16..46: length 27, 26 chars, NUL
  b.push_back(0);                     // body 47: padding to the count at 48
  u32(data_count);                    // body 48..51
  for (uint8_t byte : {0xFF, 0xD8, 0x01, 0x02, 0x03}) b.push_back(byte);
  return b;
}

TEST(Ros2CompressedImage, DecodesAMessageBuiltByHand) {
  const std::vector<uint8_t> bytes = HandBuiltCdr(5);
  ASSERT_EQ(bytes.size(), 4u + 52u + 5u);
  const RsCompressedImage m = DecodeRos2CompressedImage(bytes.data(), bytes.size());
  EXPECT_EQ(m.seq, 0u);
  EXPECT_EQ(m.stamp_sec, 1700000000u);
  EXPECT_EQ(m.stamp_nsec, 123456789u);
  EXPECT_EQ(m.frame_id, "cam");
  EXPECT_EQ(m.format, "rgb8; jpeg compressed bgr8");
  EXPECT_EQ(m.data, (std::vector<uint8_t>{0xFF, 0xD8, 0x01, 0x02, 0x03}));
  // The encoder writes the same bytes.
  EXPECT_EQ(EncodeRos2CompressedImage(m), bytes);
}

TEST(Ros2CompressedImage, EveryPrefixIsAnError) {
  for (const std::vector<uint8_t>& bytes :
       {HandBuiltCdr(5), EncodeRos2CompressedImage(SampleMessage(2, 3, 17))}) {
    for (size_t size = 0; size < bytes.size(); ++size) {
      const std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + size);
      EXPECT_THAT(ErrorOf([&] { DecodeRos2CompressedImage(prefix.data(), prefix.size()); }),
                  HasSubstr("sensor_msgs/msg/CompressedImage (CDR)"))
          << "prefix of " << size << " of " << bytes.size();
    }
  }
}

TEST(Ros2CompressedImage, ADataCountBeyondTheMessageIsAnError) {
  std::vector<uint8_t> bytes = HandBuiltCdr(6);  // 6 declared, 5 there
  EXPECT_THAT(ErrorOf([&] { DecodeRos2CompressedImage(bytes.data(), bytes.size()); }),
              HasSubstr("sequence 'data' declares 6 elements of at least 1 bytes, but only 5 bytes "
                        "are left"));
  bytes = HandBuiltCdr(0xFFFFFFFF);  // refused before 4 GB are allocated
  EXPECT_THAT(ErrorOf([&] { DecodeRos2CompressedImage(bytes.data(), bytes.size()); }),
              HasSubstr("sequence 'data' declares 4294967295 elements"));
  // A string longer than the message.
  bytes = HandBuiltCdr(5);
  bytes[4 + 16] = 0xF0;  // the format's length
  EXPECT_THAT(ErrorOf([&] { DecodeRos2CompressedImage(bytes.data(), bytes.size()); }),
              HasSubstr("truncated: 'format' needs 240 bytes"));
}

// --- ROS 1 ---------------------------------------------------------------------------------------

template <typename T>
std::vector<uint8_t> SerializeRos1(const T& message) {
  std::vector<uint8_t> bytes(ros::serialization::serializationLength(message));
  ros::serialization::OStream out(bytes.data(), static_cast<uint32_t>(bytes.size()));
  ros::serialization::serialize(out, message);
  EXPECT_EQ(out.getLength(), 0u);
  return bytes;
}

template <typename T>
T DeserializeRos1(std::vector<uint8_t> bytes) {
  T message;
  // Never a null buffer (an empty vector's): ROS's stream offsets its pointer before it checks
  // the length, undefined on null; a bag never hands it one.
  const uint32_t size = static_cast<uint32_t>(bytes.size());
  bytes.push_back(0);
  ros::serialization::IStream in(bytes.data(), size);
  ros::serialization::deserialize(in, message);
  return message;
}

TEST(Ros1CompressedImage, RoundTripsInTheWireLayout) {
  RsCompressedImage m = SampleMessage(3, 5, 6);
  m.seq = 0x01020304;
  const std::vector<uint8_t> bytes = SerializeRos1(m);
  // seq, stamp sec, nsec; strings as uint32 length (no NUL) and chars; data as count and bytes.
  std::vector<uint8_t> expected = {0x04, 0x03, 0x02, 0x01};
  for (uint32_t v : {1700000000u, 123456789u}) {
    for (int i = 0; i < 4; ++i) expected.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  expected.insert(expected.end(), {3, 0, 0, 0, 'f', 'f', 'f', 5, 0, 0, 0, 'x', 'x', 'x', 'x', 'x'});
  expected.insert(expected.end(), {6, 0, 0, 0});
  expected.insert(expected.end(), m.data.begin(), m.data.end());
  EXPECT_EQ(bytes, expected);
  ExpectSameMessage(m, DeserializeRos1<RsCompressedImage>(bytes), true);

  const RsCompressedImage real =
      CompressImage(ImageOf("rgb8", SmoothColor(32, 24)), ImageCodec::kJpeg);
  ExpectSameMessage(real, DeserializeRos1<RsCompressedImage>(SerializeRos1(real)), true);
  const RsCompressedImage empty;
  ExpectSameMessage(empty, DeserializeRos1<RsCompressedImage>(SerializeRos1(empty)), true);
}

TEST(Ros1CompressedImage, ADataLengthBeyondTheMessageIsAFormatError) {
  const RsCompressedImage m = SampleMessage(3, 5, 6);
  std::vector<uint8_t> bytes = SerializeRos1(m);
  const size_t count_at = 12 + 4 + 3 + 4 + 5;
  ASSERT_EQ(bytes[count_at], 6);
  bytes[count_at] = 7;
  EXPECT_THAT(
      ErrorOf([&] { DeserializeRos1<RsCompressedImage>(bytes); }),
      HasSubstr("sensor_msgs/CompressedImage: data of 7 bytes, but the message has 6 left"));
  std::memset(bytes.data() + count_at, 0xFF, 4);
  EXPECT_THAT(ErrorOf([&] { DeserializeRos1<RsCompressedImage>(bytes); }),
              HasSubstr("data of 4294967295 bytes, but the message has 6 left"));
  // Cut anywhere: an error (the ROS library's own for the fields before the data), never a read
  // past the end.
  const std::vector<uint8_t> whole = SerializeRos1(m);
  for (size_t size = 0; size < whole.size(); ++size) {
    const std::vector<uint8_t> prefix(whole.begin(), whole.begin() + size);
    bool thrown = false;
    try {
      DeserializeRos1<RsCompressedImage>(prefix);
    } catch (const MessageFormatError&) {
      thrown = true;
    } catch (const ros::serialization::StreamOverrunException&) {
      thrown = true;
    }
    EXPECT_TRUE(thrown) << "prefix of " << size << " of " << whole.size();
  }
}

TEST(Ros1CompressedImage, IsByteCompatibleWithSensorMsgs) {
  sensor_msgs::CompressedImage standard;
  standard.header.seq = 31;
  standard.header.stamp.sec = 1600000000;
  standard.header.stamp.nsec = 5;
  standard.header.frame_id = "camera_depth_optical_frame";
  standard.format = "16UC1; compressedDepth rvl";
  standard.data = {1, 2, 3, 250, 0, 9};
  const std::vector<uint8_t> standard_bytes = SerializeRos1(standard);

  const RsCompressedImage ours = DeserializeRos1<RsCompressedImage>(standard_bytes);
  EXPECT_EQ(ours.seq, 31u);
  EXPECT_EQ(ours.stamp_sec, 1600000000u);
  EXPECT_EQ(ours.stamp_nsec, 5u);
  EXPECT_EQ(ours.frame_id, standard.header.frame_id);
  EXPECT_EQ(ours.format, standard.format);
  EXPECT_EQ(ours.data, standard.data);
  EXPECT_EQ(SerializeRos1(ours), standard_bytes);
  EXPECT_EQ(ros::serialization::serializationLength(ours), standard_bytes.size());

  const RsCompressedImage real =
      CompressImage(ImageOf("16UC1", SyntheticDepth(16, 12, 4)), ImageCodec::kPng);
  const sensor_msgs::CompressedImage back =
      DeserializeRos1<sensor_msgs::CompressedImage>(SerializeRos1(real));
  EXPECT_EQ(back.header.seq, real.seq);
  EXPECT_EQ(back.header.stamp.sec, real.stamp_sec);
  EXPECT_EQ(back.header.stamp.nsec, real.stamp_nsec);
  EXPECT_EQ(back.header.frame_id, real.frame_id);
  EXPECT_EQ(back.format, real.format);
  EXPECT_EQ(back.data, real.data);

  // The same type to the ROS tools.
  EXPECT_STREQ(ros::message_traits::md5sum<RsCompressedImage>(),
               ros::message_traits::md5sum<sensor_msgs::CompressedImage>());
  EXPECT_STREQ(ros::message_traits::datatype<RsCompressedImage>(), "sensor_msgs/CompressedImage");
}

// --- Topics --------------------------------------------------------------------------------------

TEST(UncompressedTopicOf, DropsTheTransportSuffix) {
  EXPECT_EQ(UncompressedTopicOf("/camera/color/image_raw/compressed"), "/camera/color/image_raw");
  EXPECT_EQ(UncompressedTopicOf("/camera/depth/image_rect_raw/compressedDepth"),
            "/camera/depth/image_rect_raw");
  EXPECT_EQ(UncompressedTopicOf("/camera/color/image_raw"), "/camera/color/image_raw");
  EXPECT_EQ(UncompressedTopicOf("/camera/color/image_raw/theora"),
            "/camera/color/image_raw/theora");
  EXPECT_EQ(UncompressedTopicOf("/camera/compressed_images"), "/camera/compressed_images");
  EXPECT_EQ(UncompressedTopicOf("/camera/image_compressed"), "/camera/image_compressed");
  EXPECT_EQ(UncompressedTopicOf(""), "");
  EXPECT_EQ(UncompressedTopicOf("/compressed"), "");
}

}  // namespace
}  // namespace rgbdcal::internal
