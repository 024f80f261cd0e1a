// A ROS 2 recording (rosbag2), as `ros2 bag record -o NAME` writes it: a folder NAME holding
// metadata.yaml and its storage files (NAME_0.mcap, or NAME_0.db3 on Humble; NAME_1... after a
// split). A storage file alone (.mcap, .db3) reads as a recording of that one file.
//
// Here the files of a recording become one: the topics by name, every message in record-time
// order, and a message's serialized bytes on demand (rosbag2_storage.h reads the files). RealSense
// BagReader reads a camera driver's recording through it as the layout "ros2".
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rgbdcal/io/rosbag2_storage.h"

namespace rgbdcal {

// A folder with metadata.yaml, or a file named *.mcap or *.db3. Says nothing of its contents.
bool IsRosbag2Path(const std::filesystem::path& path);

class Rosbag2Recording {
 public:
  struct Message {
    uint32_t topic = 0;  // into topics()
    uint64_t record_time_ns = 0;
    uint32_t file = 0;  // which storage file
    Rosbag2Message stored;
  };

  // Opens every storage file metadata.yaml lists (or the one file given). Throws InputError naming
  // the path for: a folder without metadata.yaml or storage, a metadata.yaml that is not rosbag2's,
  // a storage other than mcap and sqlite3, compressed files or messages (rosbag2's
  // --compression-mode), a listed file that is missing, one topic with two types, and whatever the
  // storage readers refuse.
  explicit Rosbag2Recording(const std::filesystem::path& path);
  ~Rosbag2Recording();
  Rosbag2Recording(Rosbag2Recording&&) noexcept;
  Rosbag2Recording& operator=(Rosbag2Recording&&) noexcept;

  const std::filesystem::path& path() const { return path_; }
  std::string storage_id() const { return storage_id_; }  // "mcap" or "sqlite3"
  std::string compression() const { return compression_; }
  uint64_t file_size_bytes() const { return file_size_bytes_; }
  size_t file_count() const { return files_.size(); }
  const std::vector<Rosbag2Topic>& topics() const { return topics_; }
  const std::vector<Message>& messages() const { return messages_; }
  std::vector<uint8_t> Read(const Message& message) const;  // thread-safe
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::filesystem::path path_;
  std::string storage_id_;
  std::string compression_;
  uint64_t file_size_bytes_ = 0;
  std::vector<std::unique_ptr<Rosbag2StorageReader>> files_;
  std::vector<Rosbag2Topic> topics_;
  std::vector<Message> messages_;
  std::vector<std::string> warnings_;
};

// Writes a recording folder the way rosbag2 does: one storage file NAME_0.<mcap|db3> and
// metadata.yaml (version 5, which Humble and later read). The folder appears at `folder` only on
// Close(); an earlier recording there is replaced, anything else there is refused.
class Rosbag2Writer {
 public:
  // `storage_id`: "mcap" or "sqlite3".
  Rosbag2Writer(const std::filesystem::path& folder, const std::string& storage_id,
                const McapWriteOptions& mcap_options = {});
  ~Rosbag2Writer();
  Rosbag2Writer(const Rosbag2Writer&) = delete;
  Rosbag2Writer& operator=(const Rosbag2Writer&) = delete;

  uint32_t AddTopic(const Rosbag2Topic& topic, const std::string& message_definition);
  void Write(uint32_t topic, uint64_t record_time_ns, const std::vector<uint8_t>& data);
  void Close();  // throws InputError naming the folder if it cannot be written

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The QoS profile rosbag2 records a latched topic with (/tf_static: transient local, reliable), and
// the one of an ordinary sensor topic, in the YAML form metadata.yaml and the storages keep.
std::string Rosbag2QosProfiles(bool transient_local);

}  // namespace rgbdcal
