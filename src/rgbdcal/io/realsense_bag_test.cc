#include "rgbdcal/io/realsense_bag.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include <opencv2/core.hpp>

#include <sys/resource.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <map>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"

#include <atomic>

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using testing::BrokenBagSpec;
using ::testing::HasSubstr;
using testing::SameBits;
using testing::TempDir;

fs::path SourceDir() {
  const char* dir = std::getenv("RGBDCAL_SOURCE_DIR");
  return dir ? fs::path(dir) : fs::path(".");
}

// --- Round trips ---------------------------------------------------------------------------------

struct RoundTripCase {
  PixelFormat format;
  bool lz4;
  int frames;
};

class BagRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

// Every encoding, compressed and not, several frame counts: what the writer stores the reader
// returns bit for bit (pixels, stamps, intrinsics, depth units) and the extrinsics to rounding.
TEST_P(BagRoundTrip, ReaderReturnsWhatTheWriterWrote) {
  const RoundTripCase c = GetParam();
  TempDir dir("bag_roundtrip");
  const fs::path path = dir / "roundtrip.bag";
  const RgbdGeometry geometry = testing::D415Geometry(64, 48);
  // The stream under test is colour for colour formats, infrared for Y8/Y16, depth for Z16.
  const bool is_color = c.format == PixelFormat::kRgb8 || c.format == PixelFormat::kBgr8 ||
                        c.format == PixelFormat::kRgba8 || c.format == PixelFormat::kBgra8 ||
                        c.format == PixelFormat::kYuyv || c.format == PixelFormat::kUyvy;
  const StreamType type = c.format == PixelFormat::kZ16 ? StreamType::kDepth
                          : is_color                    ? StreamType::kColor
                                                        : StreamType::kInfrared;
  std::mt19937 rng(static_cast<unsigned>(c.frames * 31 + static_cast<int>(c.format)));
  BagWriterOptions options;
  options.lz4 = c.lz4;
  options.depth_units_m = 0.0001;
  std::vector<cv::Mat> written_depth, written_test;
  std::vector<FrameStamp> stamps;
  {
    RealSenseBagWriter writer(path, options);
    const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                       geometry.depth_intrinsics, Rigid3d::Identity());
    const int color =
        writer.AddStream(StreamType::kColor, 0, is_color ? c.format : PixelFormat::kRgb8,
                         geometry.color_intrinsics, geometry.color_from_depth);
    const int test = type == StreamType::kDepth ? depth
                     : type == StreamType::kColor
                         ? color
                         : writer.AddStream(StreamType::kInfrared, 1, c.format,
                                            geometry.depth_intrinsics, Rigid3d::Identity());
    for (int k = 0; k < c.frames; ++k) {
      const FrameStamp stamp{static_cast<uint64_t>(7 + k), 123456.789 + 33.333333 * k};
      stamps.push_back(stamp);
      written_depth.push_back(testing::RandomPixels(64, 48, CV_16UC1, rng));
      const uint64_t t = 1 + static_cast<uint64_t>(k) * 33333333;
      writer.WriteFrame(depth, written_depth.back(), stamp, t);
      if (test != depth) {
        written_test.push_back(testing::RandomPixels(64, 48, PixelFormatCvType(c.format), rng));
        writer.WriteFrame(test, written_test.back(), stamp, t + 5);
      }
      if (color != test) {
        writer.WriteFrame(color, testing::RandomPixels(64, 48, CV_8UC3, rng), stamp, t + 7);
      }
    }
    writer.Close();
  }
  if (type == StreamType::kDepth) written_test = written_depth;

  const RealSenseBagReader reader(path);
  const BagInfo& info = reader.info();
  EXPECT_EQ(info.file_version, 4u);
  EXPECT_EQ(info.compression, c.lz4 ? "lz4" : "none");
  EXPECT_EQ(info.device.name, "Intel RealSense D415");
  EXPECT_EQ(info.device.product_id, "0AD3");
  EXPECT_DOUBLE_EQ(info.depth_units_m, static_cast<float>(0.0001));
  EXPECT_EQ(info.depth_units_source, "trailer");
  EXPECT_FLOAT_EQ(info.options.at(0).at("Stereo Baseline"), 55.0f);
  EXPECT_TRUE(info.warnings.empty()) << info.warnings.front();

  const BagStreamInfo* stream = nullptr;
  for (const BagStreamInfo& s : info.streams) {
    if (s.type == type && s.format == c.format) stream = &s;
  }
  ASSERT_NE(stream, nullptr);
  EXPECT_EQ(stream->frame_count, static_cast<size_t>(c.frames));
  EXPECT_EQ(stream->fps, 30);
  EXPECT_EQ(stream->intrinsics,
            type == StreamType::kColor ? geometry.color_intrinsics : geometry.depth_intrinsics);
  for (int k = 0; k < c.frames; ++k) {
    const VideoFrame frame = reader.ReadFrame(*stream, static_cast<size_t>(k));
    EXPECT_TRUE(SameBits(frame.data, written_test[static_cast<size_t>(k)])) << "frame " << k;
    EXPECT_EQ(frame.format, c.format);
    EXPECT_EQ(frame.stamp.frame_number, stamps[static_cast<size_t>(k)].frame_number);
    // Stamps are stored as ROS time, i.e. at nanosecond resolution.
    EXPECT_NEAR(frame.stamp.timestamp_ms, stamps[static_cast<size_t>(k)].timestamp_ms, 1e-6);
  }
  EXPECT_THROW(reader.ReadFrame(*stream, static_cast<size_t>(c.frames)), std::out_of_range);
  const RgbdGeometry read_geometry = reader.Geometry();
  EXPECT_EQ(read_geometry.depth_intrinsics, geometry.depth_intrinsics);
  EXPECT_EQ(read_geometry.color_intrinsics, geometry.color_intrinsics);
  EXPECT_THAT(read_geometry.color_from_depth, Rigid3dNear(geometry.color_from_depth, 1e-15, 0));
  EXPECT_NEAR(read_geometry.stereo_baseline_m, 0.055, 1e-7);
}

std::vector<RoundTripCase> AllRoundTripCases() {
  std::vector<RoundTripCase> cases;
  for (PixelFormat format : {PixelFormat::kZ16, PixelFormat::kY16, PixelFormat::kY8,
                             PixelFormat::kRgb8, PixelFormat::kBgr8, PixelFormat::kRgba8,
                             PixelFormat::kBgra8, PixelFormat::kYuyv, PixelFormat::kUyvy}) {
    for (bool lz4 : {true, false}) {
      for (int frames : {1, 3}) cases.push_back({format, lz4, frames});
    }
  }
  cases.push_back({PixelFormat::kZ16, true, 12});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, BagRoundTrip, ::testing::ValuesIn(AllRoundTripCases()),
                         [](const auto& info) {
                           return std::string(PixelFormatName(info.param.format)) +
                                  (info.param.lz4 ? "_lz4_" : "_none_") +
                                  std::to_string(info.param.frames);
                         });

TEST(BagWriter, RgbdFramesRoundTripThroughFramesets) {
  TempDir dir("bag_framesets");
  const RgbdGeometry geometry = testing::D415Geometry(80, 60);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 5, 3);
  WriteRgbdBag(dir / "view.bag", geometry, frames);
  const RealSenseBagReader reader(dir / "view.bag");
  ASSERT_EQ(reader.FrameSetCount(), 5u);
  for (size_t k = 0; k < 5; ++k) {
    const RealSenseBagReader::FrameSet set = reader.ReadFrameSet(k);
    EXPECT_EQ(set.color_index, k);
    EXPECT_NEAR(set.gap_ms, 1.0, 1e-9);
    EXPECT_TRUE(SameBits(set.frame.depth.data, frames[k].depth.data));
    EXPECT_TRUE(SameBits(set.frame.color.data, frames[k].color.data));
    EXPECT_EQ(set.frame.depth.stamp.frame_number, frames[k].depth.stamp.frame_number);
    EXPECT_EQ(set.frame.color.stamp.frame_number, frames[k].color.stamp.frame_number);
    EXPECT_DOUBLE_EQ(set.frame.depth.depth_units_m, static_cast<float>(0.001));
    // The depth alone, as the temporal filter reads the frames before the one evaluated.
    const DepthImage depth = reader.ReadDepthFrame(k);
    EXPECT_TRUE(SameBits(depth.data, frames[k].depth.data));
    EXPECT_EQ(depth.stamp.frame_number, frames[k].depth.stamp.frame_number);
    EXPECT_EQ(depth.stamp.timestamp_ms, set.frame.depth.stamp.timestamp_ms);
    EXPECT_EQ(depth.depth_units_m, set.frame.depth.depth_units_m);
    EXPECT_TRUE(SameBits(OpenRgbdSource(dir / "view.bag")->ReadDepth(k).data, depth.data));
  }
  EXPECT_THROW(reader.ReadDepthFrame(5), std::out_of_range);
}

// Colour frames that arrive late (capture time 20 ms after their exposure) still pair with the
// depth frame of the same timestamp, as the SDK's syncer pairs them, not with the nearest arrival.
TEST(BagWriter, FramesetsPairByFrameTimestamp) {
  TempDir dir("bag_sync");
  const RgbdGeometry geometry = testing::D415Geometry(16, 12);
  {
    RealSenseBagWriter writer(dir / "late.bag");
    const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                       geometry.depth_intrinsics, Rigid3d::Identity());
    const int color = writer.AddStream(StreamType::kColor, 0, PixelFormat::kRgb8,
                                       geometry.color_intrinsics, geometry.color_from_depth);
    for (int k = 0; k < 4; ++k) {
      const double stamp_ms = 1000 + 33.3 * k;
      const uint64_t t = 1000 + static_cast<uint64_t>(k) * 33300000;
      writer.WriteFrame(depth, cv::Mat(12, 16, CV_16UC1, cv::Scalar(500 + k)),
                        {static_cast<uint64_t>(k), stamp_ms}, t);
      writer.WriteFrame(color, cv::Mat(12, 16, CV_8UC3, cv::Scalar(k, k, k)),
                        {static_cast<uint64_t>(k), stamp_ms}, t + 20000000);
    }
    writer.Close();
  }
  const RealSenseBagReader reader(dir / "late.bag");
  for (size_t k = 0; k < 4; ++k) {
    const RealSenseBagReader::FrameSet set = reader.ReadFrameSet(k);
    EXPECT_EQ(set.color_index, k);
    EXPECT_NEAR(set.gap_ms, 0, 1e-6);
    EXPECT_EQ(set.frame.color.data.at<cv::Vec3b>(0, 0)[0], k);
  }
}

// A colour stream whose frames were all lost pairs with no depth frame: no framesets, and asking
// for one is out of range (found by fuzzing: the nearest colour frame of none was frame -1).
TEST(BagBadInput, AColourStreamWithoutFramesGivesNoFramesets) {
  TempDir dir("bag_no_colour_frames");
  const RgbdGeometry geometry = testing::D415Geometry(16, 12);
  {
    RealSenseBagWriter writer(dir / "depth_only.bag");
    const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                       geometry.depth_intrinsics, Rigid3d::Identity());
    writer.AddStream(StreamType::kColor, 0, PixelFormat::kRgb8, geometry.color_intrinsics,
                     geometry.color_from_depth);
    for (int k = 0; k < 2; ++k) {
      writer.WriteFrame(depth, cv::Mat(12, 16, CV_16UC1, cv::Scalar(500)),
                        {static_cast<uint64_t>(k), 1000.0 + 33 * k}, 1000 + k * 33000000ull);
    }
    writer.Close();
  }
  // An RGB-D reader refuses it when opening; one that takes any stream reads the depth.
  EXPECT_THAT([&] { OpenRgbdSource(dir / "depth_only.bag"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("the colour stream has no frames")));
  BagReaderOptions any_stream;
  any_stream.require_depth_and_color = false;
  const RealSenseBagReader reader(dir / "depth_only.bag", any_stream);
  EXPECT_EQ(reader.FrameSetCount(), 0u);
  EXPECT_THROW(reader.ReadFrameSet(0), std::out_of_range);
  EXPECT_NO_THROW(reader.ReadDepthFrame(1));  // the depth itself is there
}

// A recording of one frameset: depth of 900 units everywhere and `color` in `format`.
void WriteOneFrameset(const fs::path& path, const RgbdGeometry& geometry, PixelFormat format,
                      const cv::Mat& color) {
  RealSenseBagWriter writer(path);
  const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                     geometry.depth_intrinsics, Rigid3d::Identity());
  const int color_stream = writer.AddStream(StreamType::kColor, 0, format,
                                            geometry.color_intrinsics, geometry.color_from_depth);
  writer.WriteFrame(depth,
                    cv::Mat(geometry.depth_intrinsics.height, geometry.depth_intrinsics.width,
                            CV_16UC1, cv::Scalar(900)),
                    {}, 10);
  writer.WriteFrame(color_stream, color, {}, 20);
  writer.Close();
}

TEST(BagWriter, ColourFormatsAreConvertedToRgbInFramesets) {
  TempDir dir("bag_bgr");
  const RgbdGeometry geometry = testing::D415Geometry(16, 12);
  std::mt19937 rng(5);
  const cv::Mat bgra = testing::RandomPixels(16, 12, CV_8UC4, rng);
  WriteOneFrameset(dir / "bgra.bag", geometry, PixelFormat::kBgra8, bgra);
  const RealSenseBagReader reader(dir / "bgra.bag");
  const cv::Mat rgb = reader.ReadFrameSet(0).frame.color.data;
  ASSERT_EQ(rgb.type(), CV_8UC3);
  const cv::Vec4b in = bgra.at<cv::Vec4b>(3, 5);
  const cv::Vec3b out = rgb.at<cv::Vec3b>(3, 5);
  EXPECT_EQ(out[0], in[2]);
  EXPECT_EQ(out[1], in[1]);
  EXPECT_EQ(out[2], in[0]);
}

// 4:2:2 colour (YUYV, UYVY: the SDK's recordings without its "full" format conversion) arrives
// in framesets as RGB by ITU-R BT.601 at video range. The image: a colour per pixel pair (which
// share their chroma), encoded here by the standard's forward equations; decoded, each pixel is
// within 2 levels of its colour (8-bit rounding twice), for colours across the gamut.
TEST(BagWriter, YuvColourIsConvertedToRgbInFramesets) {
  TempDir dir("bag_yuv");
  const int width = 16, height = 12;
  const RgbdGeometry geometry = testing::D415Geometry(width, height);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> level(0, 255);
  cv::Mat3b rgb(height, width);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; u += 2) {
      const cv::Vec3b colour(static_cast<uint8_t>(level(rng)), static_cast<uint8_t>(level(rng)),
                             static_cast<uint8_t>(level(rng)));
      rgb(v, u) = rgb(v, u + 1) = colour;
    }
  }
  rgb(0, 0) = rgb(0, 1) = cv::Vec3b(255, 255, 255);
  rgb(0, 2) = rgb(0, 3) = cv::Vec3b(0, 0, 0);
  const auto encode = [&](bool yuyv) {
    cv::Mat yuv(height, width, CV_8UC2);
    const auto byte = [](double x) {
      return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0, 255.0)));
    };
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; u += 2) {
        const cv::Vec3b c = rgb(v, u);
        const double r = c[0] / 255.0, g = c[1] / 255.0, b = c[2] / 255.0;
        const uint8_t y = byte(16 + 65.481 * r + 128.553 * g + 24.966 * b);
        const uint8_t cb = byte(128 - 37.797 * r - 74.203 * g + 112.0 * b);
        const uint8_t cr = byte(128 + 112.0 * r - 93.786 * g - 18.214 * b);
        // YUYV: Y0 U Y1 V; UYVY: U Y0 V Y1 (two bytes per pixel).
        uint8_t* p = yuv.ptr<uint8_t>(v) + 2 * u;
        if (yuyv) {
          p[0] = y, p[1] = cb, p[2] = y, p[3] = cr;
        } else {
          p[0] = cb, p[1] = y, p[2] = cr, p[3] = y;
        }
      }
    }
    return yuv;
  };
  for (const PixelFormat format : {PixelFormat::kYuyv, PixelFormat::kUyvy}) {
    const fs::path path = dir / (std::string(PixelFormatName(format)) + ".bag");
    WriteOneFrameset(path, geometry, format, encode(format == PixelFormat::kYuyv));
    const RealSenseBagReader reader(path);
    ASSERT_NE(reader.FindStream(StreamType::kColor), nullptr);
    EXPECT_EQ(reader.FindStream(StreamType::kColor)->format, format);
    const cv::Mat decoded = reader.ReadFrameSet(0).frame.color.data;
    ASSERT_EQ(decoded.type(), CV_8UC3);
    int worst = 0;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        for (int k = 0; k < 3; ++k) {
          worst = std::max(worst, std::abs(decoded.at<cv::Vec3b>(v, u)[k] - rgb(v, u)[k]));
        }
      }
    }
    EXPECT_LE(worst, 2) << PixelFormatName(format);
  }
}

// An odd width cannot be 4:2:2 (two pixels share their chroma): one clear error, not OpenCV's.
TEST(BagBadInput, YuvColourOfOddWidthIsNamed) {
  TempDir dir("bag_yuv_odd");
  const RgbdGeometry geometry = testing::D415Geometry(15, 12);
  WriteOneFrameset(dir / "odd.bag", geometry, PixelFormat::kYuyv,
                   cv::Mat(12, 15, CV_8UC2, cv::Scalar(128, 128)));
  EXPECT_THAT([&] { RealSenseBagReader reader(dir / "odd.bag"); },
              ::testing::ThrowsMessage<InputError>(
                  ::testing::AllOf(HasSubstr("odd.bag"), HasSubstr("Color_0/info/camera_info"),
                                   HasSubstr("a YUYV stream must have an even width"))));
}

// What the SDK's reader relies on (realsense.md A.4, A.13): the topic names, types and md5 sums,
// static messages at TIME_MIN, depth images with the units trailer. Read with the ROS bag library
// itself, independently of our reader.
TEST(BagWriter, TopicsTypesAndMd5sumsMatchTheSpecification) {
  TempDir dir("bag_topics");
  const RgbdGeometry geometry = testing::D415Geometry(32, 24);
  WriteRgbdBag(dir / "view.bag", geometry, testing::RandomRgbdFrames(geometry, 2, 9));
  rosbag::Bag bag((dir / "view.bag").string());
  std::map<std::string, std::pair<std::string, std::string>> seen;  // topic -> (type, md5)
  std::map<std::string, std::string> definitions;
  for (const rosbag::ConnectionInfo* connection : rosbag::View(bag).getConnections()) {
    seen[connection->topic] = {connection->datatype, connection->md5sum};
    definitions[connection->datatype] = connection->msg_def;
  }
  const std::string kKeyValue = "cf57fdc6617a881a88c16e768132149c";
  const std::map<std::string, std::pair<std::string, std::string>> expected = {
      {"/file_version", {"std_msgs/UInt32", "304a39449588c7f8ce2df6e8001c5fce"}},
      {"/device_0/info", {"diagnostic_msgs/KeyValue", kKeyValue}},
      {"/device_0/sensor_0/info", {"diagnostic_msgs/KeyValue", kKeyValue}},
      {"/device_0/sensor_1/info", {"diagnostic_msgs/KeyValue", kKeyValue}},
      {"/device_0/sensor_0/option/Depth_Units/value",
       {"std_msgs/Float32", "73fcbf46b49191e672908e50842a83d4"}},
      {"/device_0/sensor_0/option/Depth_Units/description",
       {"std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1"}},
      {"/device_0/sensor_0/option/Stereo_Baseline/value",
       {"std_msgs/Float32", "73fcbf46b49191e672908e50842a83d4"}},
      {"/device_0/sensor_0/option/Stereo_Baseline/description",
       {"std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1"}},
      {"/device_0/sensor_0/post_processing",
       {"std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1"}},
      {"/device_0/sensor_0/Depth_0/info",
       {"realsense_msgs/StreamInfo", "311d7e24eac31bb87271d041bf70ff7d"}},
      {"/device_0/sensor_0/Depth_0/info/camera_info",
       {"sensor_msgs/CameraInfo", "c9a58c1b0b154e0e6da7578cb991d214"}},
      {"/device_0/sensor_0/Depth_0/tf/0",
       {"geometry_msgs/Transform", "ac9eff44abf714214112b05d54a3cf9b"}},
      {"/device_0/sensor_0/Depth_0/image/data",
       {"sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743"}},
      {"/device_0/sensor_0/Depth_0/image/metadata", {"diagnostic_msgs/KeyValue", kKeyValue}},
      {"/device_0/sensor_1/Color_0/info",
       {"realsense_msgs/StreamInfo", "311d7e24eac31bb87271d041bf70ff7d"}},
      {"/device_0/sensor_1/Color_0/info/camera_info",
       {"sensor_msgs/CameraInfo", "c9a58c1b0b154e0e6da7578cb991d214"}},
      {"/device_0/sensor_1/Color_0/tf/0",
       {"geometry_msgs/Transform", "ac9eff44abf714214112b05d54a3cf9b"}},
      {"/device_0/sensor_1/Color_0/image/data",
       {"sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743"}},
      {"/device_0/sensor_1/Color_0/image/metadata", {"diagnostic_msgs/KeyValue", kKeyValue}},
  };
  EXPECT_EQ(seen, expected);
  EXPECT_THAT(definitions["realsense_msgs/StreamInfo"], HasSubstr("uint32 fps"));
  EXPECT_THAT(definitions["realsense_msgs/StreamInfo"], HasSubstr("bool is_recommended"));
  EXPECT_THAT(definitions["sensor_msgs/Image"], HasSubstr("uint8[] data"));

  // Static information at TIME_MIN = (0 s, 1 ns); frames later.
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery("/device_0/info"))) {
    EXPECT_EQ(m.getTime(), ros::Time(0, 1));
  }
  // Depth images: frame_id "1" and 4 trailing bytes beyond the standard Image (A.5); the standard
  // message type still reads them.
  for (const rosbag::MessageInstance& m :
       rosbag::View(bag, rosbag::TopicQuery("/device_0/sensor_0/Depth_0/image/data"))) {
    EXPECT_GT(m.getTime(), ros::Time(0, 1));
    const auto image = m.instantiate<sensor_msgs::Image>();
    ASSERT_TRUE(image);
    EXPECT_EQ(image->header.frame_id, "1");
    EXPECT_EQ(image->encoding, "mono16");
    EXPECT_EQ(m.size(), ros::serialization::serializationLength(*image) + 4);
  }
}

// The ROS bag library's plugin registry is not thread-safe; readers and writers on several threads
// at once (the pipeline's parallel views) must still work.
TEST(BagWriter, ConcurrentWritersAndReadersWork) {
  TempDir dir("bag_threads");
  const RgbdGeometry geometry = testing::D415Geometry(16, 12);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 6);
  ParallelFor(
      16,
      [&](size_t i) { WriteRgbdBag(dir / ("v" + std::to_string(i) + ".bag"), geometry, frames); },
      {4});
  std::atomic<int> read{0};
  ParallelFor(64,
              [&](size_t i) {
                const RealSenseBagReader reader(dir / ("v" + std::to_string(i % 16) + ".bag"));
                read += static_cast<int>(reader.ReadFrameSet(1).frame.depth.width() == 16);
              },
              {4});
  EXPECT_EQ(read.load(), 64);
}

TEST(BagWriter, AbandonedWriterLeavesNoFile) {
  TempDir dir("bag_abandoned");
  const RgbdGeometry geometry = testing::D415Geometry(16, 12);
  {
    RealSenseBagWriter writer(dir / "partial.bag");
    const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                       geometry.depth_intrinsics, Rigid3d::Identity());
    writer.WriteFrame(depth, cv::Mat(12, 16, CV_16UC1, cv::Scalar(1)), {}, 1);
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  EXPECT_THROW(RealSenseBagWriter(dir / "missing" / "x.bag"), InputError);
}

// A write that fails part-way (here the file-size limit, as a full disk would) is one InputError
// naming the recording, leaves no file, and does not end the process: rosbag's own destructor
// would close the failed bag again and throw out of it.
TEST(BagWriter, AFailedWriteIsAnErrorAndLeavesNoFile) {
  TempDir dir("bag_full");
  const RgbdGeometry geometry = testing::D415Geometry(320, 240);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 4, 5);
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  void (*previous)(int) = std::signal(SIGXFSZ, SIG_IGN);  // a failed write, not a signal
  rlimit limit = saved;
  limit.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limit), 0);
  std::string error;
  for (bool lz4 : {true, false}) {
    BagWriterOptions options;
    options.lz4 = lz4;
    try {
      WriteRgbdBag(dir / "view.bag", geometry, frames, options);
    } catch (const InputError& e) {
      error = e.what();
    }
    EXPECT_THAT(error, ::testing::StartsWith((dir / "view.bag").string() + ": cannot write: "))
        << "lz4 " << lz4;
    EXPECT_TRUE(fs::is_empty(dir.path())) << "lz4 " << lz4;
    error.clear();
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previous);
  // Within the limit the same writer works.
  WriteRgbdBag(dir / "view.bag", geometry, frames);
  EXPECT_EQ(RealSenseBagReader(dir / "view.bag").FrameSetCount(), 4u);
}

// --- A recording made by the real SDK (tests/data/realsense/README.md)
// -----------------------------

// Reference values from the recording's own documentation and an independent decoding of its
// messages (realsense.md A.2, A.9, A.10 quote the same file).
TEST(RealSenseSample, ReadsTheSdkRecording) {
  const fs::path path = SourceDir() / "tests/data/realsense/single_depth_color_640x480.bag";
  ASSERT_TRUE(fs::exists(path)) << path;
  BagReaderOptions options;
  options.read_metadata = true;
  const RealSenseBagReader reader(path, options);
  const BagInfo& info = reader.info();
  EXPECT_EQ(info.file_version, 3u);
  EXPECT_EQ(info.compression, "lz4");
  EXPECT_EQ(info.device.product_id, "0B07");
  EXPECT_THAT(info.device.name, HasSubstr("D435"));
  EXPECT_EQ(info.device.firmware_version, "05.09.14.00");
  EXPECT_EQ(info.sensor_names.at(0), "Stereo Module");
  EXPECT_EQ(info.sensor_names.at(1), "RGB Camera");
  // Old files have no trailer: units come from the "Depth Units" option (with spaces: SDK < 2.26).
  EXPECT_EQ(info.depth_units_source, "option");
  EXPECT_NEAR(info.depth_units_m, 0.001, 1e-9);

  const BagStreamInfo* depth = reader.FindStream(StreamType::kDepth);
  const BagStreamInfo* color = reader.FindStream(StreamType::kColor);
  ASSERT_TRUE(depth && color);
  EXPECT_EQ(depth->frame_count, 2u);
  EXPECT_EQ(color->frame_count, 1u);
  EXPECT_EQ(depth->fps, 6);
  EXPECT_EQ(depth->format, PixelFormat::kZ16);
  EXPECT_EQ(color->format, PixelFormat::kRgb8);
  EXPECT_EQ(depth->intrinsics.width, 640);
  EXPECT_EQ(depth->intrinsics.height, 480);
  EXPECT_EQ(depth->intrinsics.model, DistortionModel::kBrownConrady);
  EXPECT_EQ(color->intrinsics.model, DistortionModel::kBrownConrady);  // 2018 SDKs wrote this

  // Depth -> colour extrinsics of the sample D435 (A.9): t = (0.01431, 0.00060, 0.00061) m and
  // q = (-5.3e-5, 0.00646, 0.00515, 0.99997).
  const Rigid3d color_from_depth = reader.Geometry().color_from_depth;
  EXPECT_NEAR(color_from_depth.translation.x(), 0.01431, 5e-6);
  EXPECT_NEAR(color_from_depth.translation.y(), 0.00060, 5e-6);
  EXPECT_NEAR(color_from_depth.translation.z(), 0.00061, 5e-6);
  const Rigid3d expected_rotation = Rigid3d::FromQuaternionXyzw(-5.3e-5, 0.00646, 0.00515, 0.99997);
  EXPECT_LT(RotationDistanceRad(color_from_depth, expected_rotation), 2e-5);
  // The sample D435's baseline option: 50.17 mm (realsense.md A.7).
  EXPECT_NEAR(reader.Geometry().stereo_baseline_m, 0.05017, 1e-5);

  // Record times (A.2): first depth frame at 1.5 us, colour at 54.4 ms, second depth at 167.9 ms.
  EXPECT_NEAR(depth->first_record_time_s, 1.5e-6, 1e-6);
  EXPECT_NEAR(color->first_record_time_s, 0.0544, 1e-4);
  EXPECT_NEAR(depth->last_record_time_s, 0.1679, 1e-4);

  const VideoFrame first = reader.ReadFrame(*depth, 0);
  EXPECT_EQ(first.stamp.frame_number, 169u);
  EXPECT_EQ(first.data.type(), CV_16UC1);
  EXPECT_EQ(first.data.cols, 640);
  EXPECT_GT(cv::countNonZero(first.data), 640 * 480 / 4);
  // header.stamp is the frame timestamp in ms as ROS time; the metadata's Frame Timestamp is in us.
  ASSERT_TRUE(first.metadata.count("Frame Timestamp"));
  EXPECT_NEAR(first.stamp.timestamp_ms, std::stod(first.metadata.at("Frame Timestamp")) * 1e-3,
              1e-3);
  EXPECT_EQ(reader.ReadFrame(*depth, 1).stamp.frame_number, 170u);
  const RealSenseBagReader::FrameSet set = reader.ReadFrameSet(1);
  EXPECT_EQ(set.color_index, 0u);
  EXPECT_EQ(set.frame.color.data.type(), CV_8UC3);
}

// --- Bad input -----------------------------------------------------------------------------------

void ExpectInputError(const fs::path& path, const std::string& reason_part) {
  try {
    RealSenseBagReader reader(path);
    // Opening may succeed for damage inside frame data; reading every frame must then fail.
    for (const BagStreamInfo& stream : reader.info().streams) {
      for (size_t k = 0; k < stream.frame_count; ++k) reader.ReadFrame(stream, k);
    }
    ADD_FAILURE() << path << ": no error, expected one containing '" << reason_part << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_THAT(e.what(), HasSubstr(reason_part)) << path;
  }
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(BagBadInput, EmptyRandomAndForeignFiles) {
  TempDir dir("bag_bad");
  WriteBytes(dir / "empty.bag", "");
  ExpectInputError(dir / "empty.bag", "empty");
  std::mt19937 rng(1);
  std::string noise(5000, '\0');
  for (char& c : noise) c = static_cast<char>(rng());
  WriteBytes(dir / "noise.bag", noise);
  ExpectInputError(dir / "noise.bag", "not a ROS bag");
  WriteBytes(dir / "v12.bag", "#ROSBAG V1.2\n" + noise);
  ExpectInputError(dir / "v12.bag", "unsupported ROS bag version");
  WriteBytes(dir / "mcap.bag", "\x89MCAP0\r\n" + noise);
  ExpectInputError(dir / "mcap.bag", "rosbag2");
  ExpectInputError(dir / "missing.bag", "does not exist");
  ExpectInputError(dir.path(), "folder");
}

TEST(BagBadInput, TruncatedAtEveryKindOfOffsetIsAClearError) {
  TempDir dir("bag_truncated");
  const RgbdGeometry geometry = testing::D415Geometry(64, 48);
  WriteRgbdBag(dir / "whole.bag", geometry, testing::RandomRgbdFrames(geometry, 3, 4));
  const std::string whole = ReadBytes(dir / "whole.bag");
  // Every 97th offset through the file plus the first and last bytes.
  std::vector<size_t> cuts = {1, 12, 13, 14, 20, 4096, 4100, whole.size() - 1};
  for (size_t cut = 97; cut < whole.size(); cut += 97) cuts.push_back(cut);
  for (size_t cut : cuts) {
    const fs::path path = dir / ("cut_" + std::to_string(cut) + ".bag");
    WriteBytes(path, whole.substr(0, cut));
    try {
      RealSenseBagReader reader(path);
      ADD_FAILURE() << "truncated at " << cut << " of " << whole.size() << " opened without error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
    }
    fs::remove(path);
  }
}

TEST(BagBadInput, CorruptChunkIsNamed) {
  TempDir dir("bag_corrupt");
  const RgbdGeometry geometry = testing::D415Geometry(64, 48);
  WriteRgbdBag(dir / "whole.bag", geometry, testing::RandomRgbdFrames(geometry, 2, 4));
  std::string bytes = ReadBytes(dir / "whole.bag");
  // Overwrite a run of bytes in the middle of the chunk section (past the 4 KiB header).
  for (size_t i = 6000; i < 6400; ++i) bytes[i] = static_cast<char>(0x5a);
  WriteBytes(dir / "corrupt.bag", bytes);
  ExpectInputError(dir / "corrupt.bag", "corrupt");
}

// A connection header without its '=' (a bad-input probe on the SDK's sample): one InputError, and
// nothing of the bag library's own logging on stderr, so the CLI's error stays one line.
TEST(BagBadInput, ABrokenConnectionHeaderIsOneErrorAndNothingOnStderr) {
  TempDir dir("bag_header");
  std::string bytes =
      ReadBytes(SourceDir() / "tests/data/realsense/single_depth_color_640x480.bag");
  // The '=' of a connection record's message_definition field, in the index after the chunks.
  const size_t at = bytes.find("message_definition=string key", 1000000);
  ASSERT_NE(at, std::string::npos);
  bytes[at + std::string("message_definition").size()] = 'f';
  WriteBytes(dir / "header.bag", bytes);
  ::testing::internal::CaptureStderr();
  ExpectInputError(dir / "header.bag", "");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// `bytes` with the 4-byte length field at `at` set to `length`, written to `path`.
void WriteWithLength(const fs::path& path, std::string bytes, size_t at, uint32_t length) {
  std::memcpy(&bytes[at], &length, 4);
  WriteBytes(path, bytes);
}

// A one-frame 64x48 recording, uncompressed so that its messages can be edited in the file.
std::string UncompressedRecording(const TempDir& dir, const RgbdGeometry& geometry) {
  BagWriterOptions options;
  options.lz4 = false;
  WriteRgbdBag(dir / "whole.bag", geometry, testing::RandomRgbdFrames(geometry, 1, 4), options);
  return ReadBytes(dir / "whole.bag");
}

// A connection header field whose length runs past the connection header (found by fuzzing: the
// bag library copied past its buffer): refused before the library reads it.
TEST(BagBadInput, AConnectionHeaderFieldPastItsHeaderIsRefused) {
  TempDir dir("bag_header_length");
  const std::string bytes =
      ReadBytes(SourceDir() / "tests/data/realsense/single_depth_color_640x480.bag");
  const size_t at = bytes.find("message_definition=string key", 1000000);
  ASSERT_NE(at, std::string::npos);
  ASSERT_GE(at, 4u);
  // The field's 4-byte length, just before it: far beyond the connection header.
  WriteWithLength(dir / "length.bag", bytes, at - 4, 1u << 20);
  ExpectInputError(dir / "length.bag", "header field runs past its header");
}

// A camera info whose distortion coefficients D declare a billion doubles (found by fuzzing: ROS
// deserialisation allocated and zeroed gigabytes before noticing the bytes were not there): one
// error, before anything is allocated.
TEST(BagBadInput, ACameraInfoDeclaringMoreThanItHoldsIsRefused) {
  TempDir dir("bag_camera_info_length");
  const RgbdGeometry geometry = testing::D415Geometry(64, 48);
  const std::string bytes = UncompressedRecording(dir, geometry);
  // D follows the distortion model's name: its length (5) is the next 4 bytes.
  const std::string model = std::string(RealSenseDistortionName(geometry.depth_intrinsics.model)) +
                            std::string("\x05\0\0\0", 4);
  const size_t at = bytes.find(model);
  ASSERT_NE(at, std::string::npos);
  WriteWithLength(dir / "length.bag", bytes, at + model.size() - 4, 1u << 30);
  ExpectInputError(dir / "length.bag", "camera info is shorter than the lengths it declares");
}

// A message record's header inside a chunk with a field longer than the header (found by
// fuzzing: the bag library read past the chunk): the scan walks every chunk's records first.
TEST(BagBadInput, ARecordHeaderInsideAChunkIsChecked) {
  TempDir dir("bag_chunk_record");
  const std::string bytes = UncompressedRecording(dir, testing::D415Geometry(64, 48));
  // A message data record's op field (op=0x02), after the first chunk's header.
  const size_t at = bytes.find(std::string("op=\x02", 4), 4096);
  ASSERT_NE(at, std::string::npos);
  WriteWithLength(dir / "record.bag", bytes, at - 4, 1u << 20);
  ExpectInputError(dir / "record.bag", "runs past");
}

TEST(BagBadInput, MissingStreamsCameraInfoAndBadImages) {
  TempDir dir("bag_broken");
  const fs::path path = dir / "broken.bag";
  BrokenBagSpec spec;
  testing::WriteHandBuiltBag(path, spec);
  EXPECT_NO_THROW(RealSenseBagReader{path});  // the hand-built baseline is valid

  spec = {};
  spec.depth_stream = false;
  testing::WriteHandBuiltBag(path, spec);
  ExpectInputError(path, "no depth stream");

  spec = {};
  spec.color_stream = false;
  testing::WriteHandBuiltBag(path, spec);
  ExpectInputError(path, "no colour stream");

  spec = {};
  spec.depth_camera_info = false;
  testing::WriteHandBuiltBag(path, spec);
  ExpectInputError(path, "/device_0/sensor_0/Depth_0/info/camera_info: missing");

  spec = {};
  spec.color_encoding = "yuv411p";
  testing::WriteHandBuiltBag(path, spec);
  ExpectInputError(path, "unknown encoding 'yuv411p'");

  for (int delta : {-7, 5}) {
    spec = {};
    spec.depth_data_bytes_delta = delta;
    testing::WriteHandBuiltBag(path, spec);
    ExpectInputError(path, "step * height");
  }

  spec = {};
  spec.depth_image_width_delta = 2;
  testing::WriteHandBuiltBag(path, spec);
  ExpectInputError(path, "camera_info says 32x24");

  spec = {};
  spec.file_version = false;
  testing::WriteHandBuiltBag(path, spec);
  ExpectInputError(path, "not a RealSense SDK recording");
}

}  // namespace
}  // namespace rgbdcal
