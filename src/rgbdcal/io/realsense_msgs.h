// ROS 1 wire types of the RealSense SDK's .bag files that Debian's message headers do not provide
// (realsense.md A.4, A.5, A.14). Internal to io/: nothing outside this module includes ROS headers.
//
//  - RsImage: sensor_msgs/Image as SDK >= 2.49 writes it, with the undeclared float32 depth-units
//    trailer after the pixel data when header.frame_id == "1". Its md5sum, datatype and definition
//    are those of the standard sensor_msgs/Image, so other ROS tools read the same messages. Pixels
//    are (de)serialised straight into a cv::Mat, without an intermediate byte vector.
//  - RsImageHeader: the fields of a sensor_msgs/Image before its pixels (which it skips): what a
//    ROS camera driver's topic holds, read without decoding the image.
//  - RsCompressedImage: sensor_msgs/CompressedImage, as image_transport's plugins write it.
//  - RsStreamInfo: realsense_msgs/StreamInfo.
#pragma once

#include <ros/serialization.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <cstdint>
#include <cstring>
#include <opencv2/core/mat.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace rgbdcal::internal {

// Thrown while deserialising a message whose content contradicts itself.
class MessageFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RsImage {
  uint32_t seq = 0;
  uint32_t stamp_sec = 0;
  uint32_t stamp_nsec = 0;
  std::string frame_id;  // "1" marks the depth-units trailer
  uint32_t height = 0;
  uint32_t width = 0;
  std::string encoding;
  uint8_t is_bigendian = 0;
  uint32_t step = 0;
  // height x width pixels of the type `encoding` names (CV_16UC1, CV_8UC1, CV_8UC3, CV_8UC4;
  // CV_32FC1 for 32FC1), packed rows. On write, `step` must be width * bytes per pixel.
  cv::Mat pixels;
  float depth_units = 0;  // metres per unit; 0 when absent
  bool has_depth_units = false;
};

struct RsImageHeader {
  std::string frame_id;
  uint32_t height = 0;
  uint32_t width = 0;
  std::string encoding;
};

// A camera driver's depth in metres (REP 118; e.g. Gazebo's and ZED's), NaN where there is none.
inline constexpr const char* kFloatDepthEncoding = "32FC1";

// Bytes per pixel and OpenCV type of a RealSense encoding string (or kFloatDepthEncoding: 4,
// CV_32FC1); false if unknown.
bool EncodingLayout(const std::string& encoding, int* bytes_per_pixel, int* cv_type);
// 32FC1 metres to 16UC1 millimetres, rounded, as a 16-bit driver gives them: NaN, infinities, no
// more than 0.5 mm and from 65.5355 m on are 0 (no depth).
void FloatDepthToMillimetres(RsImage* image);

// What every reader of a sensor_msgs Image (ROS 1's serialization, ROS 2's CDR) checks of its
// fields before it reads the pixels: a known encoding, data of step * height bytes, a step of at
// least width * bytes per pixel, no big-endian 16- or 32-bit data, and a size OpenCV can hold. Sets
// the encoding's layout; throws MessageFormatError naming the problem.
void CheckImageLayout(const RsImage& image, uint64_t data_bytes, int* bytes_per_pixel,
                      int* cv_type);
// image->pixels from `data` (height rows of step bytes, checked by CheckImageLayout): packed rows.
void UnpackImageRows(const uint8_t* data, int bytes_per_pixel, int cv_type, RsImage* image);

// sensor_msgs/CompressedImage (ros_compressed_image.h decodes its data). Read with the data's
// length checked against the message before anything is allocated.
struct RsCompressedImage {
  uint32_t seq = 0;
  uint32_t stamp_sec = 0;
  uint32_t stamp_nsec = 0;
  std::string frame_id;
  std::string format;
  std::vector<uint8_t> data;
};

struct RsStreamInfo {
  uint32_t fps = 0;
  std::string encoding;
  uint8_t is_recommended = 0;
};

inline constexpr const char* kStreamInfoDefinition =
    "# This message defines meta information for a stream\n"
    "# The stream type is expressed in the topic name\n"
    "\n"
    "uint32 fps        # The nominal streaming rate, defined in Hz\n"
    "string encoding   # Stream's data format\n"
    "bool is_recommended # Is this stream recommended by RealSense SDK\n";

}  // namespace rgbdcal::internal

namespace ros::message_traits {

template <>
struct MD5Sum<rgbdcal::internal::RsImage> {
  static const char* value() { return MD5Sum<sensor_msgs::Image>::value(); }
  static const char* value(const rgbdcal::internal::RsImage&) { return value(); }
};
template <>
struct DataType<rgbdcal::internal::RsImage> {
  static const char* value() { return DataType<sensor_msgs::Image>::value(); }
  static const char* value(const rgbdcal::internal::RsImage&) { return value(); }
};
template <>
struct Definition<rgbdcal::internal::RsImage> {
  static const char* value() { return Definition<sensor_msgs::Image>::value(); }
  static const char* value(const rgbdcal::internal::RsImage&) { return value(); }
};
template <>
struct HasHeader<rgbdcal::internal::RsImage> : TrueType {};

template <>
struct MD5Sum<rgbdcal::internal::RsImageHeader> {
  static const char* value() { return MD5Sum<sensor_msgs::Image>::value(); }
  static const char* value(const rgbdcal::internal::RsImageHeader&) { return value(); }
};
template <>
struct DataType<rgbdcal::internal::RsImageHeader> {
  static const char* value() { return DataType<sensor_msgs::Image>::value(); }
  static const char* value(const rgbdcal::internal::RsImageHeader&) { return value(); }
};
template <>
struct Definition<rgbdcal::internal::RsImageHeader> {
  static const char* value() { return Definition<sensor_msgs::Image>::value(); }
  static const char* value(const rgbdcal::internal::RsImageHeader&) { return value(); }
};

template <>
struct MD5Sum<rgbdcal::internal::RsStreamInfo> {
  static const char* value() { return "311d7e24eac31bb87271d041bf70ff7d"; }
  static const char* value(const rgbdcal::internal::RsStreamInfo&) { return value(); }
};
template <>
struct DataType<rgbdcal::internal::RsStreamInfo> {
  static const char* value() { return "realsense_msgs/StreamInfo"; }
  static const char* value(const rgbdcal::internal::RsStreamInfo&) { return value(); }
};
template <>
struct Definition<rgbdcal::internal::RsStreamInfo> {
  static const char* value() { return rgbdcal::internal::kStreamInfoDefinition; }
  static const char* value(const rgbdcal::internal::RsStreamInfo&) { return value(); }
};

template <>
struct MD5Sum<rgbdcal::internal::RsCompressedImage> {
  static const char* value() { return MD5Sum<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const rgbdcal::internal::RsCompressedImage&) { return value(); }
};
template <>
struct DataType<rgbdcal::internal::RsCompressedImage> {
  static const char* value() { return DataType<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const rgbdcal::internal::RsCompressedImage&) { return value(); }
};
template <>
struct Definition<rgbdcal::internal::RsCompressedImage> {
  static const char* value() { return Definition<sensor_msgs::CompressedImage>::value(); }
  static const char* value(const rgbdcal::internal::RsCompressedImage&) { return value(); }
};
template <>
struct HasHeader<rgbdcal::internal::RsCompressedImage> : TrueType {};

}  // namespace ros::message_traits

namespace ros::serialization {

template <>
struct Serializer<rgbdcal::internal::RsImage> {
  using RsImage = rgbdcal::internal::RsImage;

  template <typename Stream>
  static void write(Stream& stream, const RsImage& m) {
    stream.next(m.seq);
    stream.next(m.stamp_sec);
    stream.next(m.stamp_nsec);
    stream.next(m.frame_id);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.encoding);
    stream.next(m.is_bigendian);
    stream.next(m.step);
    const uint32_t size = m.step * m.height;
    stream.next(size);
    if (size > 0) {
      uint8_t* out = stream.advance(size);
      const size_t row_bytes = m.pixels.cols * m.pixels.elemSize();
      for (int row = 0; row < m.pixels.rows; ++row) {
        std::memcpy(out + row * row_bytes, m.pixels.ptr(row), row_bytes);
      }
    }
    if (m.frame_id == "1") stream.next(m.depth_units);
  }

  template <typename Stream>
  static void read(Stream& stream, RsImage& m) {
    stream.next(m.seq);
    stream.next(m.stamp_sec);
    stream.next(m.stamp_nsec);
    stream.next(m.frame_id);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.encoding);
    stream.next(m.is_bigendian);
    stream.next(m.step);
    uint32_t size = 0;
    stream.next(size);
    int bytes_per_pixel = 0, cv_type = 0;
    rgbdcal::internal::CheckImageLayout(m, size, &bytes_per_pixel, &cv_type);
    const uint8_t* data = stream.advance(size);  // throws StreamOverrunException if short
    rgbdcal::internal::UnpackImageRows(data, bytes_per_pixel, cv_type, &m);
    m.has_depth_units = false;
    m.depth_units = 0;
    if (m.frame_id == "1" && stream.getLength() >= 4) {
      stream.next(m.depth_units);
      m.has_depth_units = true;
    }
  }

  static uint32_t serializedLength(const RsImage& m) {
    return 4 * 3 + 4 + static_cast<uint32_t>(m.frame_id.size()) + 4 * 2 + 4 +
           static_cast<uint32_t>(m.encoding.size()) + 1 + 4 + 4 + m.step * m.height +
           (m.frame_id == "1" ? 4 : 0);
  }
};

// Read only: the header fields, height, width and encoding; the rest of the message is not read.
template <>
struct Serializer<rgbdcal::internal::RsImageHeader> {
  template <typename Stream>
  static void read(Stream& stream, rgbdcal::internal::RsImageHeader& m) {
    uint32_t seq = 0, sec = 0, nsec = 0;
    stream.next(seq);
    stream.next(sec);
    stream.next(nsec);
    stream.next(m.frame_id);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.encoding);
  }
};

template <>
struct Serializer<rgbdcal::internal::RsStreamInfo> {
  template <typename Stream, typename T>
  static void allInOne(Stream& stream, T m) {
    stream.next(m.fps);
    stream.next(m.encoding);
    stream.next(m.is_recommended);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};

template <>
struct Serializer<rgbdcal::internal::RsCompressedImage> {
  using RsCompressedImage = rgbdcal::internal::RsCompressedImage;

  template <typename Stream>
  static void write(Stream& stream, const RsCompressedImage& m) {
    stream.next(m.seq);
    stream.next(m.stamp_sec);
    stream.next(m.stamp_nsec);
    stream.next(m.frame_id);
    stream.next(m.format);
    stream.next(static_cast<uint32_t>(m.data.size()));
    if (!m.data.empty()) std::memcpy(stream.advance(m.data.size()), m.data.data(), m.data.size());
  }

  template <typename Stream>
  static void read(Stream& stream, RsCompressedImage& m) {
    stream.next(m.seq);
    stream.next(m.stamp_sec);
    stream.next(m.stamp_nsec);
    stream.next(m.frame_id);
    stream.next(m.format);
    uint32_t size = 0;
    stream.next(size);
    if (size > stream.getLength()) {
      throw rgbdcal::internal::MessageFormatError(
          "sensor_msgs/CompressedImage: data of " + std::to_string(size) +
          " bytes, but the message has " + std::to_string(stream.getLength()) + " left");
    }
    const uint8_t* data = stream.advance(size);
    m.data.assign(data, data + size);
  }

  static uint32_t serializedLength(const RsCompressedImage& m) {
    return 4 * 3 + 4 + static_cast<uint32_t>(m.frame_id.size()) + 4 +
           static_cast<uint32_t>(m.format.size()) + 4 + static_cast<uint32_t>(m.data.size());
  }
};

}  // namespace ros::serialization
