// libFuzzer target: a ROS 2 camera driver's recording (an MCAP file, rosbag2's default storage) on
// arbitrary bytes, through the whole reader: the container, the CDR messages, the choice of
// topics and the frame tree. As bag_reader_fuzz, every input is read or rejected with InputError.
#include <cstdint>
#include <filesystem>

#include "fuzz_util.h"
#include "recording_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path = rgbdcal::fuzz::ScratchDir() / "input.mcap";
  rgbdcal::fuzz::WriteBytes(path, rgbdcal::fuzz::AsText(data, size));
  rgbdcal::fuzz::ReadRecordingFully(path);
  return 0;
}
