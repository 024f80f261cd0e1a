#include "rgbdcal/io/ros_camera_bag.h"

#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <optional>
#include <type_traits>

#include "rgbdcal/io/bag_library.h"
#include "rgbdcal/io/realsense_msgs.h"
#include "rgbdcal/io/ros2_cdr.h"
#include "rgbdcal/io/ros_compressed_image.h"
#include "rgbdcal/io/rosbag2.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;

std::string RosFrameName(const std::string& frame) {
  return !frame.empty() && frame.front() == '/' ? frame.substr(1) : frame;
}

// --- Frame tree ----------------------------------------------------------------------------------

void FrameTree::Add(const std::string& parent, const std::string& child,
                    const Rigid3d& parent_from_child) {
  const std::string p = RosFrameName(parent), c = RosFrameName(child);
  parent_of_[c] = Edge{p, true, {{0.0, parent_from_child}}};
  known_[p] = 1;
  known_[c] = 1;
}

void FrameTree::AddAt(const std::string& parent, const std::string& child,
                      const Rigid3d& parent_from_child, double stamp_s) {
  const std::string p = RosFrameName(parent), c = RosFrameName(child);
  Edge& edge = parent_of_[c];
  if (edge.is_static || edge.parent != p) edge = Edge{p, false, {}};
  // Samples arrive nearly in order: insert from the back.
  auto at = edge.samples.end();
  while (at != edge.samples.begin() && std::prev(at)->first > stamp_s) --at;
  edge.samples.insert(at, {stamp_s, parent_from_child});
  known_[p] = 1;
  known_[c] = 1;
}

bool FrameTree::Has(const std::string& frame) const {
  return known_.count(RosFrameName(frame)) > 0;
}

std::vector<std::string> FrameTree::Chain(const std::string& frame) const {
  std::vector<std::string> chain = {frame};
  // A cycle (a corrupt or contradictory tree) ends the walk after every edge has been used once.
  for (size_t steps = 0; steps < parent_of_.size(); ++steps) {
    const auto edge = parent_of_.find(chain.back());
    if (edge == parent_of_.end()) break;
    chain.push_back(edge->second.parent);
  }
  return chain;
}

namespace {

// parent_from_child of a dynamic edge at `time_s`, interpolated between its samples.
Rigid3d Interpolate(const std::pair<double, Rigid3d>& a, const std::pair<double, Rigid3d>& b,
                    double time_s) {
  const double span = b.first - a.first;
  const double w = span > 0 ? std::clamp((time_s - a.first) / span, 0.0, 1.0) : 0.0;
  return Rigid3d(a.second.rotation.slerp(w, b.second.rotation),
                 (1 - w) * a.second.translation + w * b.second.translation);
}

}  // namespace

std::optional<Rigid3d> FrameTree::AncestorFromFrame(const std::string& frame,
                                                    const std::string& ancestor,
                                                    std::optional<double> time_s, double hold_s,
                                                    std::string* why) const {
  Rigid3d ancestor_from_frame = Rigid3d::Identity();
  std::string at = frame;
  for (size_t steps = 0; at != ancestor && steps < parent_of_.size(); ++steps) {
    const Edge& edge = parent_of_.at(at);
    Rigid3d parent_from_child = edge.samples.back().second;
    if (!edge.is_static && time_s) {
      const auto& samples = edge.samples;
      const double first = samples.front().first, last = samples.back().first;
      if (*time_s < first - hold_s || *time_s > last + hold_s) {
        if (why) {
          char text[256];
          std::snprintf(text, sizeof(text), "tf %s -> %s covers %.3f-%.3f s, not %.3f s",
                        edge.parent.c_str(), at.c_str(), first, last, *time_s);
          *why = text;
        }
        return std::nullopt;
      }
      const auto later = std::lower_bound(
          samples.begin(), samples.end(), *time_s,
          [](const std::pair<double, Rigid3d>& sample, double t) { return sample.first < t; });
      if (later == samples.begin()) {
        parent_from_child = samples.front().second;
      } else if (later == samples.end()) {
        parent_from_child = samples.back().second;
      } else {
        parent_from_child = Interpolate(*std::prev(later), *later, *time_s);
      }
    }
    ancestor_from_frame = parent_from_child * ancestor_from_frame;
    at = edge.parent;
  }
  return ancestor_from_frame;
}

std::optional<Rigid3d> FrameTree::Find(const std::string& target, const std::string& source,
                                       std::optional<double> time_s, double hold_s,
                                       std::string* why) const {
  const std::string t = RosFrameName(target), s = RosFrameName(source);
  for (const std::string* frame : {&t, &s}) {
    if (!Has(*frame)) {
      if (why) *why = "no frame '" + *frame + "' in the recording's tf";
      return std::nullopt;
    }
  }
  const std::vector<std::string> target_chain = Chain(t), source_chain = Chain(s);
  // The lowest common ancestor: the first frame of the source's chain on the target's.
  const auto common = std::find_first_of(source_chain.begin(), source_chain.end(),
                                         target_chain.begin(), target_chain.end());
  if (common == source_chain.end()) {
    if (why) *why = "frames '" + t + "' and '" + s + "' are not connected in the recording's tf";
    return std::nullopt;
  }
  const std::optional<Rigid3d> ancestor_from_target =
      AncestorFromFrame(t, *common, time_s, hold_s, why);
  const std::optional<Rigid3d> ancestor_from_source =
      AncestorFromFrame(s, *common, time_s, hold_s, why);
  if (!ancestor_from_target || !ancestor_from_source) return std::nullopt;
  return ancestor_from_target->Inverse() * *ancestor_from_source;
}

std::optional<Rigid3d> FrameTree::Lookup(const std::string& target,
                                         const std::string& source) const {
  return Find(target, source, std::nullopt, 0, nullptr);
}

std::optional<Rigid3d> FrameTree::LookupAt(const std::string& target, const std::string& source,
                                           double time_s, double hold_s, std::string* why) const {
  return Find(target, source, time_s, hold_s, why);
}

std::vector<std::string> FrameTree::FramesEndingWith(const std::string& suffix) const {
  std::vector<std::string> frames;
  for (const auto& [frame, unused] : known_) {
    if (frame.size() >= suffix.size() &&
        frame.compare(frame.size() - suffix.size(), suffix.size(), suffix) == 0) {
      frames.push_back(frame);
    }
  }
  return frames;
}

// --- Choosing the topics -------------------------------------------------------------------------

std::string RosCameraInfoTopicFor(const std::string& image_topic) {
  const size_t slash = image_topic.rfind('/');
  if (slash == std::string::npos) return "camera_info";
  return image_topic.substr(0, slash) + "/camera_info";
}

bool IsRosColorEncoding(const std::string& encoding) {
  return encoding == "rgb8" || encoding == "bgr8" || encoding == "rgba8" || encoding == "bgra8" ||
         encoding == "yuv422" || encoding == "yuv422_yuy2";
}

bool IsRosDepthEncoding(const std::string& encoding) {
  return encoding == "16UC1" || encoding == "mono16" || encoding == "32FC1";
}

namespace {

std::string TopicList(const std::vector<RosImageTopic>& topics, const std::vector<int>& indices) {
  std::string list;
  for (const int i : indices) {
    list += (list.empty() ? "" : ", ") + topics[static_cast<size_t>(i)].topic + " (" +
            topics[static_cast<size_t>(i)].encoding + ")";
  }
  return list;
}

}  // namespace

RosCameraTopics ChooseRosCameraTopics(
    const std::vector<RosImageTopic>& topics, const fs::path& file,
    const std::function<bool(const std::string&, const std::string&)>& can_place) {
  // image_transport records one image topic several ways: keep its best (raw, lossless, lossy).
  auto rank = [](const RosImageTopic& topic) {
    return topic.compression.empty() ? 0 : topic.lossless ? 1 : 2;
  };
  auto carried = [](const RosImageTopic& topic) {
    return topic.image_topic.empty() ? topic.topic : topic.image_topic;
  };
  std::map<std::string, size_t> best_of;
  for (size_t i = 0; i < topics.size(); ++i) {
    const auto [it, added] = best_of.emplace(carried(topics[i]), i);
    if (!added && rank(topics[i]) < rank(topics[it->second])) it->second = i;
  }
  RosCameraTopics chosen;
  std::vector<std::string>& why = chosen.not_read_because;
  why.assign(topics.size(), "");
  std::vector<int> colors, depths, without_info;
  for (size_t i = 0; i < topics.size(); ++i) {
    const RosImageTopic& topic = topics[i];
    const size_t best = best_of.at(carried(topic));
    if (best != i) {
      why[i] =
          "its image is read from " + topics[best].topic +
          (topics[best].compression.empty() ? " (raw)" : " (" + topics[best].compression + ")");
      continue;
    }
    const bool color = IsRosColorEncoding(topic.encoding);
    const bool depth = IsRosDepthEncoding(topic.encoding);
    if (!color && !depth) {
      why[i] = "encoding '" + topic.encoding + "' is neither colour nor depth";
      continue;
    }
    if (topic.camera_info_topic.empty()) {
      why[i] = "no camera_info beside it (" + RosCameraInfoTopicFor(carried(topic)) + ")";
      without_info.push_back(static_cast<int>(i));
      continue;
    }
    (color ? colors : depths).push_back(static_cast<int>(i));
  }
  const std::string unpaired = without_info.empty() ? ""
                                                    : "; without a camera_info beside them: " +
                                                          TopicList(topics, without_info);
  if (colors.empty()) {
    throw InputError(file,
                     "a ROS bag without a colour image topic (sensor_msgs/Image in rgb8, bgr8, "
                     "rgba8, bgra8 or YUV 4:2:2, with a sensor_msgs/CameraInfo in its namespace)" +
                         unpaired);
  }
  if (colors.size() > 1) {
    throw InputError(file, "several colour image topics: " + TopicList(topics, colors) +
                               "; record one camera per file (split it with `rosbag filter`)");
  }
  chosen.color = colors.front();
  const std::string& color_frame = topics[static_cast<size_t>(chosen.color)].frame_id;
  std::vector<int> raw, aligned, unplaced;
  for (const int i : depths) {
    const std::string& frame = topics[static_cast<size_t>(i)].frame_id;
    if (frame == color_frame) {
      aligned.push_back(i);
    } else if (can_place(frame, color_frame)) {
      raw.push_back(i);
    } else {
      unplaced.push_back(i);
    }
  }
  // Raw depth first: the depth filters are made for it, and our alignment keeps the colour
  // camera's Z where a driver's keeps the depth camera's.
  for (const std::vector<int>* candidates : {&raw, &aligned}) {
    if (candidates->empty()) continue;
    if (candidates->size() > 1) {
      throw InputError(file, "several depth image topics: " + TopicList(topics, *candidates) +
                                 "; record one camera per file (split it with `rosbag filter`)");
    }
    chosen.depth = candidates->front();
    chosen.depth_aligned_to_color = candidates == &aligned;
    for (const int i : aligned) {
      if (i != chosen.depth) why[i] = "depth aligned to colour: the raw depth is read";
    }
    for (const int i : unplaced) {
      why[i] = "no transform from its frame '" + topics[static_cast<size_t>(i)].frame_id +
               "' to the colour frame";
    }
    return chosen;
  }
  if (!unplaced.empty()) {
    throw InputError(file, "depth topic " + TopicList(topics, unplaced) + " (frame '" +
                               topics[static_cast<size_t>(unplaced.front())].frame_id +
                               "') has no transform to the colour frame '" + color_frame +
                               "': record /tf_static too, or the depth aligned to colour");
  }
  throw InputError(file,
                   "a ROS bag without a depth image topic (sensor_msgs/Image in 16UC1, mono16 "
                   "or 32FC1, "
                   "with a sensor_msgs/CameraInfo in its namespace)" +
                       unpaired);
}

// --- Writer --------------------------------------------------------------------------------------

namespace {

geometry_msgs::TransformStamped Stamped(const std::string& parent, const std::string& child,
                                        const Rigid3d& parent_from_child,
                                        const ros::Time& stamp = ros::Time(0, 1)) {
  geometry_msgs::TransformStamped tf;
  tf.header.frame_id = parent;
  tf.child_frame_id = child;
  tf.header.stamp = stamp;
  tf.transform = internal::ToRosTransform(parent_from_child);
  return tf;
}

sensor_msgs::CameraInfo CameraInfoOf(const Intrinsics& intrinsics, const std::string& frame,
                                     const ros::Time& stamp) {
  sensor_msgs::CameraInfo info;
  info.header.frame_id = frame;
  info.header.stamp = stamp;
  info.width = static_cast<uint32_t>(intrinsics.width);
  info.height = static_cast<uint32_t>(intrinsics.height);
  // As realsense-ros: plumb_bob with the five coefficients (zero on a D415's streams); as the
  // Azure Kinect and Orbbec drivers: rational_polynomial with eight.
  info.distortion_model = intrinsics.model == DistortionModel::kRationalPolynomial
                              ? "rational_polynomial"
                              : "plumb_bob";
  info.D.assign(intrinsics.coeffs.begin(),
                intrinsics.coeffs.begin() + LensCoefficientCount(intrinsics.model));
  info.K = {intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {intrinsics.fx, 0, intrinsics.cx, 0, 0, intrinsics.fy, intrinsics.cy, 0, 0, 0, 1, 0};
  return info;
}

// link_from_optical: a ROS body frame (x forward, y left, z up) from a camera's optical frame (x
// right, y down, z forward), REP 103.
Rigid3d LinkFromOptical() {
  Eigen::Matrix3d rotation;
  rotation << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return Rigid3d(rotation, Eigen::Vector3d::Zero());
}

}  // namespace

struct RosCameraBagWriter::Impl {
  RgbdGeometry geometry;
  RosCameraBagOptions options;
  std::optional<AtomicOutputPath> output;       // ROS 1
  std::unique_ptr<Rosbag2Writer> ros2;          // ROS 2
  std::map<std::string, uint32_t> ros2_topics;  // name -> the writer's topic
  internal::LockedBag locked_bag;
  rosbag::Bag& bag() const { return locked_bag.get(); }
  std::string depth_topic, color_topic;
  std::string depth_frame, color_frame;
  uint64_t last_depth_ns = 0, last_color_ns = 0;
  uint32_t depth_seq = 0, color_seq = 0;
  bool closed = false;

  Impl(const RgbdGeometry& rgbd, RosCameraBagOptions writer_options)
      : geometry(rgbd), options(std::move(writer_options)) {}

  template <typename T>
  void Write(const std::string& topic, const ros::Time& time, const T& message) {
    if (ros2) {
      WriteRos2(topic, time, message);
      return;
    }
    try {
      bag().write(topic, time, message);
    } catch (const rosbag::BagException& e) {
      internal::ThrowBagWriteError(*output, e);
    }
  }

  // The same message in CDR, on a topic declared at its first message.
  template <typename T>
  void WriteRos2(const std::string& topic, const ros::Time& time, const T& message) {
    const char* type;
    const char* definition;
    std::vector<uint8_t> bytes;
    if constexpr (std::is_same_v<T, internal::RsImage>) {
      type = "sensor_msgs/msg/Image";
      definition = internal::kRos2ImageDefinition;
      bytes = internal::EncodeRos2Image(message);
    } else if constexpr (std::is_same_v<T, internal::RsCompressedImage>) {
      type = "sensor_msgs/msg/CompressedImage";
      definition = internal::kRos2CompressedImageDefinition;
      bytes = internal::EncodeRos2CompressedImage(message);
    } else if constexpr (std::is_same_v<T, sensor_msgs::CameraInfo>) {
      type = "sensor_msgs/msg/CameraInfo";
      definition = internal::kRos2CameraInfoDefinition;
      bytes = internal::EncodeRos2CameraInfo(message);
    } else {
      static_assert(std::is_same_v<T, tf2_msgs::TFMessage>, "a message type ROS 2 writes");
      type = "tf2_msgs/msg/TFMessage";
      definition = internal::kRos2TfMessageDefinition;
      bytes = internal::EncodeRos2TfMessage(message);
    }
    auto it = ros2_topics.find(topic);
    if (it == ros2_topics.end()) {
      const Rosbag2Topic declared{topic, type, "cdr", Rosbag2QosProfiles(topic == "/tf_static")};
      it = ros2_topics.emplace(topic, ros2->AddTopic(declared, definition)).first;
    }
    ros2->Write(it->second, time.toNSec(), bytes);
  }

  void WriteTfStatic() {
    const std::string& p = options.frame_prefix;
    const Rigid3d link_from_optical = LinkFromOptical();
    // camera_link is the depth (left infrared) imager's body frame, as on a D400.
    const Rigid3d depth_optical_from_color_optical = geometry.color_from_depth.Inverse();
    const Rigid3d link_from_color_optical = link_from_optical * depth_optical_from_color_optical;
    tf2_msgs::TFMessage message;
    message.transforms.push_back(Stamped(p + "link", p + "depth_frame", Rigid3d::Identity()));
    message.transforms.push_back(
        Stamped(p + "depth_frame", p + "depth_optical_frame", link_from_optical));
    message.transforms.push_back(Stamped(p + "link", p + "color_frame",
                                         link_from_color_optical * link_from_optical.Inverse()));
    message.transforms.push_back(
        Stamped(p + "color_frame", p + "color_optical_frame", link_from_optical));
    if (options.stereo_baseline_m > 0) {
      const Rigid3d link_from_infra2(Eigen::Quaterniond::Identity(),
                                     Eigen::Vector3d(0, -options.stereo_baseline_m, 0));
      message.transforms.push_back(Stamped(p + "link", p + "infra1_frame", Rigid3d::Identity()));
      message.transforms.push_back(
          Stamped(p + "infra1_frame", p + "infra1_optical_frame", link_from_optical));
      message.transforms.push_back(Stamped(p + "link", p + "infra2_frame", link_from_infra2));
      message.transforms.push_back(
          Stamped(p + "infra2_frame", p + "infra2_optical_frame", link_from_optical));
    }
    Write("/tf_static", ros::Time(0, 1), message);
  }

  // One frame of one stream and the camera_info beside it, as a driver publishes them; compressed
  // by `transport` unless it is "raw". `last_ns` and `seq` are the stream's.
  void WriteFrame(const std::string& topic, const std::string& transport, const std::string& frame,
                  const Intrinsics& intrinsics, const cv::Mat& pixels, int cv_type,
                  const std::string& encoding, const FrameStamp& stamp, uint64_t record_time_ns,
                  uint64_t* last_ns, uint32_t* seq) {
    THROW_CHECK(!closed) << "writer is closed";
    THROW_CHECK(pixels.type() == cv_type && pixels.cols == intrinsics.width &&
                pixels.rows == intrinsics.height)
        << topic << ": a frame must be " << encoding << " of " << intrinsics.width << "x"
        << intrinsics.height;
    THROW_CHECK(record_time_ns >= 1 && record_time_ns > *last_ns)
        << topic << ": record times must increase";
    ros::Time time;
    time.fromNSec(record_time_ns);
    const ros::Time header_stamp = internal::RosTimeFromMs(stamp.timestamp_ms);
    Write(RosCameraInfoTopicFor(topic), time, CameraInfoOf(intrinsics, frame, header_stamp));
    internal::RsImage image;
    image.seq = (*seq)++;
    image.stamp_sec = header_stamp.sec;
    image.stamp_nsec = header_stamp.nsec;
    image.frame_id = frame;
    image.width = static_cast<uint32_t>(pixels.cols);
    image.height = static_cast<uint32_t>(pixels.rows);
    image.encoding = encoding;
    image.step = static_cast<uint32_t>(pixels.cols * pixels.elemSize());
    image.pixels = pixels;
    if (transport == "raw") {
      Write(topic, time, image);
    } else {
      const internal::ImageCodec codec = transport == "jpeg"  ? internal::ImageCodec::kJpeg
                                         : transport == "rvl" ? internal::ImageCodec::kRvl
                                                              : internal::ImageCodec::kPng;
      Write(topic + (cv_type == CV_16UC1 ? "/compressedDepth" : "/compressed"), time,
            internal::CompressImage(image, codec, options.jpeg_quality));
    }
    *last_ns = record_time_ns;
  }
};

RosCameraBagWriter::RosCameraBagWriter(const fs::path& path, const RgbdGeometry& geometry,
                                       RosCameraBagOptions options)
    : impl_(std::make_unique<Impl>(geometry, std::move(options))) {
  std::string why;
  THROW_CHECK(geometry.depth_intrinsics.IsValid(&why)) << why;
  THROW_CHECK(geometry.color_intrinsics.IsValid(&why)) << why;
  THROW_CHECK(!geometry.depth_aligned_to_color) << "give the geometry of the raw streams";
  for (const Intrinsics* intrinsics : {&geometry.depth_intrinsics, &geometry.color_intrinsics}) {
    const bool no_lens = std::all_of(intrinsics->coeffs.begin(), intrinsics->coeffs.end(),
                                     [](double c) { return c == 0; });
    THROW_CHECK(no_lens || intrinsics->model == DistortionModel::kBrownConrady ||
                intrinsics->model == DistortionModel::kRationalPolynomial)
        << "camera_info states OpenCV's lens models only (plumb_bob: Brown-Conrady, and "
           "rational_polynomial), not "
        << DistortionModelName(intrinsics->model);
  }
  Impl& impl = *impl_;
  const std::string& ns = impl.options.camera_namespace;
  const std::string& p = impl.options.frame_prefix;
  impl.color_topic = ns + "/color/image_raw";
  impl.color_frame = p + "color_optical_frame";
  if (impl.options.aligned_depth) {
    impl.depth_topic = ns + "/aligned_depth_to_color/image_raw";
    impl.depth_frame = impl.color_frame;
  } else {
    impl.depth_topic = ns + "/depth/image_rect_raw";
    impl.depth_frame = p + "depth_optical_frame";
  }
  const RosCameraBagOptions& o = impl.options;
  THROW_CHECK(o.color_transport == "raw" || o.color_transport == "jpeg" ||
              o.color_transport == "png")
      << "colour transport '" << o.color_transport << "' (raw, jpeg or png)";
  THROW_CHECK(o.depth_transport == "raw" || o.depth_transport == "png" ||
              o.depth_transport == "rvl")
      << "depth transport '" << o.depth_transport << "' (raw, png or rvl)";
  THROW_CHECK(o.jpeg_quality >= 1 && o.jpeg_quality <= 100) << "JPEG quality " << o.jpeg_quality;
  THROW_CHECK(o.depth_encoding == "16UC1" || o.depth_encoding == "32FC1")
      << "depth encoding '" << o.depth_encoding << "' (16UC1 or 32FC1)";
  THROW_CHECK(o.depth_encoding == "16UC1" || o.depth_transport == "raw")
      << "compressedDepth of 32FC1 is lossy; this writer compresses 16UC1 only";
  const std::string& storage = impl.options.storage;
  THROW_CHECK(storage == "rosbag" || storage == "mcap" || storage == "sqlite3")
      << "storage '" << storage << "' (rosbag, mcap or sqlite3)";
  if (storage == "rosbag") {
    impl.output.emplace(path);
    try {
      impl.locked_bag.Open(impl.output->temp_path().string(), rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      internal::ThrowBagWriteError(*impl.output, e);
    }
    impl.bag().setCompression(impl.options.lz4 ? rosbag::compression::LZ4
                                               : rosbag::compression::Uncompressed);
  } else {
    McapWriteOptions mcap;
    mcap.compression = impl.options.lz4 ? "zstd" : "none";
    impl.ros2 = std::make_unique<Rosbag2Writer>(path, storage, mcap);
  }
  if (impl.options.write_tf_static) impl.WriteTfStatic();
}

RosCameraBagWriter::~RosCameraBagWriter() = default;

void RosCameraBagWriter::WriteDepth(const DepthImage& depth, uint64_t record_time_ns) {
  Impl& impl = *impl_;
  THROW_CHECK(std::abs(depth.depth_units_m - 0.001) < 1e-12)
      << "16UC1 depth is millimetres (REP 118); got units of " << depth.depth_units_m << " m";
  const Intrinsics& intrinsics =
      impl.options.aligned_depth ? impl.geometry.color_intrinsics : impl.geometry.depth_intrinsics;
  if (impl.options.depth_encoding == "32FC1") {
    // Metres, NaN where there is no depth (as Gazebo's and ZED's drivers publish).
    THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1 millimetres";
    cv::Mat metres;
    depth.data.convertTo(metres, CV_32FC1, 1e-3);
    metres.setTo(NAN, depth.data == 0);
    impl.WriteFrame(impl.depth_topic, "raw", impl.depth_frame, intrinsics, metres, CV_32FC1,
                    "32FC1", depth.stamp, record_time_ns, &impl.last_depth_ns, &impl.depth_seq);
    return;
  }
  impl.WriteFrame(impl.depth_topic, impl.options.depth_transport, impl.depth_frame, intrinsics,
                  depth.data, CV_16UC1, "16UC1", depth.stamp, record_time_ns, &impl.last_depth_ns,
                  &impl.depth_seq);
}

void RosCameraBagWriter::WriteColor(const ColorImage& color, uint64_t record_time_ns) {
  Impl& impl = *impl_;
  impl.WriteFrame(impl.color_topic, impl.options.color_transport, impl.color_frame,
                  impl.geometry.color_intrinsics, color.data, CV_8UC3, "rgb8", color.stamp,
                  record_time_ns, &impl.last_color_ns, &impl.color_seq);
}

void RosCameraBagWriter::WriteTransform(const std::string& parent, const std::string& child,
                                        const Rigid3d& parent_from_child, double stamp_ms,
                                        uint64_t record_time_ns) {
  THROW_CHECK(!impl_->closed) << "writer is closed";
  ros::Time time;
  time.fromNSec(record_time_ns);
  tf2_msgs::TFMessage message;
  message.transforms.push_back(
      Stamped(parent, child, parent_from_child, internal::RosTimeFromMs(stamp_ms)));
  impl_->Write("/tf", time, message);
}

void RosCameraBagWriter::Close() {
  Impl& impl = *impl_;
  THROW_CHECK(!impl.closed) << "writer is closed";
  if (impl.ros2) {
    impl.ros2->Close();
    impl.closed = true;
    return;
  }
  try {
    impl.locked_bag.Close();
  } catch (const rosbag::BagException& e) {
    internal::ThrowBagWriteError(*impl.output, e);
  }
  impl.closed = true;
  impl.output->Commit();
}

void WriteRosCameraBag(const fs::path& path, const RgbdGeometry& geometry,
                       const std::vector<RgbdFrame>& frames, const RosCameraBagOptions& options) {
  RosCameraBagWriter writer(path, geometry, options);
  constexpr uint64_t kFramePeriodNs = 33333333;  // 30 fps
  for (size_t k = 0; k < frames.size(); ++k) {
    const uint64_t t = 1000 + k * kFramePeriodNs;
    writer.WriteDepth(frames[k].depth, t);
    writer.WriteColor(frames[k].color, t + 1000000);
  }
  writer.Close();
}

}  // namespace rgbdcal
