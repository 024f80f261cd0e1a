// libFuzzer target: the MCAP (rosbag2) storage reader on arbitrary bytes. Every input must either
// open, with each message readable or rejected with InputError, or be rejected at open with
// InputError; anything else (a crash, a sanitizer report, another exception type, a hang) is a
// finding.
#include <cstdint>
#include <filesystem>
#include <memory>

#include "fuzz_util.h"
#include "rgbdcal/io/rosbag2_storage.h"
#include "rgbdcal/util/error.h"

namespace {

// The reader takes a path (it reads chunks on demand), so each input goes through a file.
const std::filesystem::path& InputPath() {
  static const std::filesystem::path path = rgbdcal::fuzz::ScratchDir() / "input.mcap";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdcal::fuzz::WriteBytes(InputPath(), rgbdcal::fuzz::AsText(data, size));
  try {
    const std::unique_ptr<rgbdcal::Rosbag2StorageReader> reader =
        rgbdcal::OpenMcapStorage(InputPath());
    FUZZ_CHECK(reader->file_size_bytes() == size);
    uint64_t previous_time_ns = 0;
    for (const rgbdcal::Rosbag2Message& message : reader->messages()) {
      FUZZ_CHECK(message.topic < reader->topics().size());
      FUZZ_CHECK(message.record_time_ns >= previous_time_ns);
      previous_time_ns = message.record_time_ns;
      try {
        reader->Read(message);
      } catch (const rgbdcal::InputError&) {
        // A chunk that no longer reads; the others may still.
      }
    }
  } catch (const rgbdcal::InputError&) {
  }
  return 0;
}
