// The body of the recording fuzzers: opens a file as RgbdSource readers do and reads everything a
// command would (every frame, the framesets, the geometry, a robot's pose from the tf). Every
// input must either be read or be rejected with InputError; anything else is a finding.
#pragma once

#include <filesystem>

#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::fuzz {

inline void ReadRecordingFully(const std::filesystem::path& path) {
  try {
    BagReaderOptions options;
    options.require_depth_and_color = false;
    options.read_metadata = true;
    const RealSenseBagReader reader(path, options);
    for (const BagStreamInfo& stream : reader.info().streams) {
      for (size_t k = 0; k < stream.frame_count; ++k) {
        try {
          reader.ReadFrame(stream, k);
        } catch (const InputError&) {
          // A bad frame; the others may still be readable.
        }
      }
    }
    if (reader.FindStream(StreamType::kDepth) && reader.FindStream(StreamType::kColor)) {
      reader.Geometry();
      if (reader.info().layout != "realsense") {
        try {  // a robot's pose from the tf, at a frame's stamp
          const double stamp_ms = reader.ReadFrameSet(0).frame.color.stamp.timestamp_ms;
          reader.RecordedTransform("base_link", "tool0", stamp_ms);
        } catch (const InputError&) {
        }
      }
      for (size_t k = 0; k < reader.FrameSetCount(); ++k) {
        try {
          reader.ReadFrameSet(k);
        } catch (const InputError&) {
        }
      }
    }
  } catch (const InputError&) {
  }
}

}  // namespace rgbdcal::fuzz
