#include "rgbdcal/io/bag_library.h"

#include <console_bridge/console.h>

#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "rgbdcal/util/error.h"

namespace rgbdcal::internal {

std::mutex& BagLibraryMutex() {
  static std::mutex mutex;
  // Every case the library logs also throws, so its own log is turned off, once.
  static const bool quiet = [] {
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
    return true;
  }();
  static_cast<void>(quiet);
  return mutex;
}

rosbag::Bag& LockedBag::get() const {
  std::call_once(created_, [this] {
    std::lock_guard<std::mutex> lock(BagLibraryMutex());
    bag_ = std::make_unique<rosbag::Bag>();
  });
  return *bag_;
}

void LockedBag::Open(const std::string& file, uint32_t mode) const {
  rosbag::Bag& bag = get();
  std::lock_guard<std::mutex> lock(BagLibraryMutex());
  bag.open(file, mode);
}

void LockedBag::Close() const {
  rosbag::Bag& bag = get();
  std::lock_guard<std::mutex> lock(BagLibraryMutex());
  bag.close();
}

LockedBag::~LockedBag() {
  if (!bag_) return;  // never used
  std::lock_guard<std::mutex> lock(BagLibraryMutex());
  try {
    bag_->close();  // a no-op once closed; closes a writer's bag it abandoned
  } catch (...) {
    // rosbag's destructor would try to close it again and throw out of a destructor, which ends
    // the process (a full disk does this). The failed bag is kept, never destroyed, for the rest
    // of the process instead: its buffers and file handle are lost, not the run; the temporary
    // file is still removed. (Kept where the leak checker sees it held.)
    static auto* const failed_bags = new std::vector<std::unique_ptr<rosbag::Bag>>();
    failed_bags->push_back(std::move(bag_));
    return;
  }
  bag_.reset();
}

void ThrowBagWriteError(const AtomicOutputPath& output, const rosbag::BagException& e) {
  std::string why = std::string("cannot write: ") + e.what();
  std::error_code ec;
  const std::filesystem::space_info space =
      std::filesystem::space(output.temp_path().parent_path(), ec);
  if (!ec && space.available < (1u << 20)) why += " (the disk is full)";
  throw InputError(output.path(), why);
}

ros::Time RosTimeFromMs(double timestamp_ms) { return ros::Time().fromSec(timestamp_ms * 1e-3); }

geometry_msgs::Transform ToRosTransform(const Rigid3d& transform) {
  geometry_msgs::Transform tf;
  tf.translation.x = transform.translation.x();
  tf.translation.y = transform.translation.y();
  tf.translation.z = transform.translation.z();
  tf.rotation.x = transform.rotation.x();
  tf.rotation.y = transform.rotation.y();
  tf.rotation.z = transform.rotation.z();
  tf.rotation.w = transform.rotation.w();
  return tf;
}

Rigid3d FromRosTransform(const geometry_msgs::Transform& tf) {
  // q and -q are the same rotation (the SDK may store either, A.9); Rigid3d normalises.
  const Rigid3d transform = Rigid3d::FromQuaternionXyzw(
      tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w,
      Eigen::Vector3d(tf.translation.x, tf.translation.y, tf.translation.z));
  if (!transform.translation.allFinite()) {
    throw std::invalid_argument("translation is not finite");
  }
  return transform;
}

}  // namespace rgbdcal::internal
