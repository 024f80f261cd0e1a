#include "rgbdcal/io/ros2_cdr.h"

#include <cstring>
#include <string>

#include "rgbdcal/util/error.h"

namespace rgbdcal::internal {
namespace {

constexpr size_t kEncapsulationBytes = 4;

// The name of an encapsulation id of DDS-XTypes 7.6.3.1.2, for the message rejecting it.
std::string EncapsulationName(uint8_t high, uint8_t low) {
  if (high != 0) return "unknown";
  switch (low) {
    case 0x02:
    case 0x03:
      return "PL_CDR, parameter list";
    case 0x06:
    case 0x07:
      return "XCDR2 plain CDR2";
    case 0x08:
    case 0x09:
      return "XCDR2 parameter list";
    case 0x0a:
    case 0x0b:
      return "XCDR2 delimited";
    default:
      return "unknown";
  }
}

std::string Hex(uint8_t byte) {
  static const char kDigits[] = "0123456789abcdef";
  return std::string("0x") + kDigits[byte >> 4] + kDigits[byte & 0xf];
}

// Reads plain CDR (XCDR1) from a buffer it never reads past: every length is checked against the
// bytes left before anything is allocated for it.
class CdrReader {
 public:
  CdrReader(const uint8_t* data, size_t size, const char* type)
      : data_(data), size_(size), type_(type) {
    if (size < kEncapsulationBytes) {
      Fail(std::to_string(size) + " bytes are too few for the 4-byte CDR encapsulation header");
    }
    if (data[0] != 0x00 || data[1] > 0x01) {
      Fail("unsupported CDR encapsulation " + Hex(data[0]) + " " + Hex(data[1]) + " (" +
           EncapsulationName(data[0], data[1]) + "); only plain CDR (XCDR1) is read");
    }
    little_endian_ = data[1] == 0x01;
    pos_ = kEncapsulationBytes;  // the options bytes carry nothing for plain CDR
  }

  [[noreturn]] void Fail(const std::string& what) const {
    throw MessageFormatError(std::string(type_) + " (CDR): " + what);
  }

  uint8_t U8(const char* field) { return *Take(1, field); }
  bool Bool(const char* field) { return U8(field) != 0; }
  uint32_t U32(const char* field) { return static_cast<uint32_t>(Unsigned(4, field)); }
  int32_t I32(const char* field) { return static_cast<int32_t>(U32(field)); }
  double F64(const char* field) {
    const uint64_t bits = Unsigned(8, field);
    double value;
    std::memcpy(&value, &bits, sizeof(value));
    return value;
  }

  std::string String(const char* field) {
    const uint32_t length = U32(field);
    if (length == 0) return {};  // some writers send an empty string without its NUL
    const uint8_t* chars = Take(length, field);
    if (chars[length - 1] != 0) {
      Fail(std::string("string '") + field + "' of " + std::to_string(length) +
           " bytes does not end with a NUL");
    }
    return std::string(reinterpret_cast<const char*>(chars), length - 1);
  }

  // A sequence's element count, checked against the bytes left: each element takes at least
  // `min_element_bytes`.
  uint32_t Count(const char* field, size_t min_element_bytes) {
    const uint32_t count = U32(field);
    if (count > Left() / min_element_bytes) {
      Fail(std::string("sequence '") + field + "' declares " + std::to_string(count) +
           " elements of at least " + std::to_string(min_element_bytes) + " bytes, but only " +
           std::to_string(Left()) + " bytes are left (at byte " + std::to_string(pos_) + " of " +
           std::to_string(size_) + ")");
    }
    return count;
  }

  const uint8_t* Bytes(size_t n, const char* field) { return Take(n, field); }

 private:
  size_t Left() const { return size_ - pos_; }

  // Skips the padding that aligns a primitive of `bytes` to its size, counted from the body.
  void Align(size_t bytes, const char* field) {
    const size_t body = pos_ - kEncapsulationBytes;
    const size_t padding = (bytes - body % bytes) % bytes;
    if (padding > Left()) Truncated(padding, field);
    pos_ += padding;
  }

  const uint8_t* Take(size_t n, const char* field) {
    if (n > Left()) Truncated(n, field);
    const uint8_t* at = data_ + pos_;
    pos_ += n;
    return at;
  }

  uint64_t Unsigned(size_t bytes, const char* field) {
    Align(bytes, field);
    const uint8_t* at = Take(bytes, field);
    uint64_t value = 0;
    for (size_t i = 0; i < bytes; ++i) {
      value |= static_cast<uint64_t>(at[little_endian_ ? i : bytes - 1 - i]) << (8 * i);
    }
    return value;
  }

  [[noreturn]] void Truncated(size_t n, const char* field) const {
    Fail(std::string("truncated: '") + field + "' needs " + std::to_string(n) + " bytes at byte " +
         std::to_string(pos_) + ", but the message holds " + std::to_string(size_));
  }

  const uint8_t* data_;
  size_t size_;
  const char* type_;
  size_t pos_ = 0;
  bool little_endian_ = true;
};

// Writes little-endian plain CDR, each primitive aligned to its size counted from the body.
class CdrWriter {
 public:
  CdrWriter() : bytes_{0x00, 0x01, 0x00, 0x00} {}

  void U8(uint8_t value) { bytes_.push_back(value); }
  void U32(uint32_t value) { Unsigned(value, 4); }
  void I32(int32_t value) { U32(static_cast<uint32_t>(value)); }
  void F64(double value) {
    uint64_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    Unsigned(bits, 8);
  }
  void String(const std::string& value) {
    U32(static_cast<uint32_t>(value.size() + 1));
    bytes_.insert(bytes_.end(), value.begin(), value.end());
    bytes_.push_back(0);
  }
  void Bytes(const uint8_t* data, size_t n) { bytes_.insert(bytes_.end(), data, data + n); }

  std::vector<uint8_t> Finish() { return std::move(bytes_); }

 private:
  void Unsigned(uint64_t value, size_t bytes) {
    const size_t body = bytes_.size() - kEncapsulationBytes;
    bytes_.resize(bytes_.size() + (bytes - body % bytes) % bytes, 0);
    for (size_t i = 0; i < bytes; ++i) bytes_.push_back(static_cast<uint8_t>(value >> (8 * i)));
  }

  std::vector<uint8_t> bytes_;
};

// ROS 1's stamp is unsigned: a time before the epoch reads as its second 0.
uint32_t StampSec(int32_t sec) { return sec < 0 ? 0 : static_cast<uint32_t>(sec); }

void ReadHeader(CdrReader& in, std_msgs::Header* header) {
  header->seq = 0;
  header->stamp.sec = StampSec(in.I32("header.stamp.sec"));
  header->stamp.nsec = in.U32("header.stamp.nanosec");
  header->frame_id = in.String("header.frame_id");
}

void WriteHeader(CdrWriter& out, const std_msgs::Header& header) {
  out.I32(static_cast<int32_t>(header.stamp.sec));
  out.U32(header.stamp.nsec);
  out.String(header.frame_id);
}

// Every element of TransformStamped takes at least: stamp 8, two string lengths 8, 7 doubles.
constexpr size_t kMinTransformBytes = 8 + 8 + 7 * 8;

}  // namespace

RsImage DecodeRos2Image(const uint8_t* data, size_t size, bool header_only) {
  CdrReader in(data, size, "sensor_msgs/msg/Image");
  RsImage m;
  m.stamp_sec = StampSec(in.I32("header.stamp.sec"));
  m.stamp_nsec = in.U32("header.stamp.nanosec");
  m.frame_id = in.String("header.frame_id");
  m.height = in.U32("height");
  m.width = in.U32("width");
  m.encoding = in.String("encoding");
  if (header_only) return m;
  m.is_bigendian = in.U8("is_bigendian");
  m.step = in.U32("step");
  const uint32_t data_bytes = in.Count("data", 1);
  // The checks and the packing of the ROS 1 layout, so both accept the same images.
  int bytes_per_pixel = 0, cv_type = 0;
  CheckImageLayout(m, data_bytes, &bytes_per_pixel, &cv_type);
  UnpackImageRows(in.Bytes(data_bytes, "data"), bytes_per_pixel, cv_type, &m);
  return m;
}

sensor_msgs::CameraInfo DecodeRos2CameraInfo(const uint8_t* data, size_t size) {
  CdrReader in(data, size, "sensor_msgs/msg/CameraInfo");
  sensor_msgs::CameraInfo m;
  ReadHeader(in, &m.header);
  m.height = in.U32("height");
  m.width = in.U32("width");
  m.distortion_model = in.String("distortion_model");
  m.D.resize(in.Count("d", 8));
  for (double& value : m.D) value = in.F64("d");
  for (double& value : m.K) value = in.F64("k");
  for (double& value : m.R) value = in.F64("r");
  for (double& value : m.P) value = in.F64("p");
  m.binning_x = in.U32("binning_x");
  m.binning_y = in.U32("binning_y");
  m.roi.x_offset = in.U32("roi.x_offset");
  m.roi.y_offset = in.U32("roi.y_offset");
  m.roi.height = in.U32("roi.height");
  m.roi.width = in.U32("roi.width");
  m.roi.do_rectify = in.Bool("roi.do_rectify");
  return m;
}

tf2_msgs::TFMessage DecodeRos2TfMessage(const uint8_t* data, size_t size) {
  CdrReader in(data, size, "tf2_msgs/msg/TFMessage");
  tf2_msgs::TFMessage m;
  m.transforms.resize(in.Count("transforms", kMinTransformBytes));
  for (geometry_msgs::TransformStamped& t : m.transforms) {
    ReadHeader(in, &t.header);
    t.child_frame_id = in.String("child_frame_id");
    t.transform.translation.x = in.F64("transform.translation.x");
    t.transform.translation.y = in.F64("transform.translation.y");
    t.transform.translation.z = in.F64("transform.translation.z");
    t.transform.rotation.x = in.F64("transform.rotation.x");
    t.transform.rotation.y = in.F64("transform.rotation.y");
    t.transform.rotation.z = in.F64("transform.rotation.z");
    t.transform.rotation.w = in.F64("transform.rotation.w");
  }
  return m;
}

std::vector<uint8_t> EncodeRos2Image(const RsImage& image) {
  int bytes_per_pixel = 0, cv_type = 0;
  THROW_CHECK(EncodingLayout(image.encoding, &bytes_per_pixel, &cv_type))
      << "unknown image encoding '" << image.encoding << "'";
  const bool empty = image.width == 0 || image.height == 0;
  THROW_CHECK(empty ? image.pixels.empty()
                    : image.pixels.rows == static_cast<int>(image.height) &&
                          image.pixels.cols == static_cast<int>(image.width) &&
                          image.pixels.type() == cv_type)
      << "pixels of " << image.pixels.cols << " x " << image.pixels.rows << " (type "
      << image.pixels.type() << ") for a " << image.width << " x " << image.height << " "
      << image.encoding << " image";
  const size_t row_bytes = static_cast<size_t>(image.width) * bytes_per_pixel;
  CdrWriter out;
  out.I32(static_cast<int32_t>(image.stamp_sec));
  out.U32(image.stamp_nsec);
  out.String(image.frame_id);
  out.U32(image.height);
  out.U32(image.width);
  out.String(image.encoding);
  out.U8(image.is_bigendian);
  out.U32(static_cast<uint32_t>(row_bytes));
  out.U32(static_cast<uint32_t>(empty ? 0 : row_bytes * image.height));
  for (int row = 0; row < image.pixels.rows && !empty; ++row) {
    out.Bytes(image.pixels.ptr(row), row_bytes);
  }
  return out.Finish();
}

std::vector<uint8_t> EncodeRos2CameraInfo(const sensor_msgs::CameraInfo& info) {
  CdrWriter out;
  WriteHeader(out, info.header);
  out.U32(info.height);
  out.U32(info.width);
  out.String(info.distortion_model);
  out.U32(static_cast<uint32_t>(info.D.size()));
  for (const double value : info.D) out.F64(value);
  for (const double value : info.K) out.F64(value);
  for (const double value : info.R) out.F64(value);
  for (const double value : info.P) out.F64(value);
  out.U32(info.binning_x);
  out.U32(info.binning_y);
  out.U32(info.roi.x_offset);
  out.U32(info.roi.y_offset);
  out.U32(info.roi.height);
  out.U32(info.roi.width);
  out.U8(info.roi.do_rectify != 0 ? 1 : 0);
  return out.Finish();
}

std::vector<uint8_t> EncodeRos2TfMessage(const tf2_msgs::TFMessage& message) {
  CdrWriter out;
  out.U32(static_cast<uint32_t>(message.transforms.size()));
  for (const geometry_msgs::TransformStamped& t : message.transforms) {
    WriteHeader(out, t.header);
    out.String(t.child_frame_id);
    out.F64(t.transform.translation.x);
    out.F64(t.transform.translation.y);
    out.F64(t.transform.translation.z);
    out.F64(t.transform.rotation.x);
    out.F64(t.transform.rotation.y);
    out.F64(t.transform.rotation.z);
    out.F64(t.transform.rotation.w);
  }
  return out.Finish();
}

RsCompressedImage DecodeRos2CompressedImage(const uint8_t* data, size_t size) {
  CdrReader in(data, size, "sensor_msgs/msg/CompressedImage");
  RsCompressedImage m;
  m.stamp_sec = StampSec(in.I32("header.stamp.sec"));
  m.stamp_nsec = in.U32("header.stamp.nanosec");
  m.frame_id = in.String("header.frame_id");
  m.format = in.String("format");
  const uint32_t count = in.Count("data", 1);
  const uint8_t* bytes = in.Bytes(count, "data");
  m.data.assign(bytes, bytes + count);
  return m;
}

std::vector<uint8_t> EncodeRos2CompressedImage(const RsCompressedImage& image) {
  CdrWriter out;
  out.I32(static_cast<int32_t>(image.stamp_sec));
  out.U32(image.stamp_nsec);
  out.String(image.frame_id);
  out.String(image.format);
  out.U32(static_cast<uint32_t>(image.data.size()));
  out.Bytes(image.data.data(), image.data.size());
  return out.Finish();
}

// rosbag2 concatenates each .msg with its dependencies depth first, in sorted order, each once,
// after a blank line, 80 '=' and "MSG: " with the type as the field names it.
#define RGBDCAL_MSG_SEPARATOR \
  "\n================================================================================\nMSG: "

#define RGBDCAL_HEADER_DEFINITION                              \
  RGBDCAL_MSG_SEPARATOR                                        \
  "std_msgs/Header\n"                                          \
  "# Standard metadata for higher-level stamped data types.\n" \
  "builtin_interfaces/Time stamp\n"                            \
  "string frame_id\n" RGBDCAL_MSG_SEPARATOR                    \
  "builtin_interfaces/Time\n"                                  \
  "int32 sec\n"                                                \
  "uint32 nanosec\n"

const char* const kRos2ImageDefinition =
    "# An uncompressed image\n"
    "std_msgs/Header header\n"
    "uint32 height\n"
    "uint32 width\n"
    "string encoding\n"
    "uint8 is_bigendian\n"
    "uint32 step\n"
    "uint8[] data\n" RGBDCAL_HEADER_DEFINITION;

const char* const kRos2CompressedImageDefinition =
    "# This message contains a compressed image.\n"
    "std_msgs/Header header\n"
    "string format\n"
    "uint8[] data\n" RGBDCAL_HEADER_DEFINITION;

const char* const kRos2CameraInfoDefinition =
    "# Meta information for a camera\n"
    "std_msgs/Header header\n"
    "uint32 height\n"
    "uint32 width\n"
    "string distortion_model\n"
    "float64[] d\n"
    "float64[9]  k # 3x3 row-major matrix\n"
    "float64[9]  r # 3x3 row-major matrix\n"
    "float64[12] p # 3x4 row-major matrix\n"
    "uint32 binning_x\n"
    "uint32 binning_y\n"
    "RegionOfInterest roi\n" RGBDCAL_MSG_SEPARATOR
    "sensor_msgs/RegionOfInterest\n"
    "uint32 x_offset\n"
    "uint32 y_offset\n"
    "uint32 height\n"
    "uint32 width\n"
    "bool do_rectify\n" RGBDCAL_HEADER_DEFINITION;

const char* const kRos2TfMessageDefinition =
    "geometry_msgs/TransformStamped[] transforms\n" RGBDCAL_MSG_SEPARATOR
    "geometry_msgs/TransformStamped\n"
    "std_msgs/Header header\n"
    "string child_frame_id\n"
    "Transform transform\n" RGBDCAL_MSG_SEPARATOR
    "geometry_msgs/Transform\n"
    "Vector3 translation\n"
    "Quaternion rotation\n" RGBDCAL_MSG_SEPARATOR
    "geometry_msgs/Quaternion\n"
    "float64 x 0\n"
    "float64 y 0\n"
    "float64 z 0\n"
    "float64 w 1\n" RGBDCAL_MSG_SEPARATOR
    "geometry_msgs/Vector3\n"
    "float64 x\n"
    "float64 y\n"
    "float64 z\n" RGBDCAL_HEADER_DEFINITION;

#undef RGBDCAL_HEADER_DEFINITION
#undef RGBDCAL_MSG_SEPARATOR

}  // namespace rgbdcal::internal
