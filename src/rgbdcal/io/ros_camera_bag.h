// Recordings of a ROS 1 camera driver: `rosbag record` of a driver's sensor_msgs/Image topics with
// the sensor_msgs/CameraInfo beside each, and /tf_static. realsense-ros publishes, per camera:
//
//   /camera/color/image_raw                    rgb8, frame camera_color_optical_frame
//   /camera/color/camera_info
//   /camera/depth/image_rect_raw               16UC1 millimetres, frame camera_depth_optical_frame
//   /camera/depth/camera_info
//   /camera/aligned_depth_to_color/image_raw   16UC1, in the colour camera (its frame and size)
//   /camera/aligned_depth_to_color/camera_info
//   /tf_static                                 camera_link -> every stream's frame and optical
//   frame
//
// RealSenseBagReader reads such a bag as the layout "ros" (realsense_bag.h): colour and depth are
// the topics ChooseRosCameraTopics picks, color_from_depth comes from the frame tree of /tf_static
// (and /tf), the stereo baseline from the infra1 and infra2 optical frames when the tree holds
// them, and 16-bit depth is millimetres (REP 118). Other drivers that follow the same conventions
// (an image topic and its camera_info in one namespace) read the same way.
//
// Here are the parts that do not need a bag: the frame tree, the choice of topics, and a writer of
// such recordings (the simulator's `--recording ros`, and the tests).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// A tree of ROS coordinate frames, as tf builds it from geometry_msgs/TransformStamped: each child
// has one parent, and the edge is parent_from_child (header.frame_id is the parent; the transform
// maps points in the child frame into the parent frame). A leading '/' (ROS 1 tf) is ignored.
// Static edges (/tf_static) hold at every time; dynamic ones (/tf, e.g. a robot's joints) are
// samples in time, interpolated between (linear in translation, slerp in rotation).
class FrameTree {
 public:
  // A static edge; it replaces whatever the child had, as tf does.
  void Add(const std::string& parent, const std::string& child, const Rigid3d& parent_from_child);
  // One sample of a dynamic edge at `stamp_s` (header.stamp). A new parent for the child starts
  // its edge afresh.
  void AddAt(const std::string& parent, const std::string& child, const Rigid3d& parent_from_child,
             double stamp_s);
  bool Has(const std::string& frame) const;
  size_t size() const { return parent_of_.size(); }
  // target_from_source through their lowest common ancestor; nullopt when the two frames are not
  // connected (or either is unknown). Lookup(a, a) is the identity for a known frame. Dynamic
  // edges on the way take their latest sample.
  std::optional<Rigid3d> Lookup(const std::string& target, const std::string& source) const;
  // The same at `time_s`: dynamic edges are interpolated, and held at their first or last sample
  // for at most `hold_s` beyond them. nullopt with the reason in `why` otherwise.
  std::optional<Rigid3d> LookupAt(const std::string& target, const std::string& source,
                                  double time_s, double hold_s, std::string* why) const;
  // Every frame whose name ends with `suffix` ("infra1_optical_frame").
  std::vector<std::string> FramesEndingWith(const std::string& suffix) const;

 private:
  struct Edge {
    std::string parent;
    bool is_static = true;
    std::vector<std::pair<double, Rigid3d>> samples;  // by stamp; one for a static edge
  };
  // ancestor_from_frame along the chain from `frame` up to `ancestor` (which is on its chain).
  std::optional<Rigid3d> AncestorFromFrame(const std::string& frame, const std::string& ancestor,
                                           std::optional<double> time_s, double hold_s,
                                           std::string* why) const;
  std::vector<std::string> Chain(const std::string& frame) const;  // frame, parent, ..., root
  std::optional<Rigid3d> Find(const std::string& target, const std::string& source,
                              std::optional<double> time_s, double hold_s, std::string* why) const;
  std::map<std::string, Edge> parent_of_;  // child -> its edge
  std::map<std::string, int> known_;       // every frame named, parent or child
};

// A ROS frame id without ROS 1 tf's leading '/' ("/camera_link" and "camera_link" are one frame).
std::string RosFrameName(const std::string& frame);

// One image topic of a bag (sensor_msgs/Image, or a CompressedImage that image_transport wrote),
// as its first message describes it.
struct RosImageTopic {
  std::string topic;  // "/camera/color/image_raw" (or ".../image_raw/compressed")
  // The uncompressed image topic it carries ("/camera/color/image_raw"), and how: "" for a
  // sensor_msgs/Image, else the compression ("jpeg (lossy) of rgb8", "rvl of 16UC1").
  std::string image_topic;
  std::string compression;
  bool lossless = true;
  std::string camera_info_topic;  // "/camera/color/camera_info", or "" when there is none
  std::string encoding;           // "rgb8", "16UC1", ...
  std::string frame_id;           // "camera_color_optical_frame" (no leading '/')
  int width = 0;
  int height = 0;
  size_t frames = 0;
};

// The camera_info topic that belongs to an image topic: its namespace's "camera_info"
// ("/camera/color/image_raw" -> "/camera/color/camera_info").
std::string RosCameraInfoTopicFor(const std::string& image_topic);

// Encodings read as colour (rgb8, bgr8, rgba8, bgra8, and YUV 4:2:2 as yuv422 / yuv422_yuy2) and
// as depth (16UC1 and mono16, millimetres; 32FC1, metres, read in 1 mm steps).
bool IsRosColorEncoding(const std::string& encoding);
bool IsRosDepthEncoding(const std::string& encoding);

struct RosCameraTopics {
  int color = -1;  // indices into the topics given
  int depth = -1;
  // The depth topic is in the colour camera already (its frame is the colour image's frame).
  bool depth_aligned_to_color = false;
  // Per topic given: why it is not read ("" for the two chosen), e.g. "encoding 'mono8' is
  // neither colour nor depth".
  std::vector<std::string> not_read_because;
};

// Picks the colour topic (the one colour-encoded topic with a camera_info) and the depth topic:
// of the topics that carry one image topic, the best (the raw image, else a lossless compression,
// else JPEG);
// the raw depth when `can_place(depth frame, colour frame)` says the frame tree connects it to
// the colour camera, else depth already aligned to the colour camera (same frame). Throws
// InputError naming `file` with what was found and what to record when there is no such choice
// or more than one (a bag holding several cameras).
RosCameraTopics ChooseRosCameraTopics(
    const std::vector<RosImageTopic>& topics, const std::filesystem::path& file,
    const std::function<bool(const std::string&, const std::string&)>& can_place);

// --- Writing -------------------------------------------------------------------------------------

struct RosCameraBagOptions {
  // "rosbag": a ROS 1 bag at the path. "mcap" or "sqlite3": a ROS 2 recording, the rosbag2 folder
  // (metadata.yaml and NAME_0.mcap or NAME_0.db3) at the path, as `ros2 bag record -o` writes it.
  std::string storage = "rosbag";
  // Topics under it, as realsense-ros names them (its ROS 2 driver: "/camera/camera").
  std::string camera_namespace = "/camera";
  std::string frame_prefix = "camera_";  // tf frames: camera_link, camera_color_optical_frame
  // Depth already re-projected into the colour camera (by the caller), written on
  // <ns>/aligned_depth_to_color/ as realsense-ros's align_depth does; false: raw depth on
  // <ns>/depth/image_rect_raw.
  bool aligned_depth = false;
  bool write_tf_static = true;  // false: a bag without extrinsics (for the tests of that error)
  double stereo_baseline_m = 0.055;  // the infra2 optical frame's offset (0: no infra frames)
  bool lz4 = true;  // ROS 1: LZ4 chunks; MCAP: zstd chunks (rosbag2's default); false: none
  // The images as image_transport's plugins publish them (ros_compressed_image.h). "raw":
  // sensor_msgs/Image. Colour "jpeg" or "png": sensor_msgs/CompressedImage on
  // <image topic>/compressed; depth "png" or "rvl" on <image topic>/compressedDepth. The
  // camera_info stays beside the image topic.
  std::string color_transport = "raw";
  int jpeg_quality = 95;  // 1..100; compressed_image_transport's default in ROS 2
  std::string depth_transport = "raw";
  // "16UC1": millimetres (realsense-ros); "32FC1": metres, NaN where there is none (Gazebo's and
  // ZED's drivers; raw transport only).
  std::string depth_encoding = "16UC1";
};

// Writes a ROS camera-driver recording frame by frame; the file (or ROS 2 folder) appears at `path`
// only when Close() succeeds. 16-bit depth is written in millimetres: depth frames must have 1 mm
// depth units.
class RosCameraBagWriter {
 public:
  RosCameraBagWriter(const std::filesystem::path& path, const RgbdGeometry& geometry,
                     RosCameraBagOptions options = {});
  ~RosCameraBagWriter();
  RosCameraBagWriter(const RosCameraBagWriter&) = delete;
  RosCameraBagWriter& operator=(const RosCameraBagWriter&) = delete;

  // Depth CV_16UC1 of the depth size (of the colour size when options.aligned_depth), record time
  // in ns (>= 1, increasing per stream); the header stamp is depth.stamp.
  void WriteDepth(const DepthImage& depth, uint64_t record_time_ns);
  // Colour CV_8UC3 RGB of the colour size.
  void WriteColor(const ColorImage& color, uint64_t record_time_ns);
  // One /tf sample of parent_from_child at header stamp `stamp_ms` (a robot's pose, as
  // robot_state_publisher broadcasts it).
  void WriteTransform(const std::string& parent, const std::string& child,
                      const Rigid3d& parent_from_child, double stamp_ms, uint64_t record_time_ns);
  void Close();  // throws InputError if the file cannot be written

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A whole recording of `frames` (depth aligned already when options.aligned_depth), the way the
// simulator writes one: colour 1 ms after depth, 30 fps.
void WriteRosCameraBag(const std::filesystem::path& path, const RgbdGeometry& geometry,
                       const std::vector<RgbdFrame>& frames,
                       const RosCameraBagOptions& options = {});

}  // namespace rgbdcal
