// libFuzzer target: an Azure Kinect recording (.mkv, k4arecorder's Matroska layout) on arbitrary
// bytes, through the whole reader: the EBML elements, the tracks, tags and calibration.json, the
// block index and every frame's decoding. Every input is read or rejected with InputError.
#include <cstdint>
#include <filesystem>

#include "fuzz_util.h"
#include "rgbdcal/io/k4a_recording.h"
#include "rgbdcal/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path = rgbdcal::fuzz::ScratchDir() / "input.mkv";
  rgbdcal::fuzz::WriteBytes(path, rgbdcal::fuzz::AsText(data, size));
  try {
    const rgbdcal::K4aRecordingSource source(path);
    source.geometry();
    for (size_t k = 0; k < source.NumFrames(); ++k) {
      try {
        source.ReadFrame(k);
      } catch (const rgbdcal::InputError&) {
        // A bad frame; the others may still be readable.
      }
    }
  } catch (const rgbdcal::InputError&) {
  }
  return 0;
}
