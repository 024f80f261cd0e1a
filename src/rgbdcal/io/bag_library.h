// The ROS bag library, shared by the readers and writers of io/ (internal: nothing outside io/
// includes ROS headers).
#pragma once

#include <rosbag/bag.h>

#include <memory>
#include <mutex>

namespace rgbdcal::internal {

// rosbag::Bag creates and destroys its encryptor through pluginlib's class loader on open and
// close, and that registry is not thread-safe: concurrent opens fail with "no factory exists for
// rosbag::NoEncryptor". Every open and close in the process goes through this lock. The first
// call also turns the library's own log off: it prints what it finds wrong on stderr before it
// throws the exception that becomes our one error line.
std::mutex& BagLibraryMutex();

// A rosbag::Bag created and destroyed under BagLibraryMutex() (its constructor loads the
// encryptor plugin; its destructor closes the file and unloads it).
class LockedBag {
 public:
  LockedBag();
  ~LockedBag();
  LockedBag(const LockedBag&) = delete;
  LockedBag& operator=(const LockedBag&) = delete;
  rosbag::Bag& get() const { return *bag_; }

 private:
  std::unique_ptr<rosbag::Bag> bag_;
};

}  // namespace rgbdcal::internal
