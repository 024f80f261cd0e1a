// Azure Kinect recordings (k4arecorder's .mkv; Orbbec Femto's K4A wrapper writes the same): a
// Matroska file with a COLOR and a DEPTH video track, the device's factory calibration as the
// calibration.json attachment, and K4A_* tags naming the modes.
//
// What is read (the layout of the Azure Kinect Sensor SDK's recorder, documented in its
// "recording file format" page and its playback code):
//  - DEPTH: 16-bit depth in millimetres along Z, 0 = none, stored big-endian (fourcc b16g).
//  - COLOR: MJPG, NV12, YUY2 or BGRA (V_MS/VFW/FOURCC tracks with a BITMAPINFOHEADER).
//  - calibration.json: per camera (CALIBRATION_CameraLocationD0 depth, ...PV0 colour) the
//    full-sensor intrinsics, normalised by the sensor size from its top-left pixel's corner, and
//    Rt (world -> camera; the depth camera is the world). Each recording mode crops and scales
//    the sensor; the intrinsics are converted to the mode's image (K4A_DEPTH_MODE, the colour
//    track's size) with pixel centres at integer coordinates. The lens model the SDK calls
//    Brown-Conrady is OpenCV's rational model (k1..k6, p1, p2; stored p2 before p1).
//  - Captures pair a colour and a depth block whose device times (K4A_DEPTH_DELAY_NS applied) are
//    within half a frame period, as the SDK's playback pairs them.
// Refused, with the reason: a recording without a COLOR or DEPTH track (PASSIVE_IR mode) or
// without calibration, the early devices' Rational6KT lens with tangential terms, a centre of
// distortion off the principal point (codx, cody), other modes and codecs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rgbdcal/io/rgbd_source.h"

namespace rgbdcal {

// True for a path that names a Matroska recording (.mkv).
bool IsK4aRecordingPath(const std::filesystem::path& path);
// The depth mode of a depth image of that size (NFOV_UNBINNED for 640x576, ...); "" if none.
std::string K4aDepthModeOfSize(int width, int height);
// Whether the device's colour camera has that resolution.
bool IsK4aColorSize(int width, int height);

struct K4aRecordingInfo {
  std::string device_serial;  // K4A_DEVICE_SERIAL_NUMBER ("" if absent)
  std::string depth_mode;     // K4A_DEPTH_MODE: NFOV_UNBINNED, NFOV_2X2BINNED, WFOV_...
  std::string color_mode;     // K4A_COLOR_MODE, e.g. MJPG_720P
  std::string color_format;   // the COLOR track's fourcc: MJPG, NV12, YUY2 or BGRA
  double fps = 0;             // from the video tracks' DefaultDuration
  int64_t start_offset_ns = 0;
  int64_t depth_delay_ns = 0;  // K4A_DEPTH_DELAY_NS: depth's device time minus colour's
  size_t color_blocks = 0;
  size_t depth_blocks = 0;
  uint64_t file_size_bytes = 0;
  double duration_s = 0;   // first to last frameset
  std::string lens_model;  // calibration.json's ModelType of the colour camera
  std::vector<std::string> warnings;
};

class K4aRecordingSource : public RgbdSource {
 public:
  // Indexes the recording (reads its headers and every block's header, not the images). Throws
  // InputError naming the file for: a missing, empty or non-Matroska file, a damaged element, no
  // COLOR or DEPTH track, unknown codecs or modes, no or unreadable calibration.json, an
  // unsupported lens, or no colour and depth pair. A recording cut short (the recorder died) is
  // read up to its last whole block, with a warning.
  explicit K4aRecordingSource(const std::filesystem::path& path);
  ~K4aRecordingSource() override;

  const std::filesystem::path& path() const override;
  const RgbdGeometry& geometry() const override;
  size_t NumFrames() const override;
  RgbdFrame ReadFrame(size_t k) const override;
  DepthImage ReadDepth(size_t k) const override;
  std::vector<std::string> warnings() const override;
  const K4aRecordingInfo& info() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct K4aWriterOptions {
  // K4A_DEPTH_MODE; the depth image's size must be the mode's (NFOV_UNBINNED 640x576,
  // NFOV_2X2BINNED 320x288, WFOV_2X2BINNED 512x512, WFOV_UNBINNED 1024x1024).
  std::string depth_mode = "NFOV_UNBINNED";
  std::string color_format = "MJPG";  // MJPG, NV12 or BGRA; the colour height names the mode
  int jpeg_quality = 95;
  int fps = 30;
  int64_t depth_delay_ns = 0;
  std::string device_serial = "000000000000";
};

// Writes `frames` (depth in millimetres) as k4arecorder does, with `geometry`'s intrinsics and
// extrinsics as the calibration.json of a device (the inverse of the reader's per-mode
// conversion: what is read back is `geometry`). The lenses must be none or rational_polynomial
// (Brown-Conrady with k4..k6 zero is one), the colour size one of the device's (1280x720,
// 1920x1080, 2560x1440, 2048x1536, 3840x2160, 4096x3072). Throws InputError naming the file if it
// cannot be written, std::invalid_argument for geometry or frames the format cannot hold.
void WriteK4aRecording(const std::filesystem::path& path, const RgbdGeometry& geometry,
                       const std::vector<RgbdFrame>& frames, const K4aWriterOptions& options = {});

namespace internal {

// The geometry a calibration.json gives for `depth_mode` and a colour image of color_width x
// color_height (stereo_baseline_m 0: a time-of-flight camera has none). Throws InputError naming
// `file` (and calibration.json) for what it cannot read.
RgbdGeometry K4aGeometryFromCalibration(const std::string& calibration_json,
                                        const std::string& depth_mode, int color_width,
                                        int color_height, const std::filesystem::path& file);
// The calibration.json that K4aGeometryFromCalibration reads back as `geometry`.
std::string K4aCalibrationJson(const RgbdGeometry& geometry, const std::string& depth_mode);

}  // namespace internal
}  // namespace rgbdcal
