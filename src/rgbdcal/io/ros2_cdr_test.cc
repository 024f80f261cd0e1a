#include "rgbdcal/io/ros2_cdr.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rgbdcal/io/bag_test_util.h"

namespace rgbdcal::internal {
namespace {
using ::testing::HasSubstr;
using testing::SameBits;

// CDR bytes written field by field, with the padding the test spells out itself (no automatic
// alignment), so that the decoder is checked against an independent construction.
class HandBytes {
 public:
  explicit HandBytes(bool big_endian, uint8_t pad_byte = 0xAA)
      : big_endian_(big_endian), pad_byte_(pad_byte) {
    bytes_ = {0x00, static_cast<uint8_t>(big_endian ? 0x00 : 0x01), 0x00, 0x00};
  }
  // Offset in the body (after the encapsulation header), where alignment is counted from.
  size_t body_size() const { return bytes_.size() - 4; }
  HandBytes& Pad(size_t n) {
    bytes_.insert(bytes_.end(), n, pad_byte_);  // any value: padding is never read
    return *this;
  }
  HandBytes& U8(uint8_t value) {
    bytes_.push_back(value);
    return *this;
  }
  HandBytes& U32(uint32_t value) { return Unsigned(value, 4); }
  HandBytes& F64(double value) {
    uint64_t bits;
    std::memcpy(&bits, &value, 8);
    return Unsigned(bits, 8);
  }
  // A string's length, its chars and the NUL (no padding after).
  HandBytes& Str(const std::string& value) {
    U32(static_cast<uint32_t>(value.size() + 1));
    bytes_.insert(bytes_.end(), value.begin(), value.end());
    bytes_.push_back(0);
    return *this;
  }
  HandBytes& Raw(const std::string& chars) {
    bytes_.insert(bytes_.end(), chars.begin(), chars.end());
    return *this;
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  HandBytes& Unsigned(uint64_t value, int size) {
    for (int i = 0; i < size; ++i) {
      const int shift = 8 * (big_endian_ ? size - 1 - i : i);
      bytes_.push_back(static_cast<uint8_t>(value >> shift));
    }
    return *this;
  }

  bool big_endian_;
  uint8_t pad_byte_;
  std::vector<uint8_t> bytes_;
};

std::string ErrorOf(const std::function<void()>& decode) {
  try {
    decode();
  } catch (const MessageFormatError& e) {
    return e.what();
  }
  return "(no error)";
}

template <typename Decode>
std::string DecodeError(Decode decode, const std::vector<uint8_t>& bytes) {
  return ErrorOf([&] { decode(bytes.data(), bytes.size()); });
}

std::string ImageError(const std::vector<uint8_t>& bytes) {
  return ErrorOf([&] { DecodeRos2Image(bytes.data(), bytes.size()); });
}

sensor_msgs::CameraInfo SampleCameraInfo(const std::string& frame_id, const std::string& model,
                                         int d_count) {
  sensor_msgs::CameraInfo info;
  info.header.stamp.sec = 1700000000;
  info.header.stamp.nsec = 123456789;
  info.header.frame_id = frame_id;
  info.height = 480;
  info.width = 640;
  info.distortion_model = model;
  for (int i = 0; i < d_count; ++i) info.D.push_back(0.1 * i - 0.25);
  for (size_t i = 0; i < 9; ++i) info.K[i] = 600.5 + static_cast<double>(i);
  for (size_t i = 0; i < 9; ++i) info.R[i] = i % 4 == 0 ? 1.0 : 1e-3 * static_cast<double>(i);
  for (size_t i = 0; i < 12; ++i) info.P[i] = -3.25 * static_cast<double>(i);
  info.binning_x = 2;
  info.binning_y = 3;
  info.roi.x_offset = 10;
  info.roi.y_offset = 20;
  info.roi.height = 100;
  info.roi.width = 200;
  info.roi.do_rectify = 1;
  return info;
}

void ExpectSameCameraInfo(const sensor_msgs::CameraInfo& expected,
                          const sensor_msgs::CameraInfo& actual) {
  EXPECT_EQ(actual.header.seq, 0u);
  EXPECT_EQ(actual.header.stamp.sec, expected.header.stamp.sec);
  EXPECT_EQ(actual.header.stamp.nsec, expected.header.stamp.nsec);
  EXPECT_EQ(actual.header.frame_id, expected.header.frame_id);
  EXPECT_EQ(actual.height, expected.height);
  EXPECT_EQ(actual.width, expected.width);
  EXPECT_EQ(actual.distortion_model, expected.distortion_model);
  EXPECT_EQ(actual.D, expected.D);  // bit-exact: doubles are copied, not computed
  EXPECT_EQ(actual.K, expected.K);
  EXPECT_EQ(actual.R, expected.R);
  EXPECT_EQ(actual.P, expected.P);
  EXPECT_EQ(actual.binning_x, expected.binning_x);
  EXPECT_EQ(actual.binning_y, expected.binning_y);
  EXPECT_EQ(actual.roi.x_offset, expected.roi.x_offset);
  EXPECT_EQ(actual.roi.y_offset, expected.roi.y_offset);
  EXPECT_EQ(actual.roi.height, expected.roi.height);
  EXPECT_EQ(actual.roi.width, expected.roi.width);
  EXPECT_EQ(actual.roi.do_rectify, expected.roi.do_rectify);
}

geometry_msgs::TransformStamped SampleTransform(const std::string& parent, const std::string& child,
                                                double seed) {
  geometry_msgs::TransformStamped t;
  t.header.stamp.sec = 42;
  t.header.stamp.nsec = 7;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = seed;
  t.transform.translation.y = -2 * seed;
  t.transform.translation.z = 0.125;
  t.transform.rotation.x = 0.5;
  t.transform.rotation.y = -0.5;
  t.transform.rotation.z = 0.5 * seed;
  t.transform.rotation.w = 0.5;
  return t;
}

void ExpectSameTransform(const geometry_msgs::TransformStamped& expected,
                         const geometry_msgs::TransformStamped& actual) {
  EXPECT_EQ(actual.header.stamp.sec, expected.header.stamp.sec);
  EXPECT_EQ(actual.header.stamp.nsec, expected.header.stamp.nsec);
  EXPECT_EQ(actual.header.frame_id, expected.header.frame_id);
  EXPECT_EQ(actual.child_frame_id, expected.child_frame_id);
  EXPECT_EQ(actual.transform.translation.x, expected.transform.translation.x);
  EXPECT_EQ(actual.transform.translation.y, expected.transform.translation.y);
  EXPECT_EQ(actual.transform.translation.z, expected.transform.translation.z);
  EXPECT_EQ(actual.transform.rotation.x, expected.transform.rotation.x);
  EXPECT_EQ(actual.transform.rotation.y, expected.transform.rotation.y);
  EXPECT_EQ(actual.transform.rotation.z, expected.transform.rotation.z);
  EXPECT_EQ(actual.transform.rotation.w, expected.transform.rotation.w);
}

RsImage SampleImage(const std::string& encoding, int width, int height, unsigned seed) {
  int bytes_per_pixel = 0, cv_type = 0;
  EXPECT_TRUE(EncodingLayout(encoding, &bytes_per_pixel, &cv_type)) << encoding;
  std::mt19937 rng(seed);
  RsImage image;
  image.stamp_sec = 1700000001;
  image.stamp_nsec = 999999999;
  image.frame_id = "camera_optical";
  image.width = static_cast<uint32_t>(width);
  image.height = static_cast<uint32_t>(height);
  image.encoding = encoding;
  image.step = static_cast<uint32_t>(width * bytes_per_pixel);
  if (width > 0 && height > 0) image.pixels = testing::RandomPixels(width, height, cv_type, rng);
  return image;
}

// An Image built by hand, little-endian: fields as given, `data_bytes` bytes of data.
std::vector<uint8_t> HandImage(const std::string& encoding, uint32_t width, uint32_t height,
                               uint32_t step, uint8_t is_bigendian, uint32_t data_bytes) {
  HandBytes b(false);
  b.U32(5).U32(6).Str("cam");              // stamp; frame_id: body 8..15
  b.U32(height).U32(width).Str(encoding);  // body 16..23, then the encoding
  b.U8(is_bigendian);                      // 1 byte: no alignment before it
  b.Pad((4 - b.body_size() % 4) % 4).U32(step).U32(data_bytes);
  for (uint32_t i = 0; i < data_bytes; ++i) b.U8(static_cast<uint8_t>(i));
  return b.bytes();
}

// --- Round trips ---------------------------------------------------------------------------------

class Ros2ImageRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(Ros2ImageRoundTrip, DecodesWhatItEncoded) {
  for (const auto& [width, height] : {std::pair{7, 5}, std::pair{16, 9}, std::pair{1, 1}}) {
    const RsImage image = SampleImage(GetParam(), width, height, 11u * width + height);
    const std::vector<uint8_t> bytes = EncodeRos2Image(image);
    const RsImage decoded = DecodeRos2Image(bytes.data(), bytes.size());
    EXPECT_EQ(decoded.seq, 0u);
    EXPECT_EQ(decoded.stamp_sec, image.stamp_sec);
    EXPECT_EQ(decoded.stamp_nsec, image.stamp_nsec);
    EXPECT_EQ(decoded.frame_id, image.frame_id);
    EXPECT_EQ(decoded.width, image.width);
    EXPECT_EQ(decoded.height, image.height);
    EXPECT_EQ(decoded.encoding, image.encoding);
    EXPECT_EQ(decoded.step, image.step);
    EXPECT_EQ(decoded.is_bigendian, 0);
    EXPECT_FALSE(decoded.has_depth_units);
    EXPECT_TRUE(SameBits(decoded.pixels, image.pixels)) << GetParam();

    const RsImage header = DecodeRos2Image(bytes.data(), bytes.size(), /*header_only=*/true);
    EXPECT_EQ(header.frame_id, image.frame_id);
    EXPECT_EQ(header.width, image.width);
    EXPECT_EQ(header.height, image.height);
    EXPECT_EQ(header.encoding, image.encoding);
    EXPECT_EQ(header.stamp_sec, image.stamp_sec);
    EXPECT_EQ(header.stamp_nsec, image.stamp_nsec);
    EXPECT_TRUE(header.pixels.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, Ros2ImageRoundTrip,
                         ::testing::Values("16UC1", "mono16", "rgb8", "bgr8", "rgba8", "bgra8",
                                           "mono8", "8UC1", "yuv422", "YUYV", "yuv422_yuy2"));

TEST(Ros2Image, EncodesPackedRowsLittleEndian) {
  const RsImage image = SampleImage("mono16", 3, 2, 1);
  const std::vector<uint8_t> bytes = EncodeRos2Image(image);
  ASSERT_GE(bytes.size(), 4u);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);
  // The pixel data ends the message: 3 * 2 pixels of 2 bytes, as the Mat holds them.
  ASSERT_GE(bytes.size(), 12u);
  EXPECT_EQ(std::memcmp(bytes.data() + bytes.size() - 12, image.pixels.data, 12), 0);
}

TEST(Ros2Image, ReadsRowsWithPaddingBeyondThePixels) {
  // step 8 > width 3 * 2 bytes: the last 2 bytes of each row are dropped.
  const std::vector<uint8_t> bytes = HandImage("mono16", 3, 2, 8, 0, 16);
  const RsImage image = DecodeRos2Image(bytes.data(), bytes.size());
  ASSERT_EQ(image.pixels.rows, 2);
  ASSERT_EQ(image.pixels.cols, 3);
  EXPECT_EQ(std::memcmp(image.pixels.ptr(0), "\x00\x01\x02\x03\x04\x05", 6), 0);
  EXPECT_EQ(std::memcmp(image.pixels.ptr(1), "\x08\x09\x0a\x0b\x0c\x0d", 6), 0);
}

TEST(Ros2Image, EmptyImageAndNegativeStamp) {
  RsImage image = SampleImage("rgb8", 0, 0, 1);
  std::vector<uint8_t> bytes = EncodeRos2Image(image);
  RsImage decoded = DecodeRos2Image(bytes.data(), bytes.size());
  EXPECT_TRUE(decoded.pixels.empty());
  EXPECT_EQ(decoded.encoding, "rgb8");

  image.stamp_sec = static_cast<uint32_t>(-5);  // int32 -5 on the wire
  bytes = EncodeRos2Image(image);
  decoded = DecodeRos2Image(bytes.data(), bytes.size());
  EXPECT_EQ(decoded.stamp_sec, 0u);
  EXPECT_EQ(decoded.stamp_nsec, image.stamp_nsec);
}

TEST(Ros2CameraInfo, RoundTripsWithEveryStringPadding) {
  // frame_id and distortion_model lengths 0..8 shift d and k across every alignment.
  for (size_t frame_chars = 0; frame_chars <= 8; ++frame_chars) {
    for (size_t model_chars = 0; model_chars <= 8; ++model_chars) {
      for (int d_count : {0, 5, 8}) {
        const sensor_msgs::CameraInfo info =
            SampleCameraInfo(std::string(frame_chars, 'f'), std::string(model_chars, 'm'), d_count);
        const std::vector<uint8_t> bytes = EncodeRos2CameraInfo(info);
        ExpectSameCameraInfo(info, DecodeRos2CameraInfo(bytes.data(), bytes.size()));
      }
    }
  }
}

TEST(Ros2CameraInfo, DecodesHandBuiltBigEndian) {
  const sensor_msgs::CameraInfo expected = SampleCameraInfo("cam", "plumb_bob", 5);
  HandBytes b(/*big_endian=*/true);
  b.U32(1700000000).U32(123456789).Str("cam");  // body 0..15
  b.U32(480).U32(640);                          // body 16..23
  b.Str("plumb_bob");                           // body 24..37
  b.Pad(2).U32(5);                              // d's count at body 40
  b.Pad(4);                                     // doubles at body offsets divisible by 8
  ASSERT_EQ(b.body_size(), 48u);
  for (const double v : expected.D) b.F64(v);
  for (const double v : expected.K) b.F64(v);
  for (const double v : expected.R) b.F64(v);
  for (const double v : expected.P) b.F64(v);
  ASSERT_EQ(b.body_size(), 328u);
  b.U32(2).U32(3).U32(10).U32(20).U32(100).U32(200).U8(1);
  const std::vector<uint8_t>& bytes = b.bytes();
  ExpectSameCameraInfo(expected, DecodeRos2CameraInfo(bytes.data(), bytes.size()));
  // The little-endian encoder lays the fields out at the same offsets.
  EXPECT_EQ(EncodeRos2CameraInfo(expected).size(), bytes.size());
}

TEST(Ros2TfMessage, RoundTripsWithEveryStringPadding) {
  tf2_msgs::TFMessage message;
  for (size_t chars = 0; chars <= 9; ++chars) {
    message.transforms.push_back(SampleTransform(
        std::string(chars, 'p'), std::string(9 - chars, 'c') + "x", static_cast<double>(chars)));
  }
  const std::vector<uint8_t> bytes = EncodeRos2TfMessage(message);
  const tf2_msgs::TFMessage decoded = DecodeRos2TfMessage(bytes.data(), bytes.size());
  ASSERT_EQ(decoded.transforms.size(), message.transforms.size());
  for (size_t i = 0; i < message.transforms.size(); ++i) {
    ExpectSameTransform(message.transforms[i], decoded.transforms[i]);
  }
  const std::vector<uint8_t> empty = EncodeRos2TfMessage({});
  EXPECT_TRUE(DecodeRos2TfMessage(empty.data(), empty.size()).transforms.empty());
}

TEST(Ros2TfMessage, DecodesHandBuiltLittleEndianWithItsPadding) {
  const geometry_msgs::TransformStamped first = SampleTransform("ab", "camera", 1.5);
  const geometry_msgs::TransformStamped second = SampleTransform("map", "x", -4);
  const auto build = [](uint8_t pad_byte) {
    HandBytes b(/*big_endian=*/false, pad_byte);
    b.U32(2);                    // body 0: the count
    b.U32(42).U32(7).Str("ab");  // body 4..18
    b.Pad(1).Str("camera");      // child_frame_id at body 20, chars 24..30
    b.Pad(1);                    // translation at body 32
    EXPECT_EQ(b.body_size(), 32u);
    b.F64(1.5).F64(-3).F64(0.125).F64(0.5).F64(-0.5).F64(0.75).F64(0.5);  // body 32..87
    b.U32(42).U32(7).Str("map");  // body 88..103: no padding after a 4-byte string
    b.Str("x");                   // body 104..109
    b.Pad(2);                     // translation at body 112
    EXPECT_EQ(b.body_size(), 112u);
    b.F64(-4).F64(8).F64(0.125).F64(0.5).F64(-0.5).F64(-2).F64(0.5);
    return b.bytes();
  };
  const std::vector<uint8_t> bytes = build(0xAA);
  const tf2_msgs::TFMessage decoded = DecodeRos2TfMessage(bytes.data(), bytes.size());
  ASSERT_EQ(decoded.transforms.size(), 2u);
  ExpectSameTransform(first, decoded.transforms[0]);
  ExpectSameTransform(second, decoded.transforms[1]);

  tf2_msgs::TFMessage message;
  message.transforms = {first, second};
  EXPECT_EQ(EncodeRos2TfMessage(message), build(0x00));  // the same layout, zero padding
}

TEST(Ros2Cdr, ToleratesAnEmptyStringWithoutNulAndTrailingBytes) {
  HandBytes b(false);
  b.U32(1).U32(1).U32(2).U32(0);  // count, stamp, frame_id of length 0
  b.Str("child").Pad(6);          // body 16..25, then to 32
  for (int i = 0; i < 7; ++i) b.F64(i);
  b.Pad(3);  // trailing padding, as some writers round the message up
  const std::vector<uint8_t>& bytes = b.bytes();
  const tf2_msgs::TFMessage decoded = DecodeRos2TfMessage(bytes.data(), bytes.size());
  ASSERT_EQ(decoded.transforms.size(), 1u);
  EXPECT_EQ(decoded.transforms[0].header.frame_id, "");
  EXPECT_EQ(decoded.transforms[0].child_frame_id, "child");
  EXPECT_EQ(decoded.transforms[0].transform.rotation.w, 6.0);
}

// --- Errors --------------------------------------------------------------------------------------

TEST(Ros2Cdr, EveryTruncationIsAnError) {
  const std::vector<uint8_t> image = EncodeRos2Image(SampleImage("rgb8", 4, 3, 2));
  const std::vector<uint8_t> info = EncodeRos2CameraInfo(SampleCameraInfo("c", "plumb_bob", 5));
  tf2_msgs::TFMessage tf;
  tf.transforms = {SampleTransform("a", "bc", 1), SampleTransform("def", "", 2)};
  const std::vector<uint8_t> tf_bytes = EncodeRos2TfMessage(tf);
  // A copy of each prefix of its own size, so that the sanitizers see any read past it.
  const auto each_prefix = [](const std::vector<uint8_t>& bytes,
                              const std::function<void(const uint8_t*, size_t)>& decode) {
    for (size_t size = 0; size < bytes.size(); ++size) {
      const std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + size);
      const std::string error = ErrorOf([&] { decode(prefix.data(), prefix.size()); });
      EXPECT_THAT(error, ::testing::AnyOf(HasSubstr("truncated"), HasSubstr("too few"),
                                          HasSubstr("bytes are left")))
          << "prefix of " << size << " of " << bytes.size() << " bytes";
    }
  };
  each_prefix(image, [](const uint8_t* d, size_t n) { DecodeRos2Image(d, n); });
  each_prefix(info, [](const uint8_t* d, size_t n) { DecodeRos2CameraInfo(d, n); });
  each_prefix(tf_bytes, [](const uint8_t* d, size_t n) { DecodeRos2TfMessage(d, n); });
}

// Random bytes overwritten in valid messages: each decodes or throws MessageFormatError (the
// sanitizers see any read past the buffer).
TEST(Ros2Cdr, CorruptBytesAreErrorsOrValues) {
  tf2_msgs::TFMessage tf;
  tf.transforms = {SampleTransform("world", "camera_link", 1), SampleTransform("a", "b", 2)};
  const std::vector<std::vector<uint8_t>> messages = {
      EncodeRos2Image(SampleImage("rgb8", 5, 4, 3)),
      EncodeRos2CameraInfo(SampleCameraInfo("camera", "plumb_bob", 5)), EncodeRos2TfMessage(tf)};
  std::mt19937 rng(17);
  for (int trial = 0; trial < 3000; ++trial) {
    const size_t type = static_cast<size_t>(trial) % messages.size();
    std::vector<uint8_t> bytes = messages[type];
    for (int flips = 1 + static_cast<int>(rng() % 4); flips > 0; --flips) {
      bytes[4 + rng() % (bytes.size() - 4)] = static_cast<uint8_t>(rng() % 3 == 0 ? 0xFF : rng());
    }
    bytes.resize(bytes.size() - rng() % 3);
    try {
      if (type == 0) DecodeRos2Image(bytes.data(), bytes.size());
      if (type == 1) DecodeRos2CameraInfo(bytes.data(), bytes.size());
      if (type == 2) DecodeRos2TfMessage(bytes.data(), bytes.size());
    } catch (const MessageFormatError&) {
    }
  }
}

TEST(Ros2Cdr, ImpossibleSequenceCounts) {
  HandBytes tf(false);
  tf.U32(0xFFFFFFFF).Pad(100);
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, tf.bytes()),
              HasSubstr("sequence 'transforms' declares 4294967295 elements"));

  HandBytes info(false);
  info.U32(1).U32(2).Str("cam").U32(480).U32(640).Str("plumb_bob").Pad(2).U32(0xFFFFFFFF);
  info.Pad(400);
  EXPECT_THAT(DecodeError(DecodeRos2CameraInfo, info.bytes()),
              HasSubstr("sequence 'd' declares 4294967295 elements"));

  const std::vector<uint8_t> image = HandImage("mono8", 2, 2, 2, 0, 0);
  std::vector<uint8_t> huge = image;
  std::memset(huge.data() + huge.size() - 4, 0xFF, 4);  // the data's count
  EXPECT_THAT(ImageError(huge), HasSubstr("sequence 'data' declares 4294967295 elements"));
}

TEST(Ros2Cdr, StringErrors) {
  HandBytes past_end(false);
  past_end.U32(1).U32(1).U32(2).U32(1000).Raw("abc").Pad(100);
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, past_end.bytes()),
              HasSubstr("truncated: 'header.frame_id' needs 1000 bytes"));

  HandBytes no_nul(false);
  no_nul.U32(1).U32(1).U32(2).U32(3).Raw("abc").Pad(100);
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, no_nul.bytes()),
              HasSubstr("string 'header.frame_id' of 3 bytes does not end with a NUL"));
}

TEST(Ros2Cdr, RejectsOtherEncapsulations) {
  std::vector<uint8_t> bytes = EncodeRos2TfMessage({});
  bytes[1] = 0x07;
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, bytes),
              HasSubstr("unsupported CDR encapsulation 0x00 0x07 (XCDR2"));
  bytes[1] = 0x0a;
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, bytes), HasSubstr("0x00 0x0a (XCDR2 delimited"));
  bytes[1] = 0x03;
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, bytes), HasSubstr("0x00 0x03 (PL_CDR"));
  bytes[0] = 0x01;
  bytes[1] = 0x00;
  EXPECT_THAT(DecodeError(DecodeRos2TfMessage, bytes), HasSubstr("0x01 0x00 (unknown"));
  EXPECT_THAT(ErrorOf([] { DecodeRos2CameraInfo(nullptr, 0); }),
              HasSubstr("0 bytes are too few for the 4-byte CDR encapsulation header"));
}

TEST(Ros2Image, AppliesTheRos1ReadersChecks) {
  EXPECT_THAT(ImageError(HandImage("mono8", 4, 3, 4, 0, 11)),
              HasSubstr("image data holds 11 bytes, but step * height = 4 * 3"));
  EXPECT_THAT(ImageError(HandImage("rgb8", 4, 3, 11, 0, 33)),
              HasSubstr("image step 11 is less than width * 3 bytes for 4 pixels"));
  EXPECT_THAT(ImageError(HandImage("jpeg", 4, 3, 4, 0, 12)),
              HasSubstr("unknown image encoding 'jpeg'"));
  EXPECT_THAT(ImageError(HandImage("16UC1", 2, 2, 4, 1, 8)),
              HasSubstr("big-endian 16-bit images are not supported"));
  EXPECT_THAT(ImageError(HandImage("32FC1", 2, 2, 8, 1, 16)),
              HasSubstr("big-endian 32-bit images are not supported"));
  EXPECT_THAT(ImageError(HandImage("32FC1", 2, 2, 7, 0, 14)),
              HasSubstr("image step 7 is less than width * 4 bytes for 2 pixels"));
  // Depth in metres: 4 bytes a pixel, read as CV_32FC1 (the reader turns it into millimetres).
  const std::vector<uint8_t> metres = HandImage("32FC1", 2, 2, 8, 0, 16);
  const RsImage decoded = DecodeRos2Image(metres.data(), metres.size());
  EXPECT_EQ(decoded.pixels.type(), CV_32FC1);
  EXPECT_EQ(decoded.pixels.cols, 2);
  // Big-endian 8-bit data has no byte order to get wrong.
  const std::vector<uint8_t> rgb = HandImage("rgb8", 2, 1, 6, 1, 6);
  EXPECT_EQ(DecodeRos2Image(rgb.data(), rgb.size()).pixels.cols, 2);
  // A header-only decode does not look past the encoding.
  const std::vector<uint8_t> bad = HandImage("jpeg", 4, 3, 4, 0, 12);
  EXPECT_EQ(DecodeRos2Image(bad.data(), bad.size(), /*header_only=*/true).encoding, "jpeg");
}

// --- Definitions ---------------------------------------------------------------------------------

// The "MSG: " lines of a ros2msg definition, each checked to follow a blank line and 80 '='.
std::vector<std::string> Dependencies(const std::string& definition) {
  std::vector<std::string> lines;
  std::istringstream in(definition);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::vector<std::string> names;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("MSG: ", 0) != 0) continue;
    EXPECT_GE(i, 2u);
    if (i < 2) continue;
    EXPECT_EQ(lines[i - 1], std::string(80, '='));
    EXPECT_EQ(lines[i - 2], "");
    names.push_back(lines[i].substr(5));
  }
  return names;
}

TEST(Ros2Definitions, ListTheirDependenciesAsRosbag2Does) {
  EXPECT_THAT(Dependencies(kRos2ImageDefinition),
              ::testing::ElementsAre("std_msgs/Header", "builtin_interfaces/Time"));
  EXPECT_THAT(Dependencies(kRos2CameraInfoDefinition),
              ::testing::ElementsAre("sensor_msgs/RegionOfInterest", "std_msgs/Header",
                                     "builtin_interfaces/Time"));
  EXPECT_THAT(Dependencies(kRos2TfMessageDefinition),
              ::testing::ElementsAre("geometry_msgs/TransformStamped", "geometry_msgs/Transform",
                                     "geometry_msgs/Quaternion", "geometry_msgs/Vector3",
                                     "std_msgs/Header", "builtin_interfaces/Time"));
  EXPECT_THAT(kRos2ImageDefinition, HasSubstr("\nuint8[] data\n"));
  EXPECT_THAT(kRos2CameraInfoDefinition, HasSubstr("\nfloat64[12] p"));
  EXPECT_THAT(kRos2TfMessageDefinition,
              ::testing::StartsWith("geometry_msgs/TransformStamped[] transforms\n"));
}

}  // namespace
}  // namespace rgbdcal::internal
