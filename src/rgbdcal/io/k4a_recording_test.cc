#include "rgbdcal/io/k4a_recording.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using testing::SameBits;
using testing::TempDir;

// An Azure Kinect-like unit in NFOV_UNBINNED and 720p: rational lenses of the size such a unit's
// calibration states, and the colour camera 32 mm beside the depth camera, tilted by 6 degrees.
RgbdGeometry KinectGeometry(int depth_width = 640, int depth_height = 576) {
  RgbdGeometry geometry;
  Intrinsics& depth = geometry.depth_intrinsics;
  depth.width = depth_width;
  depth.height = depth_height;
  depth.fx = 504.3 * depth_width / 640.0;
  depth.fy = 504.4 * depth_width / 640.0;
  depth.cx = (depth_width - 1) / 2.0 + 1.7;
  depth.cy = (depth_height - 1) / 2.0 - 3.2;
  depth.model = DistortionModel::kRationalPolynomial;
  depth.coeffs = {5.2, 3.4, 0.00002, -0.00005, 0.17, 5.5, 5.2, 0.9};
  Intrinsics& color = geometry.color_intrinsics;
  color.width = 1280;
  color.height = 720;
  color.fx = 605.2;
  color.fy = 604.9;
  color.cx = 638.1;
  color.cy = 366.4;
  color.model = DistortionModel::kRationalPolynomial;
  color.coeffs = {0.5157, -2.6167, 0.0007, -0.0002, 1.5485, 0.3964, -2.4426, 1.4748};
  geometry.color_from_depth = Rigid3d::FromTranslationEulerXyzDeg(
      Eigen::Vector3d(-0.0320, -0.0020, 0.0040), 6.0, -0.3, 0.1);
  return geometry;
}

// Depth with every value (big-endian order matters) and a smooth colour picture (JPEG keeps it).
std::vector<RgbdFrame> Frames(const RgbdGeometry& geometry, int count) {
  std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, count, 3);
  for (int k = 0; k < count; ++k) {
    cv::Mat& rgb = frames[k].color.data;
    for (int v = 0; v < rgb.rows; ++v) {
      for (int u = 0; u < rgb.cols; ++u) {
        rgb.at<cv::Vec3b>(v, u) =
            cv::Vec3b(static_cast<uint8_t>(u * 255 / rgb.cols),
                      static_cast<uint8_t>(v * 255 / rgb.rows), static_cast<uint8_t>(40 + 20 * k));
      }
    }
    frames[k].depth.depth_units_m = 0.001;
  }
  return frames;
}

void ExpectSameIntrinsics(const Intrinsics& read, const Intrinsics& written) {
  EXPECT_EQ(read.width, written.width);
  EXPECT_EQ(read.height, written.height);
  EXPECT_NEAR(read.fx, written.fx, 1e-9);
  EXPECT_NEAR(read.fy, written.fy, 1e-9);
  EXPECT_NEAR(read.cx, written.cx, 1e-9);
  EXPECT_NEAR(read.cy, written.cy, 1e-9);
  EXPECT_EQ(read.model, written.model);
  EXPECT_EQ(read.coeffs, written.coeffs);
}

double MeanAbsDifference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  const cv::Scalar mean = cv::mean(difference);
  return (mean[0] + mean[1] + mean[2]) / 3;
}

struct Case {
  std::string color_format;
  std::string depth_mode;
  int depth_width, depth_height;
  double color_tolerance;  // mean absolute difference per channel, levels
};

class K4aRoundTrip : public ::testing::TestWithParam<Case> {};

// What the writer stores (as k4arecorder lays it out) reads back: the geometry through the
// calibration's per-mode conversion and back, depth bit for bit (stored big-endian), colour
// exactly in BGRA and within what NV12's chroma subsampling and JPEG lose, and the device times.
TEST_P(K4aRoundTrip, FramesAndGeometryReadBack) {
  const Case& c = GetParam();
  TempDir dir("k4a_round_trip");
  const RgbdGeometry geometry = KinectGeometry(c.depth_width, c.depth_height);
  const std::vector<RgbdFrame> frames = Frames(geometry, 3);
  K4aWriterOptions options;
  options.color_format = c.color_format;
  options.depth_mode = c.depth_mode;
  options.device_serial = "000123456789";
  WriteK4aRecording(dir / "view.mkv", geometry, frames, options);

  const std::unique_ptr<RgbdSource> source = OpenRgbdSource(dir / "view.mkv");
  ASSERT_EQ(source->NumFrames(), 3u);
  ExpectSameIntrinsics(source->geometry().depth_intrinsics, geometry.depth_intrinsics);
  ExpectSameIntrinsics(source->geometry().color_intrinsics, geometry.color_intrinsics);
  EXPECT_THAT(source->geometry().color_from_depth,
              Rigid3dNear(geometry.color_from_depth, 1e-12, 1e-12));
  EXPECT_FALSE(source->geometry().depth_aligned_to_color);
  EXPECT_EQ(source->geometry().stereo_baseline_m, 0);  // time of flight: no stereo pair
  EXPECT_TRUE(source->warnings().empty());
  const K4aRecordingInfo& info = dynamic_cast<const K4aRecordingSource&>(*source).info();
  EXPECT_EQ(info.device_serial, "000123456789");
  EXPECT_EQ(info.depth_mode, c.depth_mode);
  EXPECT_EQ(info.color_mode, c.color_format + "_720P");
  EXPECT_EQ(info.color_format, c.color_format);
  EXPECT_NEAR(info.fps, 30, 1e-6);  // a 33333333 ns DefaultDuration
  EXPECT_EQ(info.lens_model, "CALIBRATION_LensDistortionModelBrownConrady");
  for (size_t k = 0; k < 3; ++k) {
    const RgbdFrame frame = source->ReadFrame(k);
    EXPECT_TRUE(SameBits(frame.depth.data, frames[k].depth.data)) << k;
    EXPECT_TRUE(SameBits(source->ReadDepth(k).data, frames[k].depth.data)) << k;
    EXPECT_EQ(frame.depth.depth_units_m, 0.001);
    ASSERT_EQ(frame.color.data.type(), CV_8UC3);
    EXPECT_LE(MeanAbsDifference(frame.color.data, frames[k].color.data), c.color_tolerance) << k;
    // Device time: one second of uptime, then the frame period (33.333 ms at 30 fps).
    EXPECT_NEAR(frame.depth.stamp.timestamp_ms, 1000 + 33.333 * k, 1e-3) << k;
    EXPECT_NEAR(frame.color.stamp.timestamp_ms, frame.depth.stamp.timestamp_ms, 1e-9) << k;
  }
  EXPECT_THROW(source->ReadFrame(3), std::out_of_range);
}

INSTANTIATE_TEST_SUITE_P(Formats, K4aRoundTrip,
                         ::testing::Values(Case{"BGRA", "NFOV_UNBINNED", 640, 576, 0},
                                           Case{"NV12", "NFOV_2X2BINNED", 320, 288, 1.0},
                                           Case{"MJPG", "WFOV_2X2BINNED", 512, 512, 1.5},
                                           Case{"MJPG", "WFOV_UNBINNED", 1024, 1024, 1.5}),
                         [](const auto& info) {
                           return info.param.color_format + "_" + info.param.depth_mode;
                         });

// A calibration.json written by hand, with the numbers the per-mode conversion must give worked
// out from the SDK's rule: cx = cxn * Wb - ox - 0.5, fx = fxn * Wb (Wb x Hb the binned sensor,
// (ox, oy) the crop), and ModelParameters p2 before p1.
json RawCalibration(int color_width, int color_height) {
  const auto camera = [](const char* location, int w, int h, std::vector<double> parameters,
                         std::vector<double> rotation, std::vector<double> translation) {
    return json{{"Location", location},
                {"SensorWidth", w},
                {"SensorHeight", h},
                {"Intrinsics",
                 {{"ModelType", "CALIBRATION_LensDistortionModelBrownConrady"},
                  {"ModelParameterCount", 14},
                  {"ModelParameters", parameters}}},
                {"Rt", {{"Rotation", rotation}, {"Translation", translation}}}};
  };
  const std::vector<double> identity = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  // 0.01 rad about z: cos 0.99995, sin 0.0099998.
  const double co = std::cos(0.01), si = std::sin(0.01);
  return {
      {"CalibrationInformation",
       {{"Cameras",
         {camera("CALIBRATION_CameraLocationD0", 1024, 1024,
                 {0.5, 0.5, 0.49, 0.49, 1, 2, 3, 4, 5, 6, 0, 0, 0.0002, 0.0001}, identity,
                 {0, 0, 0}),
          camera("CALIBRATION_CameraLocationPV0", color_width, color_height,
                 {0.5, 0.5, 0.47, 0.627, 0.1, -0.2, 0.3, 0.05, -0.1, 0.2, 0, 0, -0.0004, 0.0003},
                 {co, -si, 0, si, co, 0, 0, 0, 1}, {-0.032, -0.002, 0.004})}}}}};
}

TEST(K4aCalibration, ModeIntrinsicsAreTheSdksCropAndScale) {
  const RgbdGeometry geometry = internal::K4aGeometryFromCalibration(
      RawCalibration(4096, 3072).dump(), "NFOV_UNBINNED", 1280, 720, "x.mkv");
  const Intrinsics& d = geometry.depth_intrinsics;
  EXPECT_EQ(d.width, 640);
  EXPECT_EQ(d.height, 576);
  EXPECT_DOUBLE_EQ(d.cx, 0.5 * 1024 - 192 - 0.5);  // 319.5
  EXPECT_DOUBLE_EQ(d.cy, 0.5 * 1024 - 180 - 0.5);  // 331.5
  EXPECT_DOUBLE_EQ(d.fx, 0.49 * 1024);
  EXPECT_EQ(d.model, DistortionModel::kRationalPolynomial);
  // k1 k2 p1 p2 k3 k4 k5 k6 from k1..k6 and p2, p1.
  EXPECT_EQ(d.coeffs, (std::array<double, kLensCoefficients>{1, 2, 0.0001, 0.0002, 3, 4, 5, 6}));
  const Intrinsics& c = geometry.color_intrinsics;
  EXPECT_DOUBLE_EQ(c.cx, 0.5 * 1280 - 0.5);       // 639.5
  EXPECT_DOUBLE_EQ(c.cy, 0.5 * 960 - 120 - 0.5);  // 359.5: 720p crops the 4:3 sensor
  EXPECT_DOUBLE_EQ(c.fx, 0.47 * 1280);
  EXPECT_DOUBLE_EQ(c.fy, 0.627 * 960);
  EXPECT_EQ(c.coeffs[2], 0.0003);
  EXPECT_EQ(c.coeffs[3], -0.0004);
  // Rt is depth -> colour here (the depth camera's is the identity).
  EXPECT_THAT(
      geometry.color_from_depth,
      Rigid3dNear(Rigid3d(Eigen::Matrix3d(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ())),
                          Eigen::Vector3d(-0.032, -0.002, 0.004)),
                  1e-12, 1e-12));
  // Binned: the 512x512 binned sensor, cropped by (96, 90).
  const Intrinsics binned =
      internal::K4aGeometryFromCalibration(RawCalibration(4096, 3072).dump(), "NFOV_2X2BINNED",
                                           1920, 1080, "x.mkv")
          .depth_intrinsics;
  EXPECT_EQ(binned.width, 320);
  EXPECT_DOUBLE_EQ(binned.cx, 0.5 * 512 - 96 - 0.5);
  EXPECT_DOUBLE_EQ(binned.fy, 0.49 * 512);
  // A legacy 16:9 colour calibration is padded to 4:3 first: cyn (0.5 * 2304 + 384) / 3072 = 0.5,
  // fyn 0.627 * 0.75.
  const Intrinsics legacy =
      internal::K4aGeometryFromCalibration(RawCalibration(3840, 2160).dump(), "NFOV_UNBINNED", 1280,
                                           720, "x.mkv")
          .color_intrinsics;
  EXPECT_DOUBLE_EQ(legacy.cy, 0.5 * 960 - 120 - 0.5);
  EXPECT_DOUBLE_EQ(legacy.fy, 0.627 * 0.75 * 960);
}

TEST(K4aCalibration, WhatCannotBeReadIsNamed) {
  const auto expect_error = [](const json& calibration, const std::string& mode, int w, int h,
                               const std::string& reason) {
    EXPECT_THAT(
        [&] { internal::K4aGeometryFromCalibration(calibration.dump(), mode, w, h, "v.mkv"); },
        ::testing::ThrowsMessage<InputError>(HasSubstr(reason)))
        << reason;
  };
  const json good = RawCalibration(4096, 3072);
  EXPECT_NO_THROW(
      internal::K4aGeometryFromCalibration(good.dump(), "NFOV_UNBINNED", 1280, 720, "v.mkv"));
  expect_error(good, "PASSIVE_IR_X", 1280, 720, "depth mode 'PASSIVE_IR_X' is not supported");
  expect_error(good, "NFOV_UNBINNED", 1280, 800, "colour 1280x800 is not an Azure Kinect colour");
  json six_kt = good;
  six_kt["CalibrationInformation"]["Cameras"][1]["Intrinsics"]["ModelType"] =
      "CALIBRATION_LensDistortionModelRational6KT";
  expect_error(six_kt, "NFOV_UNBINNED", 1280, 720, "Rational6KT with tangential terms");
  json theta = good;
  theta["CalibrationInformation"]["Cameras"][0]["Intrinsics"]["ModelType"] =
      "CALIBRATION_LensDistortionModelTheta";
  expect_error(theta, "NFOV_UNBINNED", 1280, 720,
               "lens model CALIBRATION_LensDistortionModelTheta");
  json cod = good;
  cod["CalibrationInformation"]["Cameras"][0]["Intrinsics"]["ModelParameters"][10] = 0.01;
  expect_error(cod, "NFOV_UNBINNED", 1280, 720, "centre of distortion is off the principal point");
  json no_color = good;
  no_color["CalibrationInformation"]["Cameras"].erase(1);
  expect_error(no_color, "NFOV_UNBINNED", 1280, 720, "no camera at CALIBRATION_CameraLocationPV0");
  json short_lens = good;
  short_lens["CalibrationInformation"]["Cameras"][0]["Intrinsics"]["ModelParameters"] = {0.5, 0.5};
  expect_error(short_lens, "NFOV_UNBINNED", 1280, 720, "has 2 lens parameters");
  json not_rotation = good;
  not_rotation["CalibrationInformation"]["Cameras"][1]["Rt"]["Rotation"][0] = 2;
  expect_error(not_rotation, "NFOV_UNBINNED", 1280, 720, "Rt.Rotation is not a rotation");
  json small_sensor = good;
  small_sensor["CalibrationInformation"]["Cameras"][0]["SensorWidth"] = 512;
  expect_error(small_sensor, "NFOV_UNBINNED", 1280, 720, "the depth sensor is 512x1024");
  expect_error(json::array(), "NFOV_UNBINNED", 1280, 720, "no CalibrationInformation.Cameras");
  // Values of the wrong kind are named, not cast: a fractional or huge size, a numeric Location.
  json fractional = good;
  fractional["CalibrationInformation"]["Cameras"][0]["SensorWidth"] = 1024.5;
  expect_error(fractional, "NFOV_UNBINNED", 1280, 720,
               "SensorWidth must be a whole number from 0 to 100000");
  json huge = good;
  huge["CalibrationInformation"]["Cameras"][1]["Intrinsics"]["ModelParameterCount"] = 1e300;
  expect_error(huge, "NFOV_UNBINNED", 1280, 720, "ModelParameterCount must be a whole number");
  json numeric_location = good;
  numeric_location["CalibrationInformation"]["Cameras"].insert(
      numeric_location["CalibrationInformation"]["Cameras"].begin(), json{{"Location", 7}});
  numeric_location["CalibrationInformation"]["Cameras"].push_back(5);
  EXPECT_NO_THROW(internal::K4aGeometryFromCalibration(numeric_location.dump(), "NFOV_UNBINNED",
                                                       1280, 720, "v.mkv"));
  EXPECT_THAT([] { internal::K4aGeometryFromCalibration("{", "NFOV_UNBINNED", 1280, 720, "v"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("is not valid JSON")));
}

// A depth delay (K4A_DEPTH_DELAY_NS) shifts depth's device times; the captures pair as the SDK's
// playback pairs them, on times with the delay taken out.
TEST(K4aRecording, CapturesPairAcrossTheDepthDelay) {
  TempDir dir("k4a_delay");
  const RgbdGeometry geometry = KinectGeometry();
  const std::vector<RgbdFrame> frames = Frames(geometry, 4);
  for (const int64_t delay_ns : {int64_t{-25000000}, int64_t{25000000}}) {
    K4aWriterOptions options;
    options.color_format = "BGRA";
    options.depth_delay_ns = delay_ns;
    WriteK4aRecording(dir / "delay.mkv", geometry, frames, options);
    const K4aRecordingSource source(dir / "delay.mkv");
    EXPECT_EQ(source.info().depth_delay_ns, delay_ns);
    ASSERT_EQ(source.NumFrames(), 4u) << delay_ns;
    EXPECT_TRUE(source.warnings().empty());
    for (size_t k = 0; k < 4; ++k) {
      const RgbdFrame frame = source.ReadFrame(k);
      EXPECT_TRUE(SameBits(frame.depth.data, frames[k].depth.data)) << k;
      EXPECT_TRUE(SameBits(frame.color.data, frames[k].color.data)) << k;
      EXPECT_NEAR(frame.depth.stamp.timestamp_ms - frame.color.stamp.timestamp_ms, delay_ns * 1e-6,
                  1e-3);
    }
  }
}

class K4aBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    K4aWriterOptions options;
    options.color_format = "MJPG";
    WriteK4aRecording(dir_ / "good.mkv", KinectGeometry(), Frames(KinectGeometry(), 3), options);
    std::ifstream in(dir_ / "good.mkv", std::ios::binary);
    bytes_.assign(std::istreambuf_iterator<char>(in), {});
  }
  fs::path Write(const std::string& bytes) const {
    const fs::path path = dir_ / "bad.mkv";
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  void ExpectError(const std::string& bytes, const std::string& reason) const {
    const fs::path path = Write(bytes);
    try {
      K4aRecordingSource source(path);
      for (size_t k = 0; k < source.NumFrames(); ++k) source.ReadFrame(k);
      ADD_FAILURE() << "no error; expected '" << reason << "'";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(reason));
      EXPECT_EQ(e.file(), path);
    }
  }
  // `bytes` with the first `from` replaced by `to` (same length, so offsets stay).
  static std::string Replace(std::string bytes, const std::string& from, const std::string& to) {
    EXPECT_EQ(from.size(), to.size());
    const size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? bytes : bytes.replace(at, from.size(), to);
  }
  std::string With(const std::string& from, const std::string& to) const {
    return Replace(bytes_, from, to);
  }
  TempDir dir_{"k4a_bad"};
  std::string bytes_;
};

TEST_F(K4aBadInput, EachProblemIsNamed) {
  ExpectError("", "is empty");
  ExpectError("not a matroska file at all", "is not a Matroska (.mkv) file");
  ExpectError(With("matroska", std::string("webm\0\0\0\0", 8)), "is a 'webm' document");
  // A track is found by its K4A_*_TRACK tag, else by its name: both renamed, it is gone.
  ExpectError(Replace(With("DEPTH", "DEPTX"), "K4A_DEPTH_TRACK", "K4A_DEPTX_TRACK"),
              "has no DEPTH track");
  ExpectError(Replace(With("COLOR", "COLOX"), "K4A_COLOR_TRACK", "K4A_COLOX_TRACK"),
              "has no COLOR track");
  ExpectError(With("b16g", "Y16 "), "DEPTH track: fourcc 'Y16 ' is not supported");
  ExpectError(With("V_MS/VFW/FOURCC", std::string("V_UNCOMPRESSED\0", 15)),
              "COLOR track: codec 'V_UNCOMPRESSED' is not supported");
  ExpectError(With("NFOV_UNBINNED", "WFOV_UNBINNED"), "DEPTH track is 640x576 but WFOV_UNBINNED");
  // calibration.json is found by the K4A_CALIBRATION_FILE tag's attachment, else by its name.
  ExpectError(Replace(With("calibration.json", "calibrationXjson"), "K4A_CALIBRATION_FILE",
                      "K4A_CALIBRATION_FILX"),
              "has no calibration.json attachment");
  ExpectError(With("CALIBRATION_CameraLocationPV0", "CALIBRATION_CameraLocationPV9"),
              "no camera at CALIBRATION_CameraLocationPV0");
  // The tag's value follows its name: TagString's ID, an 8-byte size of 1, then "0".
  const std::string delay =
      std::string("K4A_DEPTH_DELAY_NS") + std::string("\x44\x87\x01\0\0\0\0\0\0\x01", 10);
  ExpectError(With(delay + "0", delay + "x"), "K4A_DEPTH_DELAY_NS is 'x', not an integer");
}

// A recording the recorder did not finish reads up to its last whole frame, with a warning; a
// frame damaged inside is that frame's error.
TEST_F(K4aBadInput, ACutRecordingReadsToItsLastWholeFrame) {
  const std::string cut = bytes_.substr(0, bytes_.size() - 1000);
  const K4aRecordingSource source(Write(cut));
  EXPECT_EQ(source.NumFrames(), 2u);
  EXPECT_THAT(source.warnings(), ::testing::Contains(HasSubstr("cut short")));
  EXPECT_NO_THROW(source.ReadFrame(1));
  // Every prefix: an error naming the file, or frames that read; nothing else (ASan: no overrun).
  for (size_t size = 0; size < bytes_.size(); size += bytes_.size() / 251) {
    const fs::path path = Write(bytes_.substr(0, size));
    try {
      const K4aRecordingSource prefix(path);
      for (size_t k = 0; k < prefix.NumFrames(); ++k) prefix.ReadFrame(k);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path) << size;
    }
  }
}

TEST_F(K4aBadInput, ADamagedJpegIsItsFramesError) {
  // The last frame's JPEG start marker (OpenCV's JPEGs begin FF D8 FF E0 00 10 "JFIF").
  std::string bytes = bytes_;
  const size_t jfif = bytes.rfind("JFIF");
  ASSERT_NE(jfif, std::string::npos);
  bytes[jfif - 6] = '\x00';
  const K4aRecordingSource source(Write(bytes));
  ASSERT_EQ(source.NumFrames(), 3u);
  EXPECT_NO_THROW(source.ReadFrame(0));
  EXPECT_THAT([&] { source.ReadFrame(2); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("COLOR frame 2 is not a whole JPEG")));
  EXPECT_NO_THROW(source.ReadDepth(2));  // its depth is whole
}

TEST(K4aWriter, RefusesWhatTheDeviceCannotRecord) {
  TempDir dir("k4a_writer");
  RgbdGeometry geometry = KinectGeometry();
  const std::vector<RgbdFrame> frames = Frames(geometry, 1);
  K4aWriterOptions options;
  options.depth_mode = "WFOV_UNBINNED";  // 1024x1024, not the frames' 640x576
  EXPECT_THROW(WriteK4aRecording(dir / "a.mkv", geometry, frames, options), std::invalid_argument);
  options = {};
  options.color_format = "YUY2";
  EXPECT_THROW(WriteK4aRecording(dir / "a.mkv", geometry, frames, options), std::invalid_argument);
  geometry.color_intrinsics.model = DistortionModel::kInverseBrownConrady;
  EXPECT_THROW(WriteK4aRecording(dir / "a.mkv", geometry, frames, {}), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "a.mkv"));
  EXPECT_TRUE(IsK4aRecordingPath("x/VIEW.MKV"));
  EXPECT_FALSE(IsK4aRecordingPath("x/view.bag"));
}

}  // namespace
}  // namespace rgbdcal
