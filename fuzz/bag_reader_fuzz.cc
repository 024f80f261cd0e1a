// libFuzzer target: the RealSense .bag reader on arbitrary bytes. Every input must either open and
// decode, or be rejected with InputError; anything else (a crash, a sanitizer report, another
// exception type, a hang) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/util/error.h"

namespace {

// The reader takes a path (the ROS bag library reads files), so each input goes through a file.
const std::filesystem::path& InputPath() {
  // In memory-backed /dev/shm where there is one: the file is rewritten for every input.
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm", ec)
                                        ? std::filesystem::path("/dev/shm")
                                        : std::filesystem::temp_directory_path();
  static const std::filesystem::path path =
      dir / ("rgbdcal_bag_fuzz_" + std::to_string(::getpid()) + ".bag");
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  {
    std::ofstream out(InputPath(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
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
