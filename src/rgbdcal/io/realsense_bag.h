// RealSense SDK recordings (.bag, ROS bag v2.0): reading and writing (docs: realsense.md A).
//
// The reader mirrors what librealsense's playback reads (A.12): device and sensor info, options in
// both spellings ("Depth_Units", "Depth Units"), every video stream with its StreamInfo,
// camera_info and tf extrinsics, and the frames of each stream, indexed by their record (capture)
// time. Frames are decoded on demand, so iterating a recording holds about one chunk (one image) in
// memory. The writer writes the minimal topic set of A.13 at file version 4, with LZ4 chunks and
// the depth-units trailer on depth images, so the SDK and this reader play it back.
//
// Frames: `x_in_stream = stream_from_depth * x_in_depth` (the tf topics store the transform from
// the extrinsic group's reference stream, the depth stream on D400, to each stream; A.9).
//
// The reader also reads a camera driver's recording (realsense-ros's topics; ros_camera_bag.h): of
// ROS 1 (`rosbag record`, BagInfo::layout "ros") or of ROS 2 (`ros2 bag record`, a rosbag2 folder
// or its .mcap or .db3 file, layout "ros2"; rosbag2.h). The streams are then the chosen colour and
// depth image topics, and color_from_depth comes from /tf_static.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

enum class StreamType { kDepth, kColor, kInfrared };
// "Depth", "Color", "Infrared": the SDK's topic spelling.
std::string_view StreamTypeName(StreamType type);

// Pixel formats of video streams, with the SDK's encoding strings (A.5).
// YUYV and UYVY are 4:2:2 colour (two bytes a pixel, a chroma pair shared by two pixels): what a
// colour stream records when the SDK's format conversion is not "full" (realsense.md F.1).
enum class PixelFormat { kZ16, kY16, kY8, kRgb8, kBgr8, kRgba8, kBgra8, kYuyv, kUyvy };
// "Z16", "Y16", ...: the rs2_format name, used in our JSON.
std::string_view PixelFormatName(PixelFormat format);
// The encoding string the SDK writes: "mono16", "16UC1", "8UC1", "rgb8", "bgr8", "rgba8", "bgra8",
// "YUYV" (no ROS name, so the rs2_format name), "yuv422" (UYVY).
std::string_view PixelFormatEncoding(PixelFormat format);
// Accepts the SDK's encodings (and "mono8" for Y8); nullopt for anything else.
std::optional<PixelFormat> PixelFormatFromEncoding(std::string_view encoding);
// OpenCV type of a frame of `format`: CV_16UC1, CV_8UC1, CV_8UC2 (YUYV, UYVY), CV_8UC3 or
// CV_8UC4.
int PixelFormatCvType(PixelFormat format);

struct BagStreamInfo {
  StreamType type = StreamType::kDepth;
  int index = 0;                  // Depth_0 -> 0, Infrared_1 -> 1
  int sensor_index = 0;           // sensor_<s>
  std::string topic;              // "/device_0/sensor_0/Depth_0"; "ros": the image topic
  std::string data_topic;         // its frames: "/device_0/sensor_0/Depth_0/image/data"
  std::string camera_info_topic;  // "/device_0/sensor_0/Depth_0/info/camera_info"
  PixelFormat format = PixelFormat::kZ16;
  int fps = 0;
  bool is_recommended = false;
  Intrinsics intrinsics;
  // The tf extrinsics: reference stream of the group -> this stream.
  Rigid3d stream_from_reference;
  size_t frame_count = 0;
  // "ros", "ros2": how image_transport compressed the topic ("png of 16UC1", "jpeg (lossy) of
  // rgb8"); "" for raw images.
  std::string compression;
  double first_record_time_s = 0;  // bag (capture) times of the first and last frame
  double last_record_time_s = 0;

  std::string Name() const;  // "Depth_0"
};

// "ros", "ros2": one image topic of the recording, as its first message describes it (only
// `topic` and `image_topic` when it is unreadable), and what became of it.
struct BagImageTopic {
  RosImageTopic image;
  std::string read_as;           // "colour", "depth", or "" when not read
  std::string not_read_because;  // "" when read
};

struct BagDeviceInfo {
  std::string name;  // "Intel RealSense D415"
  std::string serial_number;
  std::string product_id;  // "0AD3"
  std::string firmware_version;
  std::map<std::string, std::string> all;  // every /device_0/info key
};

struct BagInfo {
  // "realsense": an SDK recording (realsense-viewer, rs2::recorder); "ros" and "ros2": a ROS 1 or
  // ROS 2 camera driver's topics (ros_camera_bag.h), without device, options or file version.
  std::string layout = "realsense";
  std::string storage = "rosbag";  // "ros2": rosbag2's storage, "mcap" or "sqlite3"
  uint32_t file_version = 0;       // /file_version: 2..4 (0 for "ros")
  std::string compression;  // "lz4", "none", "bz2" (ROS 2: "zstd") or e.g. "lz4+none" when mixed
  uint64_t file_size_bytes = 0;
  uint32_t chunk_count = 0;
  BagDeviceInfo device;
  std::map<int, std::string> sensor_names;  // sensor index -> "Stereo Module"
  // Initial option values per sensor, keyed by the SDK's name with spaces ("Depth Units").
  std::map<int, std::map<std::string, float>> options;
  std::vector<std::string> post_processing;  // v4 recommended blocks, in order
  std::vector<BagStreamInfo> streams;
  // Depth units of the depth stream (metres per unit) and where they came from: "trailer",
  // "option", "default", "rep118" (a ROS 16UC1 depth image: millimetres) or "rep118_metres" (a
  // ROS 32FC1 depth image in metres, read as millimetres).
  double depth_units_m = 0.001;
  std::string depth_units_source;
  double duration_s = 0;  // last minus first frame record time over all streams
  // "ros": depth is on the colour camera's topic frame already (aligned_depth_to_color), and
  // where the stereo baseline came from ("tf: camera_infra1_optical_frame -> ..."; "" unknown).
  bool depth_aligned_to_color = false;
  std::vector<BagImageTopic> image_topics;  // "ros", "ros2": every image topic, by name
  std::string extrinsics_source;  // "ros": "tf: <depth frame> -> <colour frame>" or "aligned"
  std::string baseline_source;
  std::vector<std::string> warnings;
};

// One decoded frame of one stream.
struct VideoFrame {
  cv::Mat data;  // PixelFormatCvType(format), packed rows, exactly as stored
  PixelFormat format = PixelFormat::kZ16;
  FrameStamp stamp;             // header.seq and header.stamp (ms)
  uint64_t record_time_ns = 0;  // the bag's record time
  double depth_units_m = 0;     // depth frames: metres per unit (trailer, option or default)
  std::map<std::string, std::string> metadata;  // image/metadata KeyValues (when asked for)
};

struct BagReaderOptions {
  // Require a depth and a colour stream (an RGB-D recording); otherwise only one video stream.
  bool require_depth_and_color = true;
  // Also decode each frame's image/metadata KeyValues.
  bool read_metadata = false;  // (SDK recordings: a driver's bag has no per-frame metadata)
};

class RealSenseBagReader {
 public:
  // Opens and indexes the recording. Throws InputError naming the file (and the topic, where one is
  // involved) for: a missing, empty, non-bag or truncated file, a corrupt container, an unsupported
  // file version, a stream without camera_info, an unknown encoding, invalid intrinsics, or (by
  // default) a missing depth or colour stream.
  explicit RealSenseBagReader(const std::filesystem::path& path, BagReaderOptions options = {});
  ~RealSenseBagReader();
  RealSenseBagReader(RealSenseBagReader&&) noexcept;
  RealSenseBagReader& operator=(RealSenseBagReader&&) noexcept;

  const std::filesystem::path& path() const;
  const BagInfo& info() const;

  // The first stream of `type` (lowest index), or null.
  const BagStreamInfo* FindStream(StreamType type) const;

  // Frame k (0-based, record-time order) of `stream`, one of info().streams. Throws InputError for
  // a frame whose message is corrupt (naming the topic and frame) and std::out_of_range for k too
  // large.
  VideoFrame ReadFrame(const BagStreamInfo& stream, size_t k) const;

  // Framesets: depth frame k paired with the colour frame whose frame timestamp is nearest to its
  // own, as the SDK's syncer pairs them (the search starts at the nearest capture time, so it costs
  // one colour decode unless the two disagree); colour formats are converted to RGB. The pairing is
  // reported in `color_index` and `gap_ms`.
  struct FrameSet {
    RgbdFrame frame;
    size_t depth_index = 0;
    size_t color_index = 0;
    double gap_ms = 0;  // |frame timestamp of colour - frame timestamp of depth|
  };
  size_t FrameSetCount() const;  // = depth frame count (0 without a colour frame to pair)
  FrameSet ReadFrameSet(size_t k) const;
  // The depth frame of frameset k (= ReadFrameSet(k).frame.depth) without decoding its colour.
  DepthImage ReadDepthFrame(size_t k) const;

  // Depth and colour intrinsics and color_from_depth = color_from_ref * (depth_from_ref)^-1.
  RgbdGeometry Geometry() const;

  // Layout "ros": target_from_source in the recording's tf (/tf and /tf_static) at `timestamp_ms`
  // (a frame's header stamp), e.g. base_link_from_tool0, the robot's pose at that frame. Dynamic
  // edges are interpolated and held for at most 0.1 s past their first and last sample. Throws
  // InputError naming the file and the gap for anything else (and for an SDK recording, which
  // holds no such tf).
  Rigid3d RecordedTransform(const std::string& target, const std::string& source,
                            double timestamp_ms) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// --- Writing -------------------------------------------------------------------------------------

struct BagWriterOptions {
  bool lz4 = true;  // LZ4 chunks, as the SDK writes for a D415; false: uncompressed
  std::string device_name = "Intel RealSense D415";
  std::string serial_number = "000000000000";
  std::string firmware_version = "05.16.00.01";
  std::string product_id = "0AD3";
  double stereo_baseline_mm = 55.0;
  double depth_units_m = 0.001;
  bool write_post_processing = true;  // the v4 recommended-blocks list
};

// Writes a recording stream by stream, frame by frame. The file appears at `path` only when Close()
// succeeds (it is written to a temporary file first); a writer destroyed without Close() leaves
// nothing behind.
class RealSenseBagWriter {
 public:
  RealSenseBagWriter(const std::filesystem::path& path, BagWriterOptions options = {});
  ~RealSenseBagWriter();
  RealSenseBagWriter(const RealSenseBagWriter&) = delete;
  RealSenseBagWriter& operator=(const RealSenseBagWriter&) = delete;

  // Declares a video stream; depth and infrared go to sensor 0 ("Stereo Module"), colour to sensor
  // 1
  // ("RGB Camera"). `stream_from_reference` is its tf extrinsics (identity for the depth stream).
  // Returns the stream's handle for WriteFrame. All streams must be added before the first frame.
  int AddStream(StreamType type, int index, PixelFormat format, const Intrinsics& intrinsics,
                const Rigid3d& stream_from_reference, int fps = 30);

  // Writes one frame: `data` of PixelFormatCvType(format) and the stream's size; record time in ns
  // (>= 1; frames of one stream in increasing order). Depth frames carry options.depth_units_m.
  void WriteFrame(int stream, const cv::Mat& data, const FrameStamp& stamp,
                  uint64_t record_time_ns);

  // Finishes the file and moves it into place. Throws InputError if it cannot be written.
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A depth + colour recording of `frames` (depth Z16, colour RGB8) with the given geometry, the way
// the simulator writes one: colour record time 1 ms after depth's, 30 fps.
void WriteRgbdBag(const std::filesystem::path& path, const RgbdGeometry& geometry,
                  const std::vector<RgbdFrame>& frames, const BagWriterOptions& options = {});

}  // namespace rgbdcal
