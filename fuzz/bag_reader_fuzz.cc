// libFuzzer target: the RealSense .bag reader on arbitrary bytes. Every input must either open and
// decode, or be rejected with InputError; anything else (a crash, a sanitizer report, another
// exception type, a hang) is a finding.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/util/error.h"

namespace {

// The reader takes a path (the ROS bag library reads files), so each input goes through a file.
const std::filesystem::path& InputPath() {
  static const std::filesystem::path path = rgbdcal::fuzz::ScratchDir() / "input.bag";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdcal::fuzz::WriteBytes(InputPath(), rgbdcal::fuzz::AsText(data, size));
  try {
    rgbdcal::BagReaderOptions options;
    options.require_depth_and_color = false;
    options.read_metadata = true;
    const rgbdcal::RealSenseBagReader reader(InputPath(), options);
    for (const rgbdcal::BagStreamInfo& stream : reader.info().streams) {
      for (size_t k = 0; k < stream.frame_count; ++k) {
        try {
          reader.ReadFrame(stream, k);
        } catch (const rgbdcal::InputError&) {
          // A bad frame; the others may still be readable.
        }
      }
    }
    if (reader.FindStream(rgbdcal::StreamType::kDepth) &&
        reader.FindStream(rgbdcal::StreamType::kColor)) {
      reader.Geometry();
      if (reader.info().layout == "ros") {
        try {  // a robot's pose from the tf, at a frame's stamp
          const double stamp_ms = reader.ReadFrameSet(0).frame.color.stamp.timestamp_ms;
          reader.RecordedTransform("base_link", "tool0", stamp_ms);
        } catch (const rgbdcal::InputError&) {
        }
      }
      for (size_t k = 0; k < reader.FrameSetCount(); ++k) {
        try {
          reader.ReadFrameSet(k);
        } catch (const rgbdcal::InputError&) {
        }
      }
    }
  } catch (const rgbdcal::InputError&) {
  }
  return 0;
}
