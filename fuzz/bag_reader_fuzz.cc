// libFuzzer target: the RealSense .bag reader on arbitrary bytes (an SDK recording or a ROS 1
// camera driver's). Every input must either open and decode, or be rejected with InputError;
// anything else (a crash, a sanitizer report, another exception type, a hang) is a finding.
#include <cstdint>
#include <filesystem>

#include "fuzz_util.h"
#include "recording_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The reader takes a path (the ROS bag library reads files), so each input goes through a file.
  static const std::filesystem::path path = rgbdcal::fuzz::ScratchDir() / "input.bag";
  rgbdcal::fuzz::WriteBytes(path, rgbdcal::fuzz::AsText(data, size));
  rgbdcal::fuzz::ReadRecordingFully(path);
  return 0;
}
