#include "rgbdcal/io/bag_library.h"

#include <console_bridge/console.h>

#include <vector>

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

LockedBag::LockedBag() {
  std::lock_guard<std::mutex> lock(BagLibraryMutex());
  bag_ = std::make_unique<rosbag::Bag>();
}

LockedBag::~LockedBag() {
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

}  // namespace rgbdcal::internal
