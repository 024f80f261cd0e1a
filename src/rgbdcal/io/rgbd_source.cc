#include "rgbdcal/io/rgbd_source.h"

#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/k4a_recording.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/rosbag2.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
namespace {

class BagRgbdSource : public RgbdSource {
 public:
  explicit BagRgbdSource(const fs::path& path) : reader_(path), geometry_(reader_.Geometry()) {}

  const fs::path& path() const override { return reader_.path(); }
  const RgbdGeometry& geometry() const override { return geometry_; }
  size_t NumFrames() const override { return reader_.FrameSetCount(); }
  RgbdFrame ReadFrame(size_t k) const override { return reader_.ReadFrameSet(k).frame; }
  DepthImage ReadDepth(size_t k) const override { return reader_.ReadDepthFrame(k); }
  std::vector<std::string> warnings() const override { return reader_.info().warnings; }
  Rigid3d RecordedTransform(const std::string& target, const std::string& source,
                            double timestamp_ms) const override {
    return reader_.RecordedTransform(target, source, timestamp_ms);
  }

 private:
  RealSenseBagReader reader_;
  RgbdGeometry geometry_;
};

}  // namespace

Rigid3d RgbdSource::RecordedTransform(const std::string& target, const std::string& source,
                                      double) const {
  throw InputError(path(), "holds no tf for " + target + " -> " + source +
                               " (only a ROS camera driver's recording does)");
}

std::unique_ptr<RgbdSource> OpenRgbdSource(const fs::path& path) {
  std::error_code ec;
  if (IsRosbag2Path(path) && fs::exists(path, ec)) return std::make_unique<BagRgbdSource>(path);
  if (fs::is_directory(path, ec)) return std::make_unique<ImageFolderSource>(path);
  if (!fs::exists(path, ec)) throw InputError(path, "does not exist");
  if (IsK4aRecordingPath(path)) return std::make_unique<K4aRecordingSource>(path);
  return std::make_unique<BagRgbdSource>(path);
}

}  // namespace rgbdcal
