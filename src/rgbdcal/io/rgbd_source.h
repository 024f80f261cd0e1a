// One interface over every kind of RGB-D recording the tool reads: a RealSense .bag file (or a
// ROS camera driver's recording), an Azure Kinect .mkv, or an image folder (color_NNNN.png,
// depth_NNNN.png, intrinsics.json; see image_folder.h) for users of other cameras (Azure Kinect,
// Orbbec, ZED, ...) and for exports.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

class RgbdSource {
 public:
  virtual ~RgbdSource() = default;

  virtual const std::filesystem::path& path() const = 0;
  // Intrinsics of both streams and color_from_depth; depth_aligned_to_color says whether depth is
  // already in the colour camera.
  virtual const RgbdGeometry& geometry() const = 0;
  // Number of framesets (depth frames, each paired with a colour frame).
  virtual size_t NumFrames() const = 0;
  // Frameset k, colour in RGB. Throws InputError naming the file for unreadable frames and
  // std::out_of_range for k >= NumFrames().
  virtual RgbdFrame ReadFrame(size_t k) const = 0;
  // The depth of frameset k alone, equal to ReadFrame(k).depth; sources override it to skip
  // decoding the colour (the temporal filter reads every frame's depth, one frame's colour).
  virtual DepthImage ReadDepth(size_t k) const { return ReadFrame(k).depth; }
  // Depth filters already applied to the stored depth (image folders written by `export`).
  virtual std::vector<std::string> applied_filters() const { return {}; }
  // Things the reader noticed and worked around (e.g. default depth units).
  virtual std::vector<std::string> warnings() const { return {}; }
  // target_from_source from the recording's own tf at `timestamp_ms` (a ROS camera driver's bag
  // with the robot's /tf: RealSenseBagReader::RecordedTransform). Throws InputError naming the
  // file when the recording holds none or not that one.
  virtual Rigid3d RecordedTransform(const std::string& target, const std::string& source,
                                    double timestamp_ms) const;
};

// Opens `path`: a .bag file (a RealSense SDK recording or a ROS 1 camera driver's), a ROS 2
// recording (a rosbag2 folder with metadata.yaml, or its .mcap or .db3 file), an Azure Kinect or
// Orbbec Femto recording (.mkv, k4a_recording.h), or a folder holding intrinsics.json.
// Throws InputError naming the path if it is neither, or is unreadable.
std::unique_ptr<RgbdSource> OpenRgbdSource(const std::filesystem::path& path);

}  // namespace rgbdcal
