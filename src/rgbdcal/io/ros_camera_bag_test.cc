#include "rgbdcal/io/ros_camera_bag.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/realsense_msgs.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/util/error.h"

// A tf2_msgs/TFMessage whose transform count claims a billion elements that are not there.
struct BogusTfMessage {};
namespace ros::message_traits {
template <>
struct MD5Sum<BogusTfMessage> {
  static const char* value() { return MD5Sum<tf2_msgs::TFMessage>::value(); }
  static const char* value(const BogusTfMessage&) { return value(); }
};
template <>
struct DataType<BogusTfMessage> {
  static const char* value() { return DataType<tf2_msgs::TFMessage>::value(); }
  static const char* value(const BogusTfMessage&) { return value(); }
};
template <>
struct Definition<BogusTfMessage> {
  static const char* value() { return Definition<tf2_msgs::TFMessage>::value(); }
  static const char* value(const BogusTfMessage&) { return value(); }
};
}  // namespace ros::message_traits
namespace ros::serialization {
template <>
struct Serializer<BogusTfMessage> {
  template <typename Stream>
  static void write(Stream& stream, const BogusTfMessage&) {
    stream.next(uint32_t{1000000000});
  }
  static uint32_t serializedLength(const BogusTfMessage&) { return 4; }
};
}  // namespace ros::serialization

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::SameBits;
using testing::TempDir;

Rigid3d Pose(double rx_deg, double ry_deg, double rz_deg, double x, double y, double z) {
  return Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(x, y, z), rx_deg, ry_deg, rz_deg);
}

void ExpectOpenError(const fs::path& path, const std::string& reason_part) {
  try {
    const std::unique_ptr<RgbdSource> source = OpenRgbdSource(path);
    ADD_FAILURE() << path << ": no error, expected one containing '" << reason_part << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_THAT(e.what(), HasSubstr(reason_part)) << path;
  }
}

// --- Frame tree ----------------------------------------------------------------------------------

TEST(FrameTree, LooksUpThroughTheCommonAncestorBothWays) {
  FrameTree tree;
  const Rigid3d link_from_a = Pose(10, 20, 30, 0.1, 0.2, 0.3);
  const Rigid3d a_from_a_optical = Pose(-90, 0, -90, 0, 0, 0);
  const Rigid3d link_from_b = Pose(-5, 3, 1, 0.0, -0.015, 0.001);
  tree.Add("link", "a", link_from_a);
  tree.Add("/a", "a_optical", a_from_a_optical);  // ROS 1's leading slash is the same frame
  tree.Add("link", "b", link_from_b);
  const Rigid3d b_from_a_optical = link_from_b.Inverse() * link_from_a * a_from_a_optical;
  ASSERT_TRUE(tree.Lookup("b", "a_optical"));
  EXPECT_THAT(*tree.Lookup("b", "a_optical"), Rigid3dNear(b_from_a_optical, 1e-12, 1e-12));
  EXPECT_THAT(*tree.Lookup("/a_optical", "b"),
              Rigid3dNear(b_from_a_optical.Inverse(), 1e-12, 1e-12));
  EXPECT_THAT(*tree.Lookup("link", "link"), Rigid3dNear(Rigid3d::Identity(), 0, 0));
  EXPECT_FALSE(tree.Lookup("link", "nowhere"));
  tree.Add("other_root", "c", Rigid3d::Identity());
  EXPECT_FALSE(tree.Lookup("c", "a")) << "two trees do not connect";
  // A later edge for the same child replaces the earlier one.
  tree.Add("link", "b", Rigid3d::Identity());
  EXPECT_THAT(*tree.Lookup("link", "b"), Rigid3dNear(Rigid3d::Identity(), 0, 0));
  EXPECT_THAT(tree.FramesEndingWith("optical"), ::testing::ElementsAre("a_optical"));
}

TEST(FrameTree, ACycleEndsTheWalk) {
  FrameTree tree;
  tree.Add("a", "b", Rigid3d::Identity());
  tree.Add("b", "a", Rigid3d::Identity());
  tree.Add("c", "d", Rigid3d::Identity());
  EXPECT_FALSE(tree.Lookup("a", "d"));
}

// A robot's dynamic tf: interpolated between its samples (translation linearly, rotation by slerp),
// held 0.1 s past its ends and no further; above the lowest common ancestor it does not matter.
TEST(FrameTree, DynamicEdgesAreInterpolatedInTime) {
  FrameTree tree;
  const Rigid3d at_1s = Pose(0, 0, 0, 1.0, 0, 0);
  const Rigid3d at_2s = Pose(0, 0, 90, 2.0, 0, 0);
  tree.AddAt("base_link", "tool0", at_2s, 2.0);  // out of order: sorted on the way in
  tree.AddAt("base_link", "tool0", at_1s, 1.0);
  tree.Add("tool0", "camera_link", Pose(0, 0, 0, 0, 0, 0.05));
  tree.Add("camera_link", "camera_optical", Pose(-90, 0, -90, 0, 0, 0));
  std::string why;
  const std::optional<Rigid3d> middle = tree.LookupAt("base_link", "tool0", 1.5, 0.1, &why);
  ASSERT_TRUE(middle) << why;
  EXPECT_THAT(*middle, Rigid3dNear(Pose(0, 0, 45, 1.5, 0, 0), 1e-12, 1e-12));
  EXPECT_THAT(*tree.LookupAt("base_link", "tool0", 2.05, 0.1, &why), Rigid3dNear(at_2s, 0, 0));
  EXPECT_FALSE(tree.LookupAt("base_link", "tool0", 2.2, 0.1, &why));
  EXPECT_EQ(why, "tf base_link -> tool0 covers 1.000-2.000 s, not 2.200 s");
  // Without a time, the latest sample; below the robot, no time is needed at all.
  EXPECT_THAT(*tree.Lookup("base_link", "tool0"), Rigid3dNear(at_2s, 0, 0));
  ASSERT_TRUE(tree.LookupAt("tool0", "camera_optical", 50.0, 0.1, &why)) << why;
  EXPECT_FALSE(tree.LookupAt("base_link", "flange", 1.5, 0.1, &why));
  EXPECT_EQ(why, "no frame 'flange' in the recording's tf");
  // A static edge replaces the dynamic one.
  tree.Add("base_link", "tool0", Rigid3d::Identity());
  EXPECT_THAT(*tree.LookupAt("base_link", "tool0", 9.0, 0.1, &why),
              Rigid3dNear(Rigid3d::Identity(), 0, 0));
}

// --- Choosing topics -----------------------------------------------------------------------------

RosImageTopic Topic(const std::string& topic, const std::string& encoding, const std::string& frame,
                    bool with_info = true) {
  RosImageTopic image;
  image.topic = topic;
  image.camera_info_topic = with_info ? RosCameraInfoTopicFor(topic) : "";
  image.encoding = encoding;
  image.frame_id = frame;
  image.width = 64;
  image.height = 48;
  image.frames = 3;
  return image;
}

TEST(RosCameraTopics, RawDepthIsPreferredWhenTheTreePlacesIt) {
  EXPECT_EQ(RosCameraInfoTopicFor("/camera/color/image_raw"), "/camera/color/camera_info");
  const std::vector<RosImageTopic> topics = {
      Topic("/camera/aligned_depth_to_color/image_raw", "16UC1", "camera_color_optical_frame"),
      Topic("/camera/color/image_raw", "rgb8", "camera_color_optical_frame"),
      Topic("/camera/depth/image_rect_raw", "16UC1", "camera_depth_optical_frame"),
      Topic("/camera/infra1/image_rect_raw", "mono8", "camera_infra1_optical_frame"),
  };
  const auto placed = [](const std::string&, const std::string&) { return true; };
  RosCameraTopics chosen = ChooseRosCameraTopics(topics, "v.bag", placed);
  EXPECT_EQ(chosen.color, 1);
  EXPECT_EQ(chosen.depth, 2);
  EXPECT_FALSE(chosen.depth_aligned_to_color);
  EXPECT_EQ(chosen.not_read_because,
            (std::vector<std::string>{"depth aligned to colour: the raw depth is read", "", "",
                                      "encoding 'mono8' is neither colour nor depth"}));
  // Without the extrinsics the aligned depth is taken.
  const auto unplaced = [](const std::string&, const std::string&) { return false; };
  chosen = ChooseRosCameraTopics(topics, "v.bag", unplaced);
  EXPECT_EQ(chosen.depth, 0);
  EXPECT_TRUE(chosen.depth_aligned_to_color);
}

// image_transport records one image several ways; the best of them is read: raw, else lossless,
// else JPEG. Each is still one camera (no "several colour topics").
TEST(RosCameraTopics, TheBestTransportOfAnImageIsChosen) {
  auto compressed = [](const std::string& image_topic, const std::string& suffix,
                       const std::string& encoding, const std::string& frame, bool lossless) {
    RosImageTopic topic = Topic(image_topic + suffix, encoding, frame);
    topic.image_topic = image_topic;
    topic.camera_info_topic = RosCameraInfoTopicFor(image_topic);
    topic.compression = lossless ? "png of " + encoding : "jpeg (lossy) of " + encoding;
    topic.lossless = lossless;
    return topic;
  };
  const auto placed = [](const std::string&, const std::string&) { return true; };
  const std::string color = "/camera/color/image_raw", depth = "/camera/depth/image_rect_raw";
  std::vector<RosImageTopic> topics = {
      compressed(color, "/compressed", "bgr8", "color_optical", false),
      compressed(depth, "/compressedDepth", "16UC1", "depth_optical", true),
      Topic(depth, "16UC1", "depth_optical"),
      compressed(color, "/compressed_png", "bgr8", "color_optical", true),
  };
  topics[2].image_topic = depth;
  RosCameraTopics chosen = ChooseRosCameraTopics(topics, "v.bag", placed);
  EXPECT_EQ(chosen.color, 3);  // lossless over JPEG
  EXPECT_EQ(chosen.depth, 2);  // raw over compressedDepth
  EXPECT_EQ(chosen.not_read_because,
            (std::vector<std::string>{
                "its image is read from /camera/color/image_raw/compressed_png (png of bgr8)",
                "its image is read from /camera/depth/image_rect_raw (raw)", "", ""}));
  topics.pop_back();
  topics.erase(topics.begin() + 2);
  chosen = ChooseRosCameraTopics(topics, "v.bag", placed);
  EXPECT_EQ(chosen.color, 0);  // JPEG when nothing else
  EXPECT_EQ(chosen.depth, 1);
}

TEST(RosCameraTopics, WhatCannotBeChosenIsNamed) {
  const auto placed = [](const std::string&, const std::string&) { return true; };
  const auto unplaced = [](const std::string&, const std::string&) { return false; };
  auto expect_error = [](const std::vector<RosImageTopic>& topics, const auto& can_place,
                         const std::string& part) {
    try {
      ChooseRosCameraTopics(topics, "v.bag", can_place);
      ADD_FAILURE() << "no error, expected '" << part << "'";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(part));
      EXPECT_EQ(e.file(), "v.bag");
    }
  };
  const RosImageTopic color = Topic("/cam/color/image_raw", "bgr8", "color");
  const RosImageTopic depth = Topic("/cam/depth/image_rect_raw", "16UC1", "depth");
  expect_error({depth}, placed, "without a colour image topic");
  expect_error(
      {Topic("/a/color/image_raw", "rgb8", "a"), Topic("/b/color/image_raw", "rgb8", "b"), depth},
      placed, "several colour image topics: /a/color/image_raw (rgb8), /b/color");
  expect_error({color, Topic("/cam/depth/image_raw", "16SC1", "depth")}, placed,
               "without a depth image topic");
  expect_error({color, Topic("/cam/depth/image_raw", "16UC1", "depth", false)}, placed,
               "without a camera_info beside them: /cam/depth/image_raw (16UC1)");
  expect_error({color, depth}, unplaced,
               "has no transform to the colour frame 'color': record /tf_static too");
  expect_error({color, depth, Topic("/cam/depth2/image_raw", "mono16", "depth2")}, placed,
               "several depth image topics");
}

// --- Round trips ---------------------------------------------------------------------------------

// The same pinhole and coefficients. The D415's streams state a lens model with zero
// coefficients, which plumb_bob cannot name and which projects as no lens at all.
void ExpectSameCamera(const Intrinsics& read, const Intrinsics& written) {
  EXPECT_EQ(read.width, written.width);
  EXPECT_EQ(read.height, written.height);
  EXPECT_EQ(read.fx, written.fx);
  EXPECT_EQ(read.fy, written.fy);
  EXPECT_EQ(read.cx, written.cx);
  EXPECT_EQ(read.cy, written.cy);
  EXPECT_EQ(read.coeffs, written.coeffs);
  EXPECT_EQ(read.model, DistortionModel::kNone);
}

// Each test runs on each storage a driver's recording can have: ROS 1's bag, and ROS 2's MCAP
// (zstd chunks, as rosbag2 writes by default, and uncompressed) and SQLite.
struct Storage {
  std::string id;  // RosCameraBagOptions::storage
  bool compressed = true;
};
std::string StorageName(const ::testing::TestParamInfo<Storage>& info) {
  return info.param.id + (info.param.compressed ? "" : "_uncompressed");
}

class RosCameraBagTest : public ::testing::TestWithParam<Storage> {
 protected:
  RosCameraBagOptions Options() const {
    RosCameraBagOptions options;
    options.storage = GetParam().id;
    options.lz4 = GetParam().compressed;
    return options;
  }
  // A ROS 1 bag is a file; a ROS 2 recording a folder.
  fs::path Recording(const TempDir& dir, const std::string& name) const {
    return dir / (GetParam().id == "rosbag" ? name + ".bag" : name);
  }
  std::string Layout() const { return GetParam().id == "rosbag" ? "ros" : "ros2"; }
};

INSTANTIATE_TEST_SUITE_P(Storages, RosCameraBagTest,
                         ::testing::Values(Storage{"rosbag"}, Storage{"mcap"},
                                           Storage{"mcap", false}, Storage{"sqlite3"}),
                         StorageName);

// What the writer stores the reader returns: pixels bit for bit, stamps, intrinsics, the depth
// units, and color_from_depth and the baseline through the frame tree to rounding.
TEST_P(RosCameraBagTest, RawDepthRoundTripsAndMatchesTheSdkRecording) {
  TempDir dir("ros_bag_raw");
  const RgbdGeometry geometry = testing::D415Geometry(80, 60);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 4, 7);
  const fs::path path = Recording(dir, "ros");
  WriteRosCameraBag(path, geometry, frames, Options());
  WriteRgbdBag(dir / "sdk.bag", geometry, frames);

  const RealSenseBagReader reader(path);
  const BagInfo& info = reader.info();
  EXPECT_EQ(info.layout, Layout());
  if (GetParam().id != "rosbag") {
    EXPECT_EQ(info.storage, GetParam().id);
    EXPECT_EQ(info.compression, GetParam().id == "mcap" && GetParam().compressed ? "zstd" : "none");
  }
  EXPECT_EQ(info.depth_units_source, "rep118");
  EXPECT_EQ(info.extrinsics_source, "tf: camera_depth_optical_frame -> camera_color_optical_frame");
  EXPECT_EQ(info.baseline_source, "tf: camera_infra1_optical_frame -> camera_infra2_optical_frame");
  EXPECT_TRUE(info.warnings.empty());
  ASSERT_EQ(info.streams.size(), 2u);
  EXPECT_EQ(info.streams[0].topic, "/camera/depth/image_rect_raw");
  EXPECT_EQ(info.streams[1].camera_info_topic, "/camera/color/camera_info");
  EXPECT_EQ(info.streams[0].fps, 30);

  const RgbdGeometry read = reader.Geometry();
  EXPECT_FALSE(read.depth_aligned_to_color);
  EXPECT_NEAR(read.stereo_baseline_m, 0.055, 1e-12);
  EXPECT_THAT(read.color_from_depth, Rigid3dNear(geometry.color_from_depth, 1e-12, 1e-12));
  ExpectSameCamera(read.depth_intrinsics, geometry.depth_intrinsics);
  ExpectSameCamera(read.color_intrinsics, geometry.color_intrinsics);

  // The same frames as an SDK recording: the same framesets and geometry.
  const std::unique_ptr<RgbdSource> ros = OpenRgbdSource(path);
  const std::unique_ptr<RgbdSource> sdk = OpenRgbdSource(dir / "sdk.bag");
  ASSERT_EQ(ros->NumFrames(), 4u);
  ASSERT_EQ(sdk->NumFrames(), 4u);
  EXPECT_THAT(ros->geometry().color_from_depth,
              Rigid3dNear(sdk->geometry().color_from_depth, 1e-12, 1e-12));
  EXPECT_NEAR(ros->geometry().stereo_baseline_m, sdk->geometry().stereo_baseline_m, 1e-9);
  for (size_t k = 0; k < 4; ++k) {
    const RgbdFrame a = ros->ReadFrame(k), b = sdk->ReadFrame(k);
    EXPECT_TRUE(SameBits(a.depth.data, frames[k].depth.data));
    EXPECT_TRUE(SameBits(a.depth.data, b.depth.data));
    EXPECT_TRUE(SameBits(a.color.data, b.color.data));
    EXPECT_DOUBLE_EQ(a.depth.depth_units_m, 0.001);
    EXPECT_NEAR(a.depth.stamp.timestamp_ms, frames[k].depth.stamp.timestamp_ms, 1e-6);
    EXPECT_NEAR(a.color.stamp.timestamp_ms, frames[k].color.stamp.timestamp_ms, 1e-6);
    EXPECT_TRUE(SameBits(ros->ReadDepth(k).data, a.depth.data));
  }
}

// An Azure Kinect's or Orbbec Femto's driver states rational_polynomial lenses (eight
// coefficients): they read back exactly, on every storage, and the aligner uses them.
TEST_P(RosCameraBagTest, RationalLensesRoundTrip) {
  TempDir dir("ros_bag_rational");
  RgbdGeometry geometry = testing::D415Geometry(80, 60);
  geometry.color_intrinsics.model = DistortionModel::kRationalPolynomial;
  geometry.color_intrinsics.coeffs = {0.5157, -2.6167, 0.0007,  -0.0002,
                                      1.5485, 0.3964,  -2.4426, 1.4748};
  geometry.depth_intrinsics.model = DistortionModel::kRationalPolynomial;
  geometry.depth_intrinsics.coeffs = {2.1, 1.3, 0.0001, -0.0003, 0.05, 2.45, 1.9, 0.3};
  ASSERT_TRUE(geometry.color_intrinsics.IsValid());
  ASSERT_TRUE(geometry.depth_intrinsics.IsValid());
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 5);
  const fs::path path = Recording(dir, "ros");
  WriteRosCameraBag(path, geometry, frames, Options());
  const RealSenseBagReader reader(path);
  EXPECT_TRUE(reader.info().warnings.empty());
  EXPECT_EQ(reader.Geometry().color_intrinsics, geometry.color_intrinsics);
  EXPECT_EQ(reader.Geometry().depth_intrinsics, geometry.depth_intrinsics);
  const std::unique_ptr<RgbdSource> source = OpenRgbdSource(path);
  EXPECT_TRUE(SameBits(source->ReadFrame(1).depth.data, frames[1].depth.data));
  // Brown-Conrady stays plumb_bob with five: a rational lens whose k4..k6 are zero reads back as
  // that model, which it is.
  geometry.color_intrinsics.coeffs = {0.1, -0.2, 0.001, 0.002, 0.05, 0, 0, 0};
  WriteRosCameraBag(path, geometry, frames, Options());
  const Intrinsics read = RealSenseBagReader(path).Geometry().color_intrinsics;
  EXPECT_EQ(read.model, DistortionModel::kBrownConrady);
  EXPECT_EQ(read.coeffs, geometry.color_intrinsics.coeffs);
  // The SDK's inverse Brown-Conrady cannot be stated in a camera_info: refused, not renamed.
  geometry.color_intrinsics.model = DistortionModel::kInverseBrownConrady;
  geometry.color_intrinsics.coeffs = {0.1, -0.2, 0.001, 0.002, 0.05};
  EXPECT_THROW(WriteRosCameraBag(dir / "x.bag", geometry, frames, Options()), std::logic_error);
}

// Recorded through image_transport's plugins, the frames read back as the raw ones: depth bit for
// bit (PNG and RVL are lossless), colour bit for bit in PNG, and in JPEG within what the codec
// loses on a smooth picture, with a warning that it is lossy.
TEST_P(RosCameraBagTest, CompressedTopicsReadAsTheRawImages) {
  TempDir dir("ros_bag_compressed");
  const RgbdGeometry geometry = testing::D415Geometry(80, 60);
  std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 3, 13);
  for (size_t k = 0; k < frames.size(); ++k) {
    cv::Mat& color = frames[k].color.data;  // smooth, so that JPEG's loss is small and known
    for (int v = 0; v < color.rows; ++v) {
      for (int u = 0; u < color.cols; ++u) {
        color.at<cv::Vec3b>(v, u) =
            cv::Vec3b(static_cast<uchar>(40 + 2 * u), static_cast<uchar>(30 + 3 * v),
                      static_cast<uchar>(100 + (u + v) / 2 + 10 * static_cast<int>(k)));
      }
    }
    // Runs of invalid depth, as a D415 leaves, for RVL's zero runs.
    frames[k].depth.data(cv::Rect(5, 5, 20, 7)).setTo(0);
  }
  for (const auto& [color_transport, depth_transport] :
       std::vector<std::pair<std::string, std::string>>{
           {"png", "png"}, {"png", "rvl"}, {"jpeg", "rvl"}}) {
    SCOPED_TRACE(color_transport + " colour, " + depth_transport + " depth");
    RosCameraBagOptions options = Options();
    options.color_transport = color_transport;
    options.depth_transport = depth_transport;
    const fs::path path = Recording(dir, "compressed_" + color_transport + depth_transport);
    WriteRosCameraBag(path, geometry, frames, options);

    const RealSenseBagReader reader(path);
    const BagInfo& info = reader.info();
    ASSERT_EQ(info.streams.size(), 2u);
    EXPECT_EQ(info.streams[0].topic, "/camera/depth/image_rect_raw/compressedDepth");
    EXPECT_EQ(info.streams[0].compression, depth_transport + " of 16UC1");
    EXPECT_EQ(info.streams[0].camera_info_topic, "/camera/depth/camera_info");
    EXPECT_EQ(info.streams[1].topic, "/camera/color/image_raw/compressed");
    EXPECT_EQ(info.streams[1].camera_info_topic, "/camera/color/camera_info");
    const bool jpeg = color_transport == "jpeg";
    EXPECT_EQ(info.streams[1].compression, jpeg ? "jpeg (lossy) of rgb8" : "png of rgb8");
    if (jpeg) {
      ASSERT_EQ(info.warnings.size(), 1u);
      EXPECT_THAT(info.warnings[0], HasSubstr("recorded as jpeg (lossy) of rgb8"));
    } else {
      EXPECT_TRUE(info.warnings.empty());
    }
    EXPECT_THAT(reader.Geometry().color_from_depth,
                Rigid3dNear(geometry.color_from_depth, 1e-12, 1e-12));

    const std::unique_ptr<RgbdSource> source = OpenRgbdSource(path);
    ASSERT_EQ(source->NumFrames(), frames.size());
    for (size_t k = 0; k < frames.size(); ++k) {
      const RgbdFrame read = source->ReadFrame(k);
      EXPECT_TRUE(SameBits(read.depth.data, frames[k].depth.data)) << "frame " << k;
      EXPECT_NEAR(read.color.stamp.timestamp_ms, frames[k].color.stamp.timestamp_ms, 1e-6);
      ASSERT_EQ(read.color.data.type(), CV_8UC3);
      if (jpeg) {
        // Quality 95 on this gradient: measured 0.5-0.6 levels mean, a few at most.
        cv::Mat difference;
        cv::absdiff(read.color.data, frames[k].color.data, difference);
        EXPECT_LT(cv::mean(difference.reshape(1))[0], 1.5) << "frame " << k;
        double worst = 0;
        cv::minMaxLoc(difference.reshape(1), nullptr, &worst);
        EXPECT_LE(worst, 12) << "frame " << k;
      } else {
        EXPECT_TRUE(SameBits(read.color.data, frames[k].color.data)) << "frame " << k;
      }
    }
  }
}

// Depth in metres (32FC1, NaN where there is none, as Gazebo's and ZED's drivers publish) reads as
// the millimetres it was written from, bit for bit.
TEST_P(RosCameraBagTest, DepthInMetresReadsAsMillimetres) {
  TempDir dir("ros_bag_32fc1");
  const RgbdGeometry geometry = testing::D415Geometry(48, 36);
  std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 17);
  frames[1].depth.data(cv::Rect(3, 4, 10, 5)).setTo(0);  // no depth: NaN in the recording
  RosCameraBagOptions options = Options();
  options.depth_encoding = "32FC1";
  const fs::path path = Recording(dir, "metres");
  WriteRosCameraBag(path, geometry, frames, options);
  const RealSenseBagReader reader(path);
  EXPECT_EQ(reader.info().depth_units_source, "rep118_metres");
  EXPECT_DOUBLE_EQ(reader.info().depth_units_m, 0.001);
  EXPECT_EQ(reader.info().streams[0].format, PixelFormat::kZ16);
  const std::unique_ptr<RgbdSource> source = OpenRgbdSource(path);
  for (size_t k = 0; k < frames.size(); ++k) {
    const RgbdFrame read = source->ReadFrame(k);
    EXPECT_DOUBLE_EQ(read.depth.depth_units_m, 0.001);
    EXPECT_TRUE(SameBits(read.depth.data, frames[k].depth.data)) << "frame " << k;
  }
}

TEST_P(RosCameraBagTest, AlignedDepthIsReadAsAlignedWithoutExtrinsics) {
  TempDir dir("ros_bag_aligned");
  const RgbdGeometry geometry = testing::D415Geometry(64, 48);
  std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 11);
  std::mt19937 rng(5);
  for (RgbdFrame& frame : frames) {  // depth of the colour size, as the driver aligns it
    frame.depth.data = testing::RandomPixels(geometry.color_intrinsics.width,
                                             geometry.color_intrinsics.height, CV_16UC1, rng);
  }
  RosCameraBagOptions options = Options();
  options.aligned_depth = true;
  options.write_tf_static = false;
  options.camera_namespace = "/wrist";
  const fs::path path = Recording(dir, "aligned");
  WriteRosCameraBag(path, geometry, frames, options);
  const RealSenseBagReader reader(path);
  EXPECT_TRUE(reader.info().depth_aligned_to_color);
  EXPECT_EQ(reader.info().streams[0].topic, "/wrist/aligned_depth_to_color/image_raw");
  // No tf: the baseline is unknown, and the reader says what that costs.
  ASSERT_EQ(reader.info().warnings.size(), 1u);
  EXPECT_THAT(reader.info().warnings[0], HasSubstr("depth filters"));
  const RgbdGeometry read = reader.Geometry();
  EXPECT_TRUE(read.depth_aligned_to_color);
  EXPECT_EQ(read.stereo_baseline_m, 0);
  EXPECT_THAT(read.color_from_depth, Rigid3dNear(Rigid3d::Identity(), 0, 0));
  ExpectSameCamera(read.depth_intrinsics, geometry.color_intrinsics);
  EXPECT_TRUE(SameBits(reader.ReadFrameSet(1).frame.depth.data, frames[1].depth.data));
}

TEST_P(RosCameraBagTest, TheRobotsTfIsReadAtAFramesStamp) {
  TempDir dir("ros_bag_tf");
  const RgbdGeometry geometry = testing::D415Geometry(32, 24);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 3);
  const Rigid3d base_from_tool0 = Pose(10, -20, 170, 0.8, 0.1, 1.2);
  const fs::path path = Recording(dir, "tf");
  {
    RosCameraBagWriter writer(path, geometry, Options());
    for (size_t k = 0; k < frames.size(); ++k) {
      const uint64_t t = 1000 + k * 33333333;
      writer.WriteTransform("base_link", "tool0", base_from_tool0,
                            frames[k].depth.stamp.timestamp_ms - 10, t);
      writer.WriteDepth(frames[k].depth, t + 1);
      writer.WriteColor(frames[k].color, t + 2);
    }
    writer.Close();
  }
  const std::unique_ptr<RgbdSource> source = OpenRgbdSource(path);
  const double stamp_ms = source->ReadFrame(1).color.stamp.timestamp_ms;
  EXPECT_THAT(source->RecordedTransform("base_link", "tool0", stamp_ms),
              Rigid3dNear(base_from_tool0, 1e-12, 1e-12));
  try {
    source->RecordedTransform("base_link", "tool0", stamp_ms + 1000);
    ADD_FAILURE() << "no error a second after the tf";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_THAT(e.what(), HasSubstr("/tf: no base_link -> tool0: tf base_link -> tool0 covers"));
  }
  // An SDK recording holds no robot tf.
  WriteRgbdBag(dir / "sdk.bag", geometry, frames);
  EXPECT_THROW(OpenRgbdSource(dir / "sdk.bag")->RecordedTransform("base_link", "tool0", stamp_ms),
               InputError);
}

// What has no depth in metres has none in millimetres; the rest rounds to the nearest millimetre.
TEST(FloatDepth, MetresRoundToMillimetresAndWhatIsNoDepthIsZero) {
  internal::RsImage image;
  image.encoding = "32FC1";
  const std::vector<float> metres = {1.2344f, 1.2346f, 0.0004f, 0.0006f,  65.535f,   65.6f,
                                     -1.0f,   0.0f,    NAN,     INFINITY, -INFINITY, 1e30f};
  const std::vector<uint16_t> expected = {1234, 1235, 0, 1, 65535, 0, 0, 0, 0, 0, 0, 0};
  image.pixels = cv::Mat(3, 4, CV_32FC1);
  std::memcpy(image.pixels.data, metres.data(), metres.size() * sizeof(float));
  internal::FloatDepthToMillimetres(&image);
  EXPECT_EQ(image.encoding, "16UC1");
  EXPECT_EQ(image.step, 8u);
  ASSERT_EQ(image.pixels.type(), CV_16UC1);
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(image.pixels.at<uint16_t>(static_cast<int>(i / 4), static_cast<int>(i % 4)),
              expected[i])
        << metres[i] << " m";
  }
}

// --- Bad input -----------------------------------------------------------------------------------

sensor_msgs::CameraInfo Info(int width, int height, const std::string& frame) {
  sensor_msgs::CameraInfo info;
  info.header.frame_id = frame;
  info.width = static_cast<uint32_t>(width);
  info.height = static_cast<uint32_t>(height);
  info.distortion_model = "plumb_bob";
  info.D = {0, 0, 0, 0, 0};
  info.K = {40, 0, 16, 0, 40, 12, 0, 0, 1};
  return info;
}

sensor_msgs::Image Image(int width, int height, const std::string& encoding,
                         const std::string& frame) {
  sensor_msgs::Image image;
  image.header.frame_id = frame;
  image.width = static_cast<uint32_t>(width);
  image.height = static_cast<uint32_t>(height);
  image.encoding = encoding;
  const int bytes = encoding == "rgb8" ? 3 : 2;
  image.step = static_cast<uint32_t>(width * bytes);
  image.data.assign(static_cast<size_t>(image.step) * height, 7);
  return image;
}

// A 32x24 aligned-depth recording, written by hand, which `edit` may change before writing.
struct HandBuilt {
  sensor_msgs::Image color = Image(32, 24, "rgb8", "cam_color");
  sensor_msgs::CameraInfo color_info = Info(32, 24, "cam_color");
  sensor_msgs::Image depth = Image(32, 24, "16UC1", "cam_color");
  sensor_msgs::CameraInfo depth_info = Info(32, 24, "cam_color");
  bool bogus_tf = false;
  bool compressed_color = false;  // the colour only as image_raw/compressed
  // More CompressedImage topics, each with one message (topic, format).
  std::vector<std::pair<std::string, std::string>> more_compressed;

  void Write(const fs::path& path) const {
    rosbag::Bag bag(path.string(), rosbag::bagmode::Write);
    const ros::Time t(1, 0);
    for (const auto& [topic, format] : more_compressed) {
      sensor_msgs::CompressedImage message;
      message.format = format;
      message.data = {1, 2, 3};
      bag.write(topic, t, message);
    }
    if (compressed_color) {
      sensor_msgs::CompressedImage jpeg;
      jpeg.format = "jpeg";
      jpeg.data = {0xFF, 0xD8, 0xFF, 0xD9};
      bag.write("/cam/color/image_raw/compressed", t, jpeg);
    } else {
      bag.write("/cam/color/image_raw", t, color);
    }
    bag.write("/cam/color/camera_info", t, color_info);
    bag.write("/cam/aligned_depth_to_color/image_raw", t, depth);
    bag.write("/cam/aligned_depth_to_color/camera_info", t, depth_info);
    if (bogus_tf) bag.write("/tf_static", t, BogusTfMessage{});
    bag.close();
  }
};

// A compressed topic that cannot be read is said in a warning, unless the image it carries is
// read from another topic (`rosbag record -a` records the transports that failed too).
TEST(RosCameraBag, AnUnreadableCompressedTopicIsAWarningUnlessItsImageIsRead) {
  TempDir dir("ros_bag_unreadable");
  const fs::path path = dir / "view.bag";
  HandBuilt bag;
  bag.more_compressed = {{"/cam/color/image_raw/compressedDepth", "rgb8; compressedDepth png"},
                         {"/cam/infra1/image_rect_raw/compressed", "mono8; qoi compressed mono8"}};
  bag.Write(path);
  const RealSenseBagReader reader(path);
  EXPECT_EQ(reader.info().streams[1].topic, "/cam/color/image_raw");
  std::vector<std::string> compressed;  // (the other warning: no tf, so no baseline)
  for (const std::string& warning : reader.info().warnings) {
    if (warning.find("compressed image topic") != std::string::npos) compressed.push_back(warning);
  }
  ASSERT_EQ(compressed.size(), 1u) << ::testing::PrintToString(reader.info().warnings);
  EXPECT_THAT(compressed[0],
              HasSubstr("compressed image topic not read: /cam/infra1/image_rect_raw/compressed "
                        "(sensor_msgs/CompressedImage: compressed images in 'qoi' are not read"));
  // Every image topic, by name, with what became of it.
  const std::vector<BagImageTopic>& topics = reader.info().image_topics;
  ASSERT_EQ(topics.size(), 4u);
  EXPECT_EQ(topics[0].image.topic, "/cam/aligned_depth_to_color/image_raw");
  EXPECT_EQ(topics[0].read_as, "depth");
  EXPECT_EQ(topics[0].image.encoding, "16UC1");
  EXPECT_EQ(topics[0].image.width, 32);
  EXPECT_EQ(topics[0].image.frames, 1u);
  EXPECT_EQ(topics[1].image.topic, "/cam/color/image_raw");
  EXPECT_EQ(topics[1].read_as, "colour");
  EXPECT_EQ(topics[1].not_read_because, "");
  EXPECT_EQ(topics[2].image.topic, "/cam/color/image_raw/compressedDepth");
  EXPECT_EQ(topics[2].read_as, "");
  EXPECT_THAT(topics[2].not_read_because,
              HasSubstr("unreadable: sensor_msgs/CompressedImage: compressedDepth of 'rgb8'"));
  EXPECT_EQ(topics[3].image.topic, "/cam/infra1/image_rect_raw/compressed");
  EXPECT_THAT(topics[3].not_read_because, HasSubstr("unreadable: "));
}

TEST(RosCameraBag, BadCameraInfoImagesAndTfAreNamed) {
  TempDir dir("ros_bag_bad");
  const fs::path path = dir / "view.bag";
  HandBuilt good;
  good.Write(path);
  EXPECT_NO_THROW(OpenRgbdSource(path)->ReadFrame(0));

  HandBuilt bad;
  bad.color_info.K[0] = 0;
  bad.Write(path);
  ExpectOpenError(path, "/cam/color/camera_info: the camera is not calibrated (K is zero)");

  bad = {};
  bad.depth_info.distortion_model = "equidistant";
  bad.depth_info.D = {0.1, 0.01, 0, 0};
  bad.Write(path);
  ExpectOpenError(path, "distortion model 'equidistant' with 4 coefficients is not supported");

  // rational_polynomial: up to 8 coefficients, more only if OpenCV's thin-prism and tilt terms
  // after them are zero; plumb_bob has 5.
  const std::vector<double> kinect = {0.5157, -2.6167, 0.0007,  -0.0002,
                                      1.5485, 0.3964,  -2.4426, 1.4748};
  for (const size_t count : {8u, 14u}) {
    HandBuilt rational;
    rational.color_info.distortion_model = rational.depth_info.distortion_model =
        "rational_polynomial";
    rational.color_info.D = rational.depth_info.D = kinect;
    rational.color_info.D.resize(count, 0.0);
    rational.depth_info.D.resize(count, 0.0);
    rational.Write(path);
    const Intrinsics color = RealSenseBagReader(path).Geometry().color_intrinsics;
    EXPECT_EQ(color.model, DistortionModel::kRationalPolynomial) << count;
    EXPECT_EQ(std::vector<double>(color.coeffs.begin(), color.coeffs.end()), kinect) << count;
  }
  bad = {};
  bad.depth_info.distortion_model = "rational_polynomial";
  bad.depth_info.D = kinect;
  bad.depth_info.D.resize(14, 0.0);
  bad.depth_info.D[8] = 0.001;  // s1
  bad.Write(path);
  ExpectOpenError(path,
                  "distortion model 'rational_polynomial' with 14 coefficients is not supported "
                  "(plumb_bob with up to 5 and rational_polynomial with up to 8 are)");
  bad.depth_info.distortion_model = "plumb_bob";
  bad.depth_info.D = kinect;
  bad.Write(path);
  ExpectOpenError(path, "distortion model 'plumb_bob' with 8 coefficients is not supported");
  // A rational lens that folds the image over (a sign mistyped) is refused, naming why.
  bad.depth_info.distortion_model = "rational_polynomial";
  bad.depth_info.D = {0, 0, 0, 0, 0, 30, 0, 0};  // x / (1 + 30 r2) never reaches the corners
  bad.Write(path);
  ExpectOpenError(path, "invalid intrinsics: the rational_polynomial lens is not invertible");

  bad = {};
  bad.depth_info.binning_x = 2;
  bad.Write(path);
  ExpectOpenError(path, "binning or a region of interest is not supported");

  bad = {};
  bad.color_info.width = 30;
  bad.Write(path);
  ExpectOpenError(path, "/cam/color/image_raw: image is 32x24 but camera_info says 30x24");

  bad = {};
  bad.depth = Image(16, 12, "16UC1", "cam_color");
  bad.depth_info = Info(16, 12, "cam_color");
  bad.Write(path);
  ExpectOpenError(path, "depth in the colour frame 'cam_color' is 16x12, the colour 32x24");

  bad = {};
  bad.compressed_color = true;
  bad.Write(path);
  // An empty JPEG: no topic left to read, and the compressed one named with why it was not read.
  ExpectOpenError(path,
                  "compressed image topics not read: /cam/color/image_raw/compressed "
                  "(sensor_msgs/CompressedImage: JPEG: cut before its frame header)");

  bad = {};
  bad.bogus_tf = true;
  bad.Write(path);
  ExpectOpenError(path, "/tf_static: corrupt data: tf message is shorter than the lengths");

  // A frame's data shorter than its step says is the frame's error, found when it is read.
  bad = {};
  bad.depth.data.resize(bad.depth.data.size() - 2);
  bad.Write(path);
  try {
    OpenRgbdSource(path)->ReadFrame(0);
    ADD_FAILURE() << "no error for a short depth frame";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/cam/aligned_depth_to_color/image_raw frame 0"));
  }
}

}  // namespace
}  // namespace rgbdcal
