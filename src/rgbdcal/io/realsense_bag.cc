#include "rgbdcal/io/realsense_bag.h"

#include <diagnostic_msgs/KeyValue.h>
#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <std_msgs/Float32.h>
#include <std_msgs/String.h>
#include <std_msgs/UInt32.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <type_traits>
#include <vector>

#include "rgbdcal/io/bag_container.h"
#include "rgbdcal/io/bag_library.h"
#include "rgbdcal/io/realsense_msgs.h"
#include "rgbdcal/io/ros2_cdr.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "rgbdcal/io/ros_compressed_image.h"
#include "rgbdcal/io/rosbag2.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
using internal::LockedBag;
using internal::RsImage;
using internal::RsStreamInfo;

// --- Formats -------------------------------------------------------------------------------------

namespace {

struct FormatRow {
  PixelFormat format;
  const char* name;
  const char* encoding;
  int cv_type;
  int bytes_per_pixel;
};

constexpr FormatRow kFormats[] = {
    {PixelFormat::kZ16, "Z16", "mono16", CV_16UC1, 2},
    {PixelFormat::kY16, "Y16", "16UC1", CV_16UC1, 2},
    {PixelFormat::kY8, "Y8", "8UC1", CV_8UC1, 1},
    {PixelFormat::kRgb8, "RGB8", "rgb8", CV_8UC3, 3},
    {PixelFormat::kBgr8, "BGR8", "bgr8", CV_8UC3, 3},
    {PixelFormat::kRgba8, "RGBA8", "rgba8", CV_8UC4, 4},
    {PixelFormat::kBgra8, "BGRA8", "bgra8", CV_8UC4, 4},
    {PixelFormat::kYuyv, "YUYV", "YUYV", CV_8UC2, 2},
    {PixelFormat::kUyvy, "UYVY", "yuv422", CV_8UC2, 2},
};

const FormatRow& Row(PixelFormat format) {
  for (const FormatRow& row : kFormats) {
    if (row.format == format) return row;
  }
  return kFormats[0];
}

}  // namespace

std::string_view StreamTypeName(StreamType type) {
  switch (type) {
    case StreamType::kDepth:
      return "Depth";
    case StreamType::kColor:
      return "Color";
    case StreamType::kInfrared:
      return "Infrared";
  }
  return "Depth";
}

std::string_view PixelFormatName(PixelFormat format) { return Row(format).name; }
std::string_view PixelFormatEncoding(PixelFormat format) { return Row(format).encoding; }
int PixelFormatCvType(PixelFormat format) { return Row(format).cv_type; }

std::optional<PixelFormat> PixelFormatFromEncoding(std::string_view encoding) {
  for (const FormatRow& row : kFormats) {
    if (encoding == row.encoding) return row.format;
  }
  if (encoding == "mono8") return PixelFormat::kY8;          // RAW8 / older Y8 spelling
  if (encoding == "yuv422_yuy2") return PixelFormat::kYuyv;  // ROS Noetic's spelling
  return std::nullopt;
}

namespace internal {
bool EncodingLayout(const std::string& encoding, int* bytes_per_pixel, int* cv_type) {
  if (encoding == kFloatDepthEncoding) {  // no SDK format: a driver's depth in metres
    *bytes_per_pixel = 4;
    *cv_type = CV_32FC1;
    return true;
  }
  const std::optional<PixelFormat> format = PixelFormatFromEncoding(encoding);
  if (!format) return false;
  *bytes_per_pixel = Row(*format).bytes_per_pixel;
  *cv_type = Row(*format).cv_type;
  return true;
}

void CheckImageLayout(const RsImage& m, uint64_t data_bytes, int* bytes_per_pixel, int* cv_type) {
  if (!EncodingLayout(m.encoding, bytes_per_pixel, cv_type)) {
    throw MessageFormatError("unknown image encoding '" + m.encoding + "'");
  }
  if (static_cast<uint64_t>(m.step) * m.height != data_bytes) {
    throw MessageFormatError("image data holds " + std::to_string(data_bytes) +
                             " bytes, but step * height = " + std::to_string(m.step) + " * " +
                             std::to_string(m.height));
  }
  if (static_cast<uint64_t>(m.width) * *bytes_per_pixel > m.step) {
    throw MessageFormatError("image step " + std::to_string(m.step) + " is less than width * " +
                             std::to_string(*bytes_per_pixel) + " bytes for " +
                             std::to_string(m.width) + " pixels");
  }
  if (m.is_bigendian != 0 && (*cv_type == CV_16UC1 || *cv_type == CV_32FC1)) {
    throw MessageFormatError("big-endian " + std::string(*cv_type == CV_16UC1 ? "16" : "32") +
                             "-bit images are not supported");
  }
  if (m.height > INT_MAX || m.width > INT_MAX) {
    throw MessageFormatError("image of " + std::to_string(m.width) + " x " +
                             std::to_string(m.height) + " pixels is too large");
  }
}

void FloatDepthToMillimetres(RsImage* image) {
  cv::Mat millimetres(image->pixels.size(), CV_16UC1);
  for (int v = 0; v < millimetres.rows; ++v) {
    const float* metres = image->pixels.ptr<float>(v);
    uint16_t* out = millimetres.ptr<uint16_t>(v);
    for (int u = 0; u < millimetres.cols; ++u) {
      // NaN, infinities, zero and negatives are no depth; so is what 16 bits cannot hold.
      const float mm = metres[u] * 1000.0f;
      out[u] = mm >= 0.5f && mm < 65535.5f ? static_cast<uint16_t>(mm + 0.5f) : 0;
    }
  }
  image->pixels = millimetres;
  image->encoding = "16UC1";
  image->step = static_cast<uint32_t>(millimetres.cols * 2);
}

void UnpackImageRows(const uint8_t* data, int bytes_per_pixel, int cv_type, RsImage* m) {
  if (m->width == 0 || m->height == 0) {
    m->pixels.release();
    return;
  }
  m->pixels.create(static_cast<int>(m->height), static_cast<int>(m->width), cv_type);
  const size_t row_bytes = static_cast<size_t>(m->width) * bytes_per_pixel;
  for (uint32_t row = 0; row < m->height; ++row) {
    std::memcpy(m->pixels.ptr(static_cast<int>(row)), data + static_cast<size_t>(row) * m->step,
                row_bytes);
  }
}
}  // namespace internal

std::string BagStreamInfo::Name() const {
  return std::string(StreamTypeName(type)) + "_" + std::to_string(index);
}

// --- Reader --------------------------------------------------------------------------------------

namespace {

// SDK < 2.26 wrote option names with spaces, later ones with underscores (A.3): keep the spaces.
std::string OptionNameWithSpaces(std::string name) {
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

double ToSeconds(const ros::Time& time) { return time.sec + time.nsec * 1e-9; }

}  // namespace

// ROS deserialisation sizes a vector of fixed-size elements before it checks that the bytes are
// there, so a corrupt length makes it allocate and zero gigabytes (found by the bag fuzzer: a
// CameraInfo whose D declared ~900 million doubles). CameraInfo and tf2_msgs/TFMessage are the
// standard messages read here with such a vector (RsImage has a serializer of its own), so their
// wire layouts are walked first.
class WireWalker {
 public:
  WireWalker(const uint8_t* data, size_t size) : data_(data), left_(size) {}
  bool Skip(size_t n) {
    if (n > left_) return false;
    data_ += n;
    left_ -= n;
    return true;
  }
  bool Length(uint32_t* n) {
    if (left_ < 4) return false;
    std::memcpy(n, data_, 4);
    return Skip(4);
  }
  bool String() {
    uint32_t n = 0;
    return Length(&n) && Skip(n);
  }
  bool Array(size_t element_bytes) {
    uint32_t n = 0;
    return Length(&n) && n <= left_ / element_bytes && Skip(n * element_bytes);
  }

 private:
  const uint8_t* data_;
  size_t left_;
};

// "" when `walk` finds the message's declared lengths within its own bytes, else the problem.
// `name` and `max_bytes` say what the message is and how large one can reasonably be.
std::string WireProblem(const rosbag::MessageInstance& instance, const char* name,
                        uint32_t max_bytes, const std::function<bool(WireWalker&)>& walk) {
  if (instance.size() > max_bytes) {
    return std::string("corrupt data: ") + name + " of " + std::to_string(instance.size()) +
           " bytes";
  }
  std::vector<uint8_t> bytes(instance.size());
  try {
    ros::serialization::OStream stream(bytes.data(), static_cast<uint32_t>(bytes.size()));
    instance.write(stream);
  } catch (const std::exception& e) {
    return std::string("corrupt data: ") + e.what();
  }
  WireWalker wire(bytes.data(), bytes.size());
  return walk(wire)
             ? ""
             : std::string("corrupt data: ") + name + " is shorter than the lengths it declares";
}

// A camera info is a few hundred bytes (its D a handful of doubles).
std::string CameraInfoWireProblem(const rosbag::MessageInstance& instance) {
  return WireProblem(instance, "camera info", 1u << 20, [](WireWalker& wire) {
    return wire.Skip(12) && wire.String() &&  // header: seq, stamp; frame_id
           wire.Skip(8) && wire.String() &&   // height, width; distortion_model
           wire.Array(8) &&                   // D
           wire.Skip(8 * (9 + 9 + 12)) &&     // K, R, P
           wire.Skip(8) && wire.Skip(17);     // binning; roi
  });
}

// tf2_msgs/TFMessage is a vector of TransformStamped (header, child_frame_id, transform), each
// at least 12 + 4 + 4 + 56 bytes: its count is walked before ROS sizes the vector by it.
std::string TfMessageWireProblem(const rosbag::MessageInstance& instance) {
  return WireProblem(instance, "tf message", 64u << 20, [](WireWalker& wire) {
    uint32_t count = 0;
    bool ok = wire.Length(&count);
    for (uint32_t i = 0; ok && i < count; ++i) {
      ok = wire.Skip(12) && wire.String() && wire.String() && wire.Skip(56);
    }
    return ok;
  });
}

// What reading a camera driver's recording needs of its storage, ROS 1 (rosbag) or ROS 2
// (rosbag2): the types of the topics, in ROS 1's spelling ("sensor_msgs/Image"), and their
// messages.
struct RosTopicAccess {
  std::map<std::string, std::string> types;  // topic -> type
  std::function<std::vector<uint64_t>(const std::string&)> record_times_ns;
  std::function<std::vector<tf2_msgs::TFMessage>(const std::string&)> read_tf;
  // The first message's header, height, width and encoding, of a topic with messages.
  std::function<internal::RsImageHeader(const std::string&)> first_image_header;
  // The first message; nullopt when the topic has none.
  std::function<std::optional<sensor_msgs::CameraInfo>(const std::string&)> first_camera_info;
  // The first message of a sensor_msgs/CompressedImage topic with messages.
  std::function<internal::RsCompressedImage(const std::string&)> first_compressed_image;
};

struct RealSenseBagReader::Impl {
  fs::path path;
  BagReaderOptions options;
  BagInfo info;
  mutable std::mutex mutex;  // rosbag::Bag shares one file handle and chunk cache
  LockedBag locked_bag;
  rosbag::Bag& bag() const { return locked_bag.get(); }
  // Per stream (same order as info.streams): the frame messages in record-time order, and their
  // record times (layout "ros2": the messages are in ros2_frames instead).
  std::vector<std::vector<rosbag::MessageInstance>> frames;
  std::vector<std::vector<uint64_t>> record_times_ns;
  std::unique_ptr<Rosbag2Recording> ros2;  // layout "ros2"
  std::vector<std::vector<const Rosbag2Recording::Message*>> ros2_frames;
  // Depth Units option over time (record time, value), for frames without a trailer.
  std::vector<std::pair<uint64_t, double>> depth_units_option;
  int depth_stream = -1;
  int color_stream = -1;
  uint64_t largest_chunk_bytes = 0;  // uncompressed, from the container scan
  double ros_stereo_baseline_m = 0;  // layout "ros": from the infra optical frames, 0 unknown
  FrameTree tf_tree;                 // layouts "ros", "ros2": /tf and /tf_static

  // A camera driver's recording (ros_camera_bag.h), of ROS 1 or ROS 2.
  bool IsDriverLayout() const { return info.layout == "ros" || info.layout == "ros2"; }

  [[noreturn]] void Fail(const std::string& topic, const std::string& reason) const {
    throw InputError(path, topic.empty() ? reason : topic + ": " + reason);
  }

  template <typename T>
  std::vector<std::pair<ros::Time, boost::shared_ptr<T>>> ReadTopic(
      const std::string& topic) const {
    std::vector<std::pair<ros::Time, boost::shared_ptr<T>>> messages;
    rosbag::View view(bag(), rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& instance : view) {
      boost::shared_ptr<T> message = Instantiate<T>(instance, topic);
      messages.emplace_back(instance.getTime(), message);
    }
    return messages;
  }

  // Decodes one message, turning every way it can fail into an InputError naming the topic.
  template <typename T>
  boost::shared_ptr<T> Instantiate(const rosbag::MessageInstance& instance,
                                   const std::string& what) const {
    boost::shared_ptr<T> message;
    try {
      // The bag library sizes its buffer by the message's declared length: no message can be
      // larger than the largest chunk the container scan found (itself bounded by the file).
      const uint32_t size = instance.size();
      if (size > largest_chunk_bytes) {
        Fail(what, "corrupt data: a message declares " + std::to_string(size) +
                       " bytes, more than any chunk holds (" + std::to_string(largest_chunk_bytes) +
                       ")");
      }
      if constexpr (std::is_same_v<T, sensor_msgs::CameraInfo>) {
        const std::string problem = CameraInfoWireProblem(instance);
        if (!problem.empty()) Fail(what, problem);
      }
      if constexpr (std::is_same_v<T, tf2_msgs::TFMessage>) {
        const std::string problem = TfMessageWireProblem(instance);
        if (!problem.empty()) Fail(what, problem);
      }
      message = instance.instantiate<T>();
    } catch (const internal::MessageFormatError& e) {
      Fail(what, e.what());
    } catch (const ros::serialization::StreamOverrunException&) {
      Fail(what, "message is truncated (shorter than its fields)");
    } catch (const rosbag::BagException& e) {
      Fail(what, std::string("corrupt data: ") + e.what());
    } catch (const std::bad_alloc&) {
      Fail(what, "corrupt data: message declares an impossible size");
    } catch (const std::length_error&) {
      Fail(what, "corrupt data: message declares an impossible size");
    }
    if (!message) {
      Fail(what, "has type " + instance.getDataType() + " (md5 " + instance.getMD5Sum() +
                     "), expected " + ros::message_traits::datatype<T>());
    }
    return message;
  }

  // The format of a frame of a stream of `type` in `encoding`. The SDK's encodings tell Z16 from
  // Y16; a ROS driver's 16-bit depth is "16UC1" or "mono16", both Z16.
  std::optional<PixelFormat> StreamFormat(StreamType type, const std::string& encoding) const {
    // A driver's depth in metres is read as millimetres (Decode converts it).
    if (IsDriverLayout() && type == StreamType::kDepth &&
        encoding == internal::kFloatDepthEncoding) {
      return PixelFormat::kZ16;
    }
    const std::optional<PixelFormat> format = PixelFormatFromEncoding(encoding);
    if (IsDriverLayout() && type == StreamType::kDepth && format == PixelFormat::kY16) {
      return PixelFormat::kZ16;
    }
    return format;
  }

  void Open();
  void OpenRos1Bag();
  void OpenRos1Camera(const std::vector<const rosbag::ConnectionInfo*>& connections);
  void OpenRos2Camera();
  // Sets up the streams and the frame tree; returns the chosen depth and colour topics.
  std::pair<std::string, std::string> OpenRosCamera(const RosTopicAccess& access);
  void ReadStreams(const std::vector<const rosbag::ConnectionInfo*>& connections);
  double DepthUnitsAt(uint64_t record_time_ns, const RsImage& image) const;
  VideoFrame Decode(size_t stream, size_t k) const;
};

void RealSenseBagReader::Impl::Open() {
  if (IsRosbag2Path(path)) {
    OpenRos2Camera();
    return;
  }
  OpenRos1Bag();
  // Every layout's frames by record time, for pairing them into framesets.
  for (const std::vector<rosbag::MessageInstance>& stream_frames : frames) {
    std::vector<uint64_t>& times = record_times_ns.emplace_back();
    for (const rosbag::MessageInstance& frame : stream_frames) {
      times.push_back(frame.getTime().toNSec());
    }
  }
}

void RealSenseBagReader::Impl::OpenRos1Bag() {
  const BagContainerInfo container = ScanBagContainer(path);
  info.file_size_bytes = container.file_size;
  info.chunk_count = container.chunk_count;
  largest_chunk_bytes = container.largest_chunk_bytes;
  for (const auto& [kind, count] : container.chunks_by_compression) {
    info.compression += (info.compression.empty() ? "" : "+") + kind;
  }
  if (info.compression.empty()) info.compression = "none";

  try {
    locked_bag.Open(path.string(), rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    Fail("", std::string("cannot open as a ROS bag: ") + e.what());
  }

  std::vector<const rosbag::ConnectionInfo*> connections;
  std::set<std::string> topics;
  {
    rosbag::View all(bag());
    connections = all.getConnections();
  }
  for (const rosbag::ConnectionInfo* connection : connections) topics.insert(connection->topic);

  // File version (A.11).
  if (topics.count("/FILE_VERSION")) {
    Fail("/FILE_VERSION", "legacy RealSense file format (version 1, 2017) is not supported");
  }
  if (!topics.count("/file_version")) {
    // A camera driver's images; a recording with the SDK's topics but no version is broken.
    const bool has_images =
        std::any_of(connections.begin(), connections.end(), [](const rosbag::ConnectionInfo* c) {
          return c->datatype == "sensor_msgs/Image" || c->datatype == "sensor_msgs/CompressedImage";
        });
    const bool has_sdk_topics =
        std::any_of(topics.begin(), topics.end(),
                    [](const std::string& topic) { return topic.rfind("/device_0/", 0) == 0; });
    if (has_images && !has_sdk_topics) {
      OpenRos1Camera(connections);
      return;
    }
    Fail("", has_sdk_topics
                 ? "no /file_version topic: the SDK's topics, but not a RealSense SDK recording"
                 : "no /file_version topic and no image topic (sensor_msgs/Image or "
                   "CompressedImage): a ROS bag, but not a "
                   "RealSense SDK recording nor a camera driver's");
  }
  const auto versions = ReadTopic<std_msgs::UInt32>("/file_version");
  if (versions.size() != 1) Fail("/file_version", "expected one message");
  info.file_version = versions[0].second->data;
  if (info.file_version < 2 || info.file_version > 4) {
    Fail("/file_version", "unsupported RealSense file version " +
                              std::to_string(info.file_version) + " (2-4 are supported)");
  }

  // Device and sensor info (A.7).
  if (topics.count("/device_0/info")) {
    for (const auto& [time, kv] : ReadTopic<diagnostic_msgs::KeyValue>("/device_0/info")) {
      info.device.all[kv->key] = kv->value;
    }
  }
  auto device_value = [&](const char* key) {
    const auto it = info.device.all.find(key);
    return it == info.device.all.end() ? std::string() : it->second;
  };
  info.device.name = device_value("Name");
  info.device.serial_number = device_value("Serial Number");
  info.device.product_id = device_value("Product Id");
  info.device.firmware_version = device_value("Firmware Version");

  static const std::regex kSensorInfo(R"(/device_0/sensor_(\d+)/info)");
  static const std::regex kOptionValue(R"(/device_0/sensor_(\d+)/option/(.+)/value)");
  static const std::regex kProperty(R"(/device_0/sensor_(\d+)/property)");
  static const std::regex kPostProcessing(R"(/device_0/sensor_(\d+)/post_processing)");
  for (const std::string& topic : topics) {
    std::smatch match;
    if (std::regex_match(topic, match, kSensorInfo)) {
      const int sensor = std::stoi(match[1]);
      for (const auto& [time, kv] : ReadTopic<diagnostic_msgs::KeyValue>(topic)) {
        if (kv->key == "Name") info.sensor_names[sensor] = kv->value;
      }
    } else if (std::regex_match(topic, match, kOptionValue)) {
      const int sensor = std::stoi(match[1]);
      const std::string name = OptionNameWithSpaces(match[2]);
      const auto values = ReadTopic<std_msgs::Float32>(topic);
      if (values.empty()) continue;
      info.options[sensor][name] = values.front().second->data;
      if (name == "Depth Units") {
        for (const auto& [time, value] : values) {
          depth_units_option.emplace_back(time.toNSec(), value->data);
        }
      }
    } else if (std::regex_match(topic, match, kProperty)) {
      // File version 2 stored options as KeyValue properties.
      const int sensor = std::stoi(match[1]);
      for (const auto& [time, kv] : ReadTopic<diagnostic_msgs::KeyValue>(topic)) {
        char* end = nullptr;
        const float value = std::strtof(kv->value.c_str(), &end);
        if (end == kv->value.c_str()) continue;
        const std::string name = OptionNameWithSpaces(kv->key);
        info.options[sensor][name] = value;
        if (name == "Depth Units") depth_units_option.emplace_back(time.toNSec(), value);
      }
    } else if (std::regex_match(topic, match, kPostProcessing)) {
      for (const auto& [time, text] : ReadTopic<std_msgs::String>(topic)) {
        info.post_processing.push_back(text->data);
      }
    }
  }
  std::sort(depth_units_option.begin(), depth_units_option.end());

  ReadStreams(connections);

  // Depth units of the recording: the first depth frame's trailer, else the option, else 1 mm.
  if (depth_stream >= 0 && !frames[depth_stream].empty()) {
    const auto image = Instantiate<RsImage>(frames[depth_stream].front(),
                                            info.streams[depth_stream].data_topic + " frame 0");
    if (image->has_depth_units && image->depth_units > 0 && std::isfinite(image->depth_units)) {
      info.depth_units_m = image->depth_units;
      info.depth_units_source = "trailer";
    } else if (!depth_units_option.empty()) {
      info.depth_units_m = depth_units_option.front().second;
      info.depth_units_source = "option";
    } else {
      info.depth_units_m = 0.001;
      info.depth_units_source = "default";
      info.warnings.push_back(
          "no depth units in the images or the Depth Units option: assuming 0.001 m");
    }
    if (!(info.depth_units_m > 0) || !std::isfinite(info.depth_units_m)) {
      Fail(info.streams[depth_stream].topic, "depth units must be positive");
    }
  }

  double first = INFINITY, last = -INFINITY;
  for (const BagStreamInfo& stream : info.streams) {
    if (stream.frame_count == 0) continue;
    first = std::min(first, stream.first_record_time_s);
    last = std::max(last, stream.last_record_time_s);
  }
  info.duration_s = std::isfinite(first) ? last - first : 0;

  if (options.require_depth_and_color) {
    if (depth_stream < 0) Fail("", "no depth stream (no /device_0/sensor_*/Depth_*/info topic)");
    if (color_stream < 0) Fail("", "no colour stream (no /device_0/sensor_*/Color_*/info topic)");
    if (frames[depth_stream].empty()) {
      Fail(info.streams[depth_stream].data_topic, "the depth stream has no frames");
    }
    if (frames[color_stream].empty()) {
      Fail(info.streams[color_stream].data_topic, "the colour stream has no frames");
    }
  } else if (info.streams.empty()) {
    Fail("", "no video stream");
  }
}

void RealSenseBagReader::Impl::ReadStreams(
    const std::vector<const rosbag::ConnectionInfo*>& connections) {
  static const std::regex kStreamInfo(R"(/device_0/sensor_(\d+)/([A-Za-z]+)_(\d+)/info)");
  std::map<std::string, const rosbag::ConnectionInfo*> by_topic;
  for (const rosbag::ConnectionInfo* connection : connections)
    by_topic[connection->topic] = connection;

  for (const auto& [topic, connection] : by_topic) {
    std::smatch match;
    if (!std::regex_match(topic, match, kStreamInfo)) continue;
    if (connection->datatype != "realsense_msgs/StreamInfo") continue;
    BagStreamInfo stream;
    const std::string type_name = match[2];
    if (type_name == "Depth") {
      stream.type = StreamType::kDepth;
    } else if (type_name == "Color") {
      stream.type = StreamType::kColor;
    } else if (type_name == "Infrared") {
      stream.type = StreamType::kInfrared;
    } else {
      info.warnings.push_back("stream " + type_name + "_" + std::string(match[3]) +
                              " is not a depth, colour or infrared stream: ignored");
      continue;
    }
    stream.sensor_index = std::stoi(match[1]);
    stream.index = std::stoi(match[3]);
    stream.topic = topic.substr(0, topic.size() - std::string("/info").size());

    const auto stream_infos = ReadTopic<RsStreamInfo>(topic);
    if (stream_infos.empty()) Fail(topic, "stream info topic has no message");
    const RsStreamInfo& stream_info = *stream_infos.front().second;
    const std::optional<PixelFormat> format = PixelFormatFromEncoding(stream_info.encoding);
    if (!format) Fail(topic, "unknown encoding '" + stream_info.encoding + "'");
    stream.format = *format;
    stream.fps = static_cast<int>(stream_info.fps);
    stream.is_recommended = stream_info.is_recommended != 0;

    const std::string camera_info_topic = stream.topic + "/info/camera_info";
    if (!by_topic.count(camera_info_topic)) {
      Fail(camera_info_topic, "missing: the stream has no camera_info (intrinsics)");
    }
    const auto camera_infos = ReadTopic<sensor_msgs::CameraInfo>(camera_info_topic);
    if (camera_infos.empty()) Fail(camera_info_topic, "camera_info topic has no message");
    const sensor_msgs::CameraInfo& camera_info = *camera_infos.front().second;
    Intrinsics& intrinsics = stream.intrinsics;
    intrinsics.width = static_cast<int>(camera_info.width);
    intrinsics.height = static_cast<int>(camera_info.height);
    intrinsics.fx = camera_info.K[0];
    intrinsics.fy = camera_info.K[4];
    intrinsics.cx = camera_info.K[2];
    intrinsics.cy = camera_info.K[5];
    const std::optional<DistortionModel> model = ParseDistortionModel(camera_info.distortion_model);
    if (!model) {
      info.warnings.push_back(camera_info_topic + ": distortion model '" +
                              camera_info.distortion_model + "' is not supported: using none");
    }
    intrinsics.model = model.value_or(DistortionModel::kNone);
    const size_t lens_coefficients = LensCoefficientCount(intrinsics.model);
    for (size_t i = 0; i < std::min(lens_coefficients, camera_info.D.size()); ++i) {
      intrinsics.coeffs[i] = camera_info.D[i];
    }
    std::string why;
    if (!intrinsics.IsValid(&why)) Fail(camera_info_topic, "invalid intrinsics: " + why);
    if ((stream.format == PixelFormat::kYuyv || stream.format == PixelFormat::kUyvy) &&
        intrinsics.width % 2 != 0) {
      Fail(camera_info_topic, "a " + std::string(PixelFormatName(stream.format)) +
                                  " stream must have an even width (two pixels share their "
                                  "chroma), not " +
                                  std::to_string(intrinsics.width));
    }

    // Extrinsics: exactly one tf/<group> (A.9).
    std::vector<std::string> tf_topics;
    for (const auto& [other, unused] : by_topic) {
      if (other.rfind(stream.topic + "/tf/", 0) == 0) tf_topics.push_back(other);
    }
    if (tf_topics.empty()) {
      if (stream.type != StreamType::kDepth) {
        info.warnings.push_back(stream.topic + ": no tf extrinsics: assuming identity");
      }
    } else {
      if (tf_topics.size() > 1) {
        info.warnings.push_back(stream.topic + ": several tf groups: using " + tf_topics.front());
      }
      const auto transforms = ReadTopic<geometry_msgs::Transform>(tf_topics.front());
      if (transforms.empty()) Fail(tf_topics.front(), "tf topic has no message");
      try {
        stream.stream_from_reference = internal::FromRosTransform(*transforms.front().second);
      } catch (const std::invalid_argument& e) {
        Fail(tf_topics.front(), e.what());
      }
    }

    std::vector<rosbag::MessageInstance> stream_frames;
    stream.data_topic = stream.topic + "/image/data";
    stream.camera_info_topic = camera_info_topic;
    const std::string& data_topic = stream.data_topic;
    if (by_topic.count(data_topic)) {
      rosbag::View view(bag(), rosbag::TopicQuery(data_topic));
      for (const rosbag::MessageInstance& instance : view) stream_frames.push_back(instance);
    }
    stream.frame_count = stream_frames.size();
    if (!stream_frames.empty()) {
      stream.first_record_time_s = ToSeconds(stream_frames.front().getTime());
      stream.last_record_time_s = ToSeconds(stream_frames.back().getTime());
    }

    const int position = static_cast<int>(info.streams.size());
    if (stream.type == StreamType::kDepth &&
        (depth_stream < 0 || stream.index < info.streams[depth_stream].index)) {
      depth_stream = position;
    }
    if (stream.type == StreamType::kColor &&
        (color_stream < 0 || stream.index < info.streams[color_stream].index)) {
      color_stream = position;
    }
    info.streams.push_back(stream);
    frames.push_back(std::move(stream_frames));
  }
}

// A ROS 1 camera driver's recording (ros_camera_bag.h), read through the bag library.
void RealSenseBagReader::Impl::OpenRos1Camera(
    const std::vector<const rosbag::ConnectionInfo*>& connections) {
  info.layout = "ros";
  RosTopicAccess access;
  for (const rosbag::ConnectionInfo* connection : connections) {
    access.types[connection->topic] = connection->datatype;
  }
  auto messages_of = [this](const std::string& topic) {
    std::vector<rosbag::MessageInstance> messages;
    rosbag::View view(bag(), rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& instance : view) messages.push_back(instance);
    return messages;
  };
  access.record_times_ns = [&](const std::string& topic) {
    std::vector<uint64_t> times;
    for (const rosbag::MessageInstance& instance : messages_of(topic)) {
      times.push_back(instance.getTime().toNSec());
    }
    return times;
  };
  access.read_tf = [&](const std::string& topic) {
    std::vector<tf2_msgs::TFMessage> messages;
    for (const auto& [time, message] : ReadTopic<tf2_msgs::TFMessage>(topic)) {
      messages.push_back(*message);
    }
    return messages;
  };
  access.first_image_header = [&](const std::string& topic) {
    rosbag::View view(bag(), rosbag::TopicQuery(topic));
    return *Instantiate<internal::RsImageHeader>(*view.begin(), topic + " frame 0");
  };
  access.first_compressed_image = [&](const std::string& topic) {
    rosbag::View view(bag(), rosbag::TopicQuery(topic));
    return *Instantiate<internal::RsCompressedImage>(*view.begin(), topic + " frame 0");
  };
  // The first camera_info only: a driver publishes one beside every frame, in the chunks of the
  // images, and decoding them all would decompress the whole recording once more.
  access.first_camera_info =
      [&](const std::string& topic) -> std::optional<sensor_msgs::CameraInfo> {
    rosbag::View view(bag(), rosbag::TopicQuery(topic));
    if (view.begin() == view.end()) return std::nullopt;
    return *Instantiate<sensor_msgs::CameraInfo>(*view.begin(), topic);
  };
  const auto [depth_topic, color_topic] = OpenRosCamera(access);
  frames.clear();  // rosbag::MessageInstance can be copied, not assigned
  frames.push_back(messages_of(depth_topic));
  frames.push_back(messages_of(color_topic));
}

// A ROS 2 camera driver's recording: rosbag2's storage (rosbag2.h), its messages in CDR.
void RealSenseBagReader::Impl::OpenRos2Camera() {
  info.layout = "ros2";
  ros2 = std::make_unique<Rosbag2Recording>(path);
  info.storage = ros2->storage_id();
  info.compression = ros2->compression();
  info.file_size_bytes = ros2->file_size_bytes();
  for (const std::string& warning : ros2->warnings()) info.warnings.push_back(warning);

  RosTopicAccess access;
  std::map<std::string, std::vector<const Rosbag2Recording::Message*>> by_topic;
  for (const Rosbag2Topic& topic : ros2->topics()) {
    if (topic.serialization_format != "cdr") {
      info.warnings.push_back(topic.name + " is serialized as " + topic.serialization_format +
                              ", not cdr: ignored");
      continue;
    }
    // "sensor_msgs/msg/Image" -> "sensor_msgs/Image", the spelling the ROS 1 layout shares.
    std::string type = topic.type;
    const size_t msg = type.find("/msg/");
    if (msg != std::string::npos) type.erase(msg, 4);
    access.types[topic.name] = type;
    by_topic[topic.name];
  }
  for (const Rosbag2Recording::Message& message : ros2->messages()) {
    const auto it = by_topic.find(ros2->topics()[message.topic].name);
    if (it != by_topic.end()) it->second.push_back(&message);
  }
  // Decodes one message, turning a malformed one into an InputError naming the topic.
  auto decode = [this](const Rosbag2Recording::Message& message, const std::string& what,
                       const auto& decoder) {
    const std::vector<uint8_t> bytes = ros2->Read(message);
    try {
      return decoder(bytes.data(), bytes.size());
    } catch (const internal::MessageFormatError& e) {
      Fail(what, e.what());
    }
  };
  access.record_times_ns = [&](const std::string& topic) {
    std::vector<uint64_t> times;
    for (const Rosbag2Recording::Message* message : by_topic[topic]) {
      times.push_back(message->record_time_ns);
    }
    return times;
  };
  access.read_tf = [&](const std::string& topic) {
    std::vector<tf2_msgs::TFMessage> messages;
    for (const Rosbag2Recording::Message* message : by_topic[topic]) {
      messages.push_back(decode(*message, topic, internal::DecodeRos2TfMessage));
    }
    return messages;
  };
  access.first_image_header = [&](const std::string& topic) {
    const internal::RsImage image =
        decode(*by_topic[topic].front(), topic + " frame 0", [](const uint8_t* data, size_t size) {
          return internal::DecodeRos2Image(data, size, /*header_only=*/true);
        });
    internal::RsImageHeader header;
    header.frame_id = image.frame_id;
    header.height = image.height;
    header.width = image.width;
    header.encoding = image.encoding;
    return header;
  };
  access.first_compressed_image = [&](const std::string& topic) {
    return decode(*by_topic[topic].front(), topic + " frame 0",
                  internal::DecodeRos2CompressedImage);
  };
  access.first_camera_info =
      [&](const std::string& topic) -> std::optional<sensor_msgs::CameraInfo> {
    const auto& messages = by_topic[topic];
    if (messages.empty()) return std::nullopt;
    return decode(*messages.front(), topic, internal::DecodeRos2CameraInfo);
  };
  const auto [depth_topic, color_topic] = OpenRosCamera(access);
  ros2_frames = {by_topic[depth_topic], by_topic[color_topic]};
  for (const auto& stream_frames : ros2_frames) {
    std::vector<uint64_t>& times = record_times_ns.emplace_back();
    for (const Rosbag2Recording::Message* message : stream_frames) {
      times.push_back(message->record_time_ns);
    }
  }
}

// A camera driver's recording: its image topics, the frame tree, and the chosen colour and depth
// streams as the SDK layout's would be.
std::pair<std::string, std::string> RealSenseBagReader::Impl::OpenRosCamera(
    const RosTopicAccess& access) {
  const std::map<std::string, std::string>& types = access.types;
  // The frame tree: /tf first, so that /tf_static's edges replace what a dynamic broadcaster said.
  FrameTree& tree = tf_tree;
  for (const char* tf_topic : {"/tf", "/tf_static"}) {
    const auto it = types.find(tf_topic);
    if (it == types.end()) continue;
    if (it->second != "tf2_msgs/TFMessage") {
      info.warnings.push_back(std::string(tf_topic) + " has type " + it->second +
                              ", not tf2_msgs/TFMessage: ignored");
      continue;
    }
    const bool is_static = std::string(tf_topic) == "/tf_static";
    for (const tf2_msgs::TFMessage& message : access.read_tf(tf_topic)) {
      for (const geometry_msgs::TransformStamped& tf : message.transforms) {
        Rigid3d parent_from_child;
        try {
          parent_from_child = internal::FromRosTransform(tf.transform);
        } catch (const std::invalid_argument& e) {
          Fail(std::string(tf_topic) + " " + tf.header.frame_id + " -> " + tf.child_frame_id,
               e.what());
        }
        if (is_static) {
          tree.Add(tf.header.frame_id, tf.child_frame_id, parent_from_child);
        } else {
          tree.AddAt(tf.header.frame_id, tf.child_frame_id, parent_from_child,
                     tf.header.stamp.toSec());
        }
      }
    }
  }

  // Every image topic, described by its first message (an Image without decoding its pixels; a
  // CompressedImage decoded, which alone tells its size and channels). A compressed topic that
  // cannot be read is left out, with the reason kept for the error should nothing else serve.
  std::vector<RosImageTopic> images;
  std::vector<std::vector<uint64_t>> image_times_ns;
  struct Unreadable {
    std::string image_topic, topic, why;
    std::string Said() const { return topic + " (" + why + ")"; }
  };
  std::vector<Unreadable> unreadable;
  for (const auto& [topic, type] : types) {
    const bool compressed = type == "sensor_msgs/CompressedImage";
    if (type != "sensor_msgs/Image" && !compressed) continue;
    std::vector<uint64_t> times = access.record_times_ns(topic);
    if (times.empty()) continue;
    internal::RsImageHeader header;
    RosImageTopic image;
    image.topic = topic;
    image.image_topic = compressed ? internal::UncompressedTopicOf(topic) : topic;
    if (compressed) {
      try {
        const internal::RsCompressedImage message = access.first_compressed_image(topic);
        const internal::CompressedFormat format = internal::ParseCompressedFormat(message.format);
        const internal::RsImage decoded = internal::DecompressImage(message);
        header.frame_id = decoded.frame_id;
        header.width = decoded.width;
        header.height = decoded.height;
        header.encoding = decoded.encoding;
        image.compression = format.Describe();
        image.lossless = format.lossless();
      } catch (const internal::MessageFormatError& e) {
        unreadable.push_back({image.image_topic, topic, e.what()});
        continue;
      } catch (const InputError& e) {
        unreadable.push_back({image.image_topic, topic, e.reason()});
        continue;
      }
    } else {
      header = access.first_image_header(topic);
    }
    const std::string info_topic = RosCameraInfoTopicFor(image.image_topic);
    const auto info_type = types.find(info_topic);
    if (info_type != types.end() && info_type->second == "sensor_msgs/CameraInfo") {
      image.camera_info_topic = info_topic;
    }
    image.encoding = header.encoding;
    image.frame_id = RosFrameName(header.frame_id);
    image.width = static_cast<int>(header.width);
    image.height = static_cast<int>(header.height);
    image.frames = times.size();
    images.push_back(image);
    image_times_ns.push_back(std::move(times));
  }
  RosCameraTopics chosen;
  try {
    chosen =
        ChooseRosCameraTopics(images, path, [&](const std::string& from, const std::string& to) {
          return tree.Lookup(to, from).has_value();
        });
  } catch (const InputError& e) {
    if (unreadable.empty()) throw;
    std::string list;
    for (const Unreadable& topic : unreadable) list += (list.empty() ? "" : "; ") + topic.Said();
    Fail("", e.reason() + "; compressed image topics not read: " + list);
  }
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string read_as = static_cast<int>(i) == chosen.color   ? "colour"
                                : static_cast<int>(i) == chosen.depth ? "depth"
                                                                      : "";
    info.image_topics.push_back({images[i], read_as, chosen.not_read_because[i]});
  }
  for (const Unreadable& unread : unreadable) {
    BagImageTopic& topic = info.image_topics.emplace_back();
    topic.image.topic = unread.topic;
    topic.image.image_topic = unread.image_topic;
    topic.not_read_because = "unreadable: " + unread.why;
  }
  std::sort(
      info.image_topics.begin(), info.image_topics.end(),
      [](const BagImageTopic& a, const BagImageTopic& b) { return a.image.topic < b.image.topic; });
  // Said of the images not read some other way only.
  for (const Unreadable& unread : unreadable) {
    if (unread.image_topic != images[static_cast<size_t>(chosen.color)].image_topic &&
        unread.image_topic != images[static_cast<size_t>(chosen.depth)].image_topic) {
      info.warnings.push_back("compressed image topic not read: " + unread.Said());
    }
  }
  info.depth_aligned_to_color = chosen.depth_aligned_to_color;

  auto make_stream = [&](int position, StreamType type) {
    const RosImageTopic& image = images[static_cast<size_t>(position)];
    BagStreamInfo stream;
    stream.type = type;
    stream.index = 0;
    stream.sensor_index = type == StreamType::kColor ? 1 : 0;
    stream.topic = image.topic;
    stream.data_topic = image.topic;
    stream.camera_info_topic = image.camera_info_topic;
    stream.compression = image.compression;
    if (!image.lossless) {
      info.warnings.push_back(
          image.topic + ": the colour was recorded as " + image.compression +
          ": its artefacts can move the corners this tool measures a little (README, compressed "
          "image topics); record image_raw or PNG for exact pixels");
    }
    const std::optional<PixelFormat> format = StreamFormat(type, image.encoding);
    if (!format) Fail(image.topic, "unknown encoding '" + image.encoding + "'");
    stream.format = *format;

    const std::optional<sensor_msgs::CameraInfo> first_info =
        access.first_camera_info(image.camera_info_topic);
    if (!first_info) Fail(image.camera_info_topic, "camera_info topic has no message");
    const sensor_msgs::CameraInfo& camera_info = *first_info;
    const std::string& what = image.camera_info_topic;
    if (camera_info.K[0] == 0) Fail(what, "the camera is not calibrated (K is zero)");
    if (camera_info.binning_x > 1 || camera_info.binning_y > 1 || camera_info.roi.width > 0 ||
        camera_info.roi.height > 0) {
      Fail(what, "binning or a region of interest is not supported");
    }
    Intrinsics& intrinsics = stream.intrinsics;
    intrinsics.width = static_cast<int>(camera_info.width);
    intrinsics.height = static_cast<int>(camera_info.height);
    intrinsics.fx = camera_info.K[0];
    intrinsics.fy = camera_info.K[4];
    intrinsics.cx = camera_info.K[2];
    intrinsics.cy = camera_info.K[5];
    // plumb_bob is OpenCV's model, k1 k2 p1 p2 k3; rational_polynomial adds k4 k5 k6 (and is
    // plumb_bob when they are zero). Longer D vectors (OpenCV's thin-prism and tilt terms) are
    // read only when those terms are zero.
    const std::vector<double>& d = camera_info.D;
    auto zero_from = [&](size_t first) {
      return std::all_of(d.begin() + std::min(first, d.size()), d.end(),
                         [](double c) { return c == 0; });
    };
    const std::string& model = camera_info.distortion_model;
    if (zero_from(0)) {
      intrinsics.model = DistortionModel::kNone;
    } else if ((model == "plumb_bob" && d.size() <= 5) ||
               (model == "rational_polynomial" && zero_from(5))) {
      intrinsics.model = DistortionModel::kBrownConrady;
      for (size_t i = 0; i < std::min<size_t>(5, d.size()); ++i) intrinsics.coeffs[i] = d[i];
    } else if (model == "rational_polynomial" && zero_from(kLensCoefficients)) {
      intrinsics.model = DistortionModel::kRationalPolynomial;
      for (size_t i = 0; i < std::min<size_t>(kLensCoefficients, d.size()); ++i) {
        intrinsics.coeffs[i] = d[i];
      }
    } else {
      Fail(what, "distortion model '" + model + "' with " + std::to_string(d.size()) +
                     " coefficients is not supported (plumb_bob with up to 5 and "
                     "rational_polynomial with up to 8 are)");
    }
    std::string why;
    if (!intrinsics.IsValid(&why)) Fail(what, "invalid intrinsics: " + why);
    if (image.width != intrinsics.width || image.height != intrinsics.height) {
      Fail(image.topic, "image is " + std::to_string(image.width) + "x" +
                            std::to_string(image.height) + " but camera_info says " +
                            std::to_string(intrinsics.width) + "x" +
                            std::to_string(intrinsics.height));
    }
    const std::vector<uint64_t>& times = image_times_ns[static_cast<size_t>(position)];
    stream.frame_count = times.size();
    stream.first_record_time_s = times.front() * 1e-9;
    stream.last_record_time_s = times.back() * 1e-9;
    // A driver's bag states no rate: the recorded one, rounded.
    const double span_s = stream.last_record_time_s - stream.first_record_time_s;
    if (times.size() > 1 && span_s > 0) {
      stream.fps = static_cast<int>(std::lround((times.size() - 1) / span_s));
    }
    stream.is_recommended = true;
    return stream;
  };

  BagStreamInfo depth = make_stream(chosen.depth, StreamType::kDepth);
  BagStreamInfo color = make_stream(chosen.color, StreamType::kColor);
  const std::string& depth_frame = images[static_cast<size_t>(chosen.depth)].frame_id;
  const std::string& color_frame = images[static_cast<size_t>(chosen.color)].frame_id;
  if (chosen.depth_aligned_to_color) {
    if (depth.intrinsics.width != color.intrinsics.width ||
        depth.intrinsics.height != color.intrinsics.height) {
      Fail(depth.topic, "depth in the colour frame '" + color_frame + "' is " +
                            std::to_string(depth.intrinsics.width) + "x" +
                            std::to_string(depth.intrinsics.height) + ", the colour " +
                            std::to_string(color.intrinsics.width) + "x" +
                            std::to_string(color.intrinsics.height));
    }
    info.extrinsics_source = "aligned: depth is in the colour frame " + color_frame;
  } else {
    // stream_from_reference with the depth stream as the reference, as on a D400.
    color.stream_from_reference = *tree.Lookup(color_frame, depth_frame);
    info.extrinsics_source = "tf: " + depth_frame + " -> " + color_frame;
  }

  // The stereo baseline: infra1 to infra2, preferring the pair that shares the depth frame's
  // prefix ("camera_" of camera_depth_optical_frame).
  const std::string kInfra1 = "infra1_optical_frame", kInfra2 = "infra2_optical_frame";
  std::vector<std::string> infra1 = tree.FramesEndingWith(kInfra1);
  std::stable_partition(infra1.begin(), infra1.end(), [&](const std::string& left) {
    const std::string prefix = left.substr(0, left.size() - kInfra1.size());
    return !prefix.empty() && depth_frame.rfind(prefix, 0) == 0;
  });
  for (const std::string& left : infra1) {
    const std::string right = left.substr(0, left.size() - kInfra1.size()) + kInfra2;
    const std::optional<Rigid3d> left_from_right = tree.Lookup(left, right);
    if (!left_from_right) continue;
    ros_stereo_baseline_m = left_from_right->translation.norm();
    info.baseline_source = "tf: " + left + " -> " + right;
    break;
  }
  if (!(ros_stereo_baseline_m > 0)) {
    info.warnings.push_back(
        "no infra1 and infra2 optical frames in /tf_static: the stereo baseline is unknown, so "
        "the depth filters (which work on disparity) cannot run");
  }

  info.depth_units_m = 0.001;
  info.depth_units_source =
      images[static_cast<size_t>(chosen.depth)].encoding == internal::kFloatDepthEncoding
          ? "rep118_metres"
          : "rep118";
  info.streams = {depth, color};
  depth_stream = 0;
  color_stream = 1;
  info.duration_s = std::max(depth.last_record_time_s, color.last_record_time_s) -
                    std::min(depth.first_record_time_s, color.first_record_time_s);
  return {depth.topic, color.topic};
}

double RealSenseBagReader::Impl::DepthUnitsAt(uint64_t record_time_ns, const RsImage& image) const {
  if (image.has_depth_units && image.depth_units > 0 && std::isfinite(image.depth_units)) {
    return image.depth_units;
  }
  // The last option value at or before the frame (A.5 reading rule).
  double units = 0;
  for (const auto& [time, value] : depth_units_option) {
    if (time > record_time_ns) break;
    units = value;
  }
  if (units > 0) return units;
  return info.depth_units_m;
}

VideoFrame RealSenseBagReader::Impl::Decode(size_t stream_position, size_t k) const {
  const BagStreamInfo& stream = info.streams[stream_position];
  if (k >= record_times_ns[stream_position].size()) {
    throw std::out_of_range(stream.Name() + " has " + std::to_string(stream.frame_count) +
                            " frames, asked for frame " + std::to_string(k));
  }
  const std::string what = stream.data_topic + " frame " + std::to_string(k);
  // The bag library shares one file handle and chunk cache; rosbag2's storages lock themselves.
  std::unique_lock<std::mutex> lock(mutex, std::defer_lock);
  RsImage image;
  const bool compressed = !stream.compression.empty();
  internal::RsCompressedImage message;
  if (ros2) {
    const std::vector<uint8_t> bytes = ros2->Read(*ros2_frames[stream_position][k]);
    try {
      if (compressed) {
        message = internal::DecodeRos2CompressedImage(bytes.data(), bytes.size());
      } else {
        image = internal::DecodeRos2Image(bytes.data(), bytes.size());
      }
    } catch (const internal::MessageFormatError& e) {
      Fail(what, e.what());
    }
  } else {
    lock.lock();
    if (compressed) {
      message =
          std::move(*Instantiate<internal::RsCompressedImage>(frames[stream_position][k], what));
    } else {
      image = std::move(*Instantiate<RsImage>(frames[stream_position][k], what));
    }
    if (compressed) lock.unlock();  // the SDK layout's metadata below still reads the bag
  }
  if (!compressed && stream.type == StreamType::kDepth &&
      image.encoding == internal::kFloatDepthEncoding) {
    internal::FloatDepthToMillimetres(&image);
  }
  if (compressed) {
    // Decoded outside the bag's lock: PNG and JPEG cost more than reading the message.
    try {
      image = internal::DecompressImage(message, static_cast<uint32_t>(stream.intrinsics.width),
                                        static_cast<uint32_t>(stream.intrinsics.height));
    } catch (const internal::MessageFormatError& e) {
      Fail(what, e.what());
    }
  }
  const std::optional<PixelFormat> format = StreamFormat(stream.type, image.encoding);
  if (format != stream.format) {
    Fail(what, "encoding '" + image.encoding + "' differs from the stream's '" +
                   std::string(PixelFormatEncoding(stream.format)) + "'");
  }
  if (static_cast<int>(image.width) != stream.intrinsics.width ||
      static_cast<int>(image.height) != stream.intrinsics.height) {
    Fail(what, "image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                   " but camera_info says " + std::to_string(stream.intrinsics.width) + "x" +
                   std::to_string(stream.intrinsics.height));
  }
  VideoFrame frame;
  frame.data = image.pixels;
  frame.format = *format;
  frame.stamp.frame_number = image.seq;
  frame.stamp.timestamp_ms = image.stamp_sec * 1e3 + image.stamp_nsec * 1e-6;
  frame.record_time_ns = record_times_ns[stream_position][k];
  if (stream.type == StreamType::kDepth) {
    frame.depth_units_m = DepthUnitsAt(frame.record_time_ns, image);
  }
  if (options.read_metadata && info.layout == "realsense") {
    const std::string metadata_topic = stream.topic + "/image/metadata";
    const ros::Time time = frames[stream_position][k].getTime();
    rosbag::View view(bag(), rosbag::TopicQuery(metadata_topic), time, time);
    for (const rosbag::MessageInstance& entry : view) {
      const auto kv = Instantiate<diagnostic_msgs::KeyValue>(entry, metadata_topic);
      frame.metadata[kv->key] = kv->value;
    }
  }
  return frame;
}

RealSenseBagReader::RealSenseBagReader(const fs::path& path, BagReaderOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->options = options;
  impl_->Open();
}

RealSenseBagReader::~RealSenseBagReader() = default;
RealSenseBagReader::RealSenseBagReader(RealSenseBagReader&&) noexcept = default;
RealSenseBagReader& RealSenseBagReader::operator=(RealSenseBagReader&&) noexcept = default;

const fs::path& RealSenseBagReader::path() const { return impl_->path; }
const BagInfo& RealSenseBagReader::info() const { return impl_->info; }

const BagStreamInfo* RealSenseBagReader::FindStream(StreamType type) const {
  const int position = type == StreamType::kDepth   ? impl_->depth_stream
                       : type == StreamType::kColor ? impl_->color_stream
                                                    : -1;
  if (position >= 0) return &impl_->info.streams[position];
  for (const BagStreamInfo& stream : impl_->info.streams) {
    if (stream.type == type) return &stream;
  }
  return nullptr;
}

VideoFrame RealSenseBagReader::ReadFrame(const BagStreamInfo& stream, size_t k) const {
  const auto& streams = impl_->info.streams;
  THROW_CHECK(&stream >= streams.data() && &stream < streams.data() + streams.size())
      << "stream does not belong to this reader";
  return impl_->Decode(static_cast<size_t>(&stream - streams.data()), k);
}

size_t RealSenseBagReader::FrameSetCount() const {
  // A frameset pairs a depth frame with a colour frame: none without a colour frame (a stream
  // whose frames were all lost).
  if (impl_->depth_stream < 0 || impl_->color_stream < 0 ||
      impl_->record_times_ns[impl_->color_stream].empty()) {
    return 0;
  }
  return impl_->record_times_ns[impl_->depth_stream].size();
}

namespace {

DepthImage ToDepthImage(const VideoFrame& frame) {
  DepthImage depth;
  depth.data = frame.data;
  depth.depth_units_m = frame.depth_units_m;
  depth.stamp = frame.stamp;
  return depth;
}

}  // namespace

DepthImage RealSenseBagReader::ReadDepthFrame(size_t k) const {
  THROW_CHECK(impl_->depth_stream >= 0) << "no depth stream";
  const size_t count = impl_->record_times_ns[impl_->depth_stream].size();
  if (k >= count) {
    throw std::out_of_range("recording has " + std::to_string(count) + " framesets, asked for " +
                            std::to_string(k));
  }
  return ToDepthImage(impl_->Decode(impl_->depth_stream, k));
}

RealSenseBagReader::FrameSet RealSenseBagReader::ReadFrameSet(size_t k) const {
  THROW_CHECK(impl_->depth_stream >= 0 && impl_->color_stream >= 0)
      << "framesets need a depth and a colour stream";
  const std::vector<uint64_t>& depth_frames = impl_->record_times_ns[impl_->depth_stream];
  const std::vector<uint64_t>& color_frames = impl_->record_times_ns[impl_->color_stream];
  if (k >= FrameSetCount()) {
    throw std::out_of_range("recording has " + std::to_string(FrameSetCount()) +
                            " framesets, asked for " + std::to_string(k));
  }
  // Nearest colour frame in record time: binary search over the time-ordered colour frames.
  const uint64_t t = depth_frames[k];
  const auto later = std::lower_bound(color_frames.begin(), color_frames.end(), t);
  size_t color_index = static_cast<size_t>(later - color_frames.begin());
  if (color_index == color_frames.size() ||
      (color_index > 0 && t - color_frames[color_index - 1] < color_frames[color_index] - t)) {
    --color_index;
  }
  FrameSet set;
  set.depth_index = k;
  const VideoFrame depth = impl_->Decode(impl_->depth_stream, k);
  VideoFrame color = impl_->Decode(impl_->color_stream, color_index);
  auto stamp_gap_ms = [&](const VideoFrame& frame) {
    return std::abs(frame.stamp.timestamp_ms - depth.stamp.timestamp_ms);
  };
  // The SDK's syncer pairs frames by their timestamps; capture order only gives the first guess.
  // When that guess is more than half a colour frame period away in timestamp, the neighbours are
  // tried too (they cost a decode only then).
  const BagStreamInfo& color_stream = impl_->info.streams[impl_->color_stream];
  const double half_period_ms = color_stream.fps > 0 ? 500.0 / color_stream.fps : 0;
  if (stamp_gap_ms(color) > half_period_ms) {
    for (const size_t candidate : {color_index - 1, color_index + 1}) {
      if (candidate >= color_frames.size()) continue;  // also catches 0 - 1
      VideoFrame other = impl_->Decode(impl_->color_stream, candidate);
      if (stamp_gap_ms(other) < stamp_gap_ms(color)) {
        color = std::move(other);
        color_index = candidate;
      }
    }
  }
  set.color_index = color_index;
  set.gap_ms = stamp_gap_ms(color);
  set.frame.depth = ToDepthImage(depth);
  set.frame.color.stamp = color.stamp;
  switch (color.format) {
    case PixelFormat::kRgb8:
      set.frame.color.data = color.data;
      break;
    case PixelFormat::kBgr8:
      cv::cvtColor(color.data, set.frame.color.data, cv::COLOR_BGR2RGB);
      break;
    case PixelFormat::kRgba8:
      cv::cvtColor(color.data, set.frame.color.data, cv::COLOR_RGBA2RGB);
      break;
    case PixelFormat::kBgra8:
      cv::cvtColor(color.data, set.frame.color.data, cv::COLOR_BGRA2RGB);
      break;
    case PixelFormat::kY8:
      cv::cvtColor(color.data, set.frame.color.data, cv::COLOR_GRAY2RGB);
      break;
    // ITU-R BT.601 with video range (Y 16-235), as the SDK's own YUY2 conversion; OpenCV's needs
    // an even width, which 4:2:2 has.
    case PixelFormat::kYuyv:
      cv::cvtColor(color.data, set.frame.color.data, cv::COLOR_YUV2RGB_YUYV);
      break;
    case PixelFormat::kUyvy:
      cv::cvtColor(color.data, set.frame.color.data, cv::COLOR_YUV2RGB_UYVY);
      break;
    default:
      impl_->Fail(impl_->info.streams[impl_->color_stream].topic,
                  "colour stream format " + std::string(PixelFormatName(color.format)) +
                      " cannot be used as colour");
  }
  return set;
}

RgbdGeometry RealSenseBagReader::Geometry() const {
  const BagStreamInfo* depth = FindStream(StreamType::kDepth);
  const BagStreamInfo* color = FindStream(StreamType::kColor);
  THROW_CHECK(depth && color) << "geometry needs a depth and a colour stream";
  RgbdGeometry geometry;
  geometry.depth_intrinsics = depth->intrinsics;
  geometry.color_intrinsics = color->intrinsics;
  // A.9: T(a -> b) = T(ref -> b) * T(ref -> a)^-1.
  geometry.color_from_depth = color->stream_from_reference * depth->stream_from_reference.Inverse();
  if (impl_->IsDriverLayout()) {
    geometry.depth_aligned_to_color = impl_->info.depth_aligned_to_color;
    geometry.stereo_baseline_m = impl_->ros_stereo_baseline_m;
    return geometry;
  }
  const auto sensor = impl_->info.options.find(depth->sensor_index);
  if (sensor != impl_->info.options.end()) {
    const auto baseline = sensor->second.find("Stereo Baseline");
    if (baseline != sensor->second.end() && baseline->second != 0) {
      // The option is in millimetres; D400 tables store it negative, files positive.
      geometry.stereo_baseline_m = std::abs(baseline->second) * 1e-3;
    }
  }
  return geometry;
}

Rigid3d RealSenseBagReader::RecordedTransform(const std::string& target, const std::string& source,
                                              double timestamp_ms) const {
  if (!impl_->IsDriverLayout()) {
    impl_->Fail("", "an SDK recording holds no tf (a ROS camera driver's bag with /tf does)");
  }
  std::string why;
  const std::optional<Rigid3d> target_from_source =
      impl_->tf_tree.LookupAt(target, source, timestamp_ms * 1e-3, 0.1, &why);
  if (!target_from_source) impl_->Fail("/tf", "no " + target + " -> " + source + ": " + why);
  return *target_from_source;
}

// --- Writer --------------------------------------------------------------------------------------

namespace {

const ros::Time kStaticTime(0, 1);  // ros::TIME_MIN, where the SDK writes static information

struct WriterStream {
  StreamType type;
  int index;
  int sensor;
  PixelFormat format;
  Intrinsics intrinsics;
  Rigid3d stream_from_reference;
  int fps;
  std::string topic;
  uint64_t last_record_time_ns = 0;
  uint64_t frames = 0;
};

}  // namespace

struct RealSenseBagWriter::Impl {
  BagWriterOptions options;
  AtomicOutputPath output;
  LockedBag locked_bag;
  rosbag::Bag& bag() const { return locked_bag.get(); }
  std::vector<WriterStream> streams;
  bool static_written = false;
  bool closed = false;

  Impl(const fs::path& path, BagWriterOptions writer_options)
      : options(std::move(writer_options)), output(path) {}

  template <typename T>
  void Write(const std::string& topic, const ros::Time& time, const T& message) {
    try {
      bag().write(topic, time, message);
    } catch (const rosbag::BagException& e) {
      Fail(e);
    }
  }

  [[noreturn]] void Fail(const rosbag::BagException& e) const {
    internal::ThrowBagWriteError(output, e);
  }

  void WriteKeyValue(const std::string& topic, const ros::Time& time, const std::string& key,
                     const std::string& value) {
    diagnostic_msgs::KeyValue kv;
    kv.key = key;
    kv.value = value;
    Write(topic, time, kv);
  }

  void WriteOption(int sensor, const std::string& name, float value, const std::string& text) {
    const std::string prefix = "/device_0/sensor_" + std::to_string(sensor) + "/option/" + name;
    std_msgs::Float32 number;
    number.data = value;
    Write(prefix + "/value", kStaticTime, number);
    std_msgs::String description;
    description.data = text;
    Write(prefix + "/description", kStaticTime, description);
  }

  // Everything the SDK writes at TIME_MIN (A.13 steps 1-7).
  void WriteStatic() {
    std_msgs::UInt32 version;
    version.data = 4;
    Write("/file_version", kStaticTime, version);
    WriteKeyValue("/device_0/info", kStaticTime, "Name", options.device_name);
    WriteKeyValue("/device_0/info", kStaticTime, "Serial Number", options.serial_number);
    WriteKeyValue("/device_0/info", kStaticTime, "Firmware Version", options.firmware_version);
    WriteKeyValue("/device_0/info", kStaticTime, "Product Id", options.product_id);
    WriteKeyValue("/device_0/info", kStaticTime, "Product Line", "D400");
    WriteKeyValue("/device_0/sensor_0/info", kStaticTime, "Name", "Stereo Module");
    WriteKeyValue("/device_0/sensor_1/info", kStaticTime, "Name", "RGB Camera");
    WriteOption(0, "Depth_Units", static_cast<float>(options.depth_units_m),
                "Number of meters represented by a single depth unit");
    WriteOption(0, "Stereo_Baseline", static_cast<float>(options.stereo_baseline_mm),
                "Distance in mm between the stereo imagers");
    if (options.write_post_processing) {
      for (const char* block :
           {"Decimation Filter", "Threshold Filter", "Depth to Disparity", "Spatial Filter",
            "Temporal Filter", "Hole Filling Filter", "Disparity to Depth"}) {
        std_msgs::String name;
        name.data = block;
        Write("/device_0/sensor_0/post_processing", kStaticTime, name);
      }
    }
    for (const WriterStream& stream : streams) {
      RsStreamInfo stream_info;
      stream_info.fps = static_cast<uint32_t>(stream.fps);
      stream_info.encoding = std::string(PixelFormatEncoding(stream.format));
      stream_info.is_recommended = 1;
      Write(stream.topic + "/info", kStaticTime, stream_info);

      sensor_msgs::CameraInfo camera_info;  // header, R, P, binning and roi stay zero (A.5)
      camera_info.width = static_cast<uint32_t>(stream.intrinsics.width);
      camera_info.height = static_cast<uint32_t>(stream.intrinsics.height);
      camera_info.distortion_model = std::string(RealSenseDistortionName(stream.intrinsics.model));
      camera_info.D.assign(stream.intrinsics.coeffs.begin(), stream.intrinsics.coeffs.begin() + 5);
      camera_info.K = {stream.intrinsics.fx,
                       0,
                       stream.intrinsics.cx,
                       0,
                       stream.intrinsics.fy,
                       stream.intrinsics.cy,
                       0,
                       0,
                       1};
      Write(stream.topic + "/info/camera_info", kStaticTime, camera_info);

      Write(stream.topic + "/tf/0", kStaticTime,
            internal::ToRosTransform(stream.stream_from_reference));
    }
    static_written = true;
  }
};

RealSenseBagWriter::RealSenseBagWriter(const fs::path& path, BagWriterOptions options)
    : impl_(std::make_unique<Impl>(path, std::move(options))) {
  THROW_CHECK(impl_->options.depth_units_m > 0) << impl_->options.depth_units_m;
  try {
    impl_->locked_bag.Open(impl_->output.temp_path().string(), rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    impl_->Fail(e);
  }
  impl_->bag().setCompression(impl_->options.lz4 ? rosbag::compression::LZ4
                                                 : rosbag::compression::Uncompressed);
}

// An abandoned writer's bag is closed by LockedBag; its temporary file removed by AtomicOutputPath.
RealSenseBagWriter::~RealSenseBagWriter() = default;

int RealSenseBagWriter::AddStream(StreamType type, int index, PixelFormat format,
                                  const Intrinsics& intrinsics,
                                  const Rigid3d& stream_from_reference, int fps) {
  THROW_CHECK(!impl_->static_written) << "add every stream before the first frame";
  std::string why;
  THROW_CHECK(intrinsics.IsValid(&why)) << why;
  THROW_CHECK(intrinsics.model != DistortionModel::kRationalPolynomial)
      << "the RealSense SDK's format has no rational_polynomial lens model";
  THROW_CHECK(fps > 0) << fps;
  WriterStream stream{type,   index,      type == StreamType::kColor ? 1 : 0,
                      format, intrinsics, stream_from_reference,
                      fps,    "",         0,
                      0};
  stream.topic = "/device_0/sensor_" + std::to_string(stream.sensor) + "/" +
                 std::string(StreamTypeName(type)) + "_" + std::to_string(index);
  for (const WriterStream& other : impl_->streams) {
    THROW_CHECK(other.topic != stream.topic) << "stream " << stream.topic << " added twice";
  }
  impl_->streams.push_back(stream);
  return static_cast<int>(impl_->streams.size()) - 1;
}

void RealSenseBagWriter::WriteFrame(int stream_handle, const cv::Mat& data, const FrameStamp& stamp,
                                    uint64_t record_time_ns) {
  THROW_CHECK(!impl_->closed) << "writer is closed";
  THROW_CHECK(stream_handle >= 0 && stream_handle < static_cast<int>(impl_->streams.size()));
  WriterStream& stream = impl_->streams[stream_handle];
  THROW_CHECK(data.type() == PixelFormatCvType(stream.format))
      << stream.topic << ": frame type " << data.type() << " does not match the stream's format";
  THROW_CHECK(data.cols == stream.intrinsics.width && data.rows == stream.intrinsics.height)
      << stream.topic << ": frame is " << data.cols << "x" << data.rows;
  THROW_CHECK(record_time_ns >= 1 && record_time_ns > stream.last_record_time_ns)
      << stream.topic << ": record times must increase and be >= 1 ns";
  if (!impl_->static_written) impl_->WriteStatic();

  RsImage image;
  image.seq = static_cast<uint32_t>(stamp.frame_number);
  const ros::Time header_stamp = internal::RosTimeFromMs(stamp.timestamp_ms);
  image.stamp_sec = header_stamp.sec;
  image.stamp_nsec = header_stamp.nsec;
  image.frame_id = "1";  // SDK >= 2.49: the depth-units trailer follows the pixels
  image.width = static_cast<uint32_t>(data.cols);
  image.height = static_cast<uint32_t>(data.rows);
  image.encoding = std::string(PixelFormatEncoding(stream.format));
  image.step = static_cast<uint32_t>(data.cols * data.elemSize());
  image.pixels = data;
  image.depth_units =
      stream.type == StreamType::kDepth ? static_cast<float>(impl_->options.depth_units_m) : 0.0f;
  ros::Time time;
  time.fromNSec(record_time_ns);
  impl_->Write(stream.topic + "/image/data", time, image);

  // Per-frame metadata at the image's record time (A.6).
  const std::string metadata = stream.topic + "/image/metadata";
  char system_time[64];
  std::snprintf(system_time, sizeof(system_time), "%f", stamp.timestamp_ms);
  impl_->WriteKeyValue(metadata, time, "system_time", system_time);
  impl_->WriteKeyValue(metadata, time, "timestamp_domain", "System Time");
  impl_->WriteKeyValue(metadata, time, "Frame Counter", std::to_string(stamp.frame_number));
  impl_->WriteKeyValue(
      metadata, time, "Frame Timestamp",
      std::to_string(static_cast<int64_t>(std::llround(stamp.timestamp_ms * 1e3))));
  stream.last_record_time_ns = record_time_ns;
  ++stream.frames;
}

void RealSenseBagWriter::Close() {
  THROW_CHECK(!impl_->closed) << "writer is closed";
  if (!impl_->static_written) impl_->WriteStatic();
  try {
    impl_->locked_bag.Close();
  } catch (const rosbag::BagException& e) {
    impl_->Fail(e);
  }
  impl_->closed = true;
  impl_->output.Commit();
}

void WriteRgbdBag(const fs::path& path, const RgbdGeometry& geometry,
                  const std::vector<RgbdFrame>& frames, const BagWriterOptions& options) {
  BagWriterOptions effective = options;
  if (!frames.empty()) effective.depth_units_m = frames.front().depth.depth_units_m;
  RealSenseBagWriter writer(path, effective);
  const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                     geometry.depth_intrinsics, Rigid3d::Identity());
  const int color = writer.AddStream(StreamType::kColor, 0, PixelFormat::kRgb8,
                                     geometry.color_intrinsics, geometry.color_from_depth);
  constexpr uint64_t kFramePeriodNs = 33333333;  // 30 fps
  for (size_t k = 0; k < frames.size(); ++k) {
    THROW_CHECK(frames[k].depth.depth_units_m == effective.depth_units_m)
        << "every frame of a recording has the same depth units";
    const uint64_t t = 1000 + k * kFramePeriodNs;
    writer.WriteFrame(depth, frames[k].depth.data, frames[k].depth.stamp, t);
    writer.WriteFrame(color, frames[k].color.data, frames[k].color.stamp, t + 1000000);
  }
  writer.Close();
}

}  // namespace rgbdcal
