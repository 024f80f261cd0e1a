// The ROS bag library and the ROS types both bag layouts share, for the readers and writers of
// io/ (internal: nothing outside io/ includes ROS headers).
#pragma once

#include <geometry_msgs/Transform.h>
#include <ros/time.h>
#include <rosbag/bag.h>

#include <memory>
#include <mutex>
#include <string>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/util/atomic_file.h"

namespace rgbdcal::internal {

// rosbag::Bag creates and destroys its encryptor through pluginlib's class loader on open and
// close, and that registry is not thread-safe: concurrent opens fail with "no factory exists for
// rosbag::NoEncryptor". Every open and close in the process goes through this lock. The first
// call also turns the library's own log off: it prints what it finds wrong on stderr before it
// throws the exception that becomes our one error line.
std::mutex& BagLibraryMutex();

// A rosbag::Bag created and destroyed under BagLibraryMutex() (its constructor loads the
// encryptor plugin; its destructor closes the file and unloads it). It is created at the first
// get(): loading the plugin crawls every ROS package's manifest, which a reader or writer of ROS 2
// recordings, or one refusing a file before it opens it, has no need of.
class LockedBag {
 public:
  LockedBag() = default;
  ~LockedBag();
  LockedBag(const LockedBag&) = delete;
  LockedBag& operator=(const LockedBag&) = delete;
  rosbag::Bag& get() const;
  // get().open and get().close under BagLibraryMutex(); they throw what rosbag throws.
  void Open(const std::string& file, uint32_t mode) const;
  void Close() const;

 private:
  mutable std::once_flag created_;
  mutable std::unique_ptr<rosbag::Bag> bag_;
};

// The InputError of a failed write into `output`'s temporary file. rosbag reports a full disk as
// a failed compression or write: it says so when it is.
[[noreturn]] void ThrowBagWriteError(const AtomicOutputPath& output, const rosbag::BagException& e);

// A frame's header stamp from its timestamp in milliseconds.
ros::Time RosTimeFromMs(double timestamp_ms);

// geometry_msgs/Transform <-> Rigid3d. FromRosTransform throws std::invalid_argument for a
// rotation that is not a quaternion (zero, not finite) or a translation that is not finite.
geometry_msgs::Transform ToRosTransform(const Rigid3d& transform);
Rigid3d FromRosTransform(const geometry_msgs::Transform& transform);

}  // namespace rgbdcal::internal
