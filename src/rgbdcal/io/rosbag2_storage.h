// The storage of a ROS 2 recording (rosbag2): one file of messages, MCAP (the default since Iron)
// or SQLite 3 (".db3", Humble's default). A recording is a folder with metadata.yaml beside its
// storage files (rosbag2.h opens it); the storages below read and write one file each.
//
// Both give the same view: the topics (name, ROS 2 type, serialization format), every message with
// its record time (rosbag2's receive time, ns since the epoch), and a message's serialized bytes
// (CDR with its 4-byte encapsulation header, as the rmw wrote it), read on demand.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace rgbdcal {

struct Rosbag2Topic {
  std::string name;                          // "/camera/camera/color/image_raw"
  std::string type;                          // "sensor_msgs/msg/Image"
  std::string serialization_format = "cdr";  // the message encoding
  // YAML of the offered QoS profiles, as rosbag2 stores it (written as given, read back as stored;
  // "" when the storage has none). /tf_static needs transient_local durability to play back.
  std::string offered_qos_profiles;
};

struct Rosbag2Message {
  uint32_t topic = 0;           // index into topics()
  uint64_t record_time_ns = 0;  // MCAP log_time; SQLite `timestamp`
  uint64_t location = 0;        // the storage's own handle of the message
};

class Rosbag2StorageReader {
 public:
  virtual ~Rosbag2StorageReader() = default;
  virtual const std::filesystem::path& path() const = 0;
  virtual std::string storage_id() const = 0;  // "mcap" or "sqlite3", as metadata.yaml names it
  // How the messages are stored: "none", "zstd", "lz4", or e.g. "zstd+none" when chunks differ.
  virtual std::string compression() const = 0;
  virtual uint64_t file_size_bytes() const = 0;
  virtual const std::vector<Rosbag2Topic>& topics() const = 0;
  // Every message, in record-time order (ties in storage order).
  virtual const std::vector<Rosbag2Message>& messages() const = 0;
  // The serialized bytes of one message of messages(). Safe to call from several threads. Throws
  // InputError naming the file and the problem (corrupt or truncated storage).
  virtual std::vector<uint8_t> Read(const Rosbag2Message& message) const = 0;
  // What the reader noticed and worked around (e.g. a file cut off after its last whole record).
  virtual std::vector<std::string> warnings() const { return {}; }
};

class Rosbag2StorageWriter {
 public:
  virtual ~Rosbag2StorageWriter() = default;
  // Declares a topic; `message_definition` is the type's .msg text (ros2msg, with its dependencies
  // after "MSG: " separators), which MCAP stores as the schema ("" when unknown). Returns its
  // index.
  virtual uint32_t AddTopic(const Rosbag2Topic& topic, const std::string& message_definition) = 0;
  // Record times >= 1 ns; any order across topics (rosbag2 writes in arrival order).
  virtual void Write(uint32_t topic, uint64_t record_time_ns, const std::vector<uint8_t>& data) = 0;
  // Finishes the file and moves it into place; before that nothing exists at the path (a writer
  // destroyed without Close() leaves nothing behind). Throws InputError naming the file if it
  // cannot be written.
  virtual void Close() = 0;
};

// --- MCAP (io/mcap.cc) ---------------------------------------------------------------------------

// Opens an MCAP file: checks the magic at both ends and every record's length against the file and
// its chunk, decompresses chunks on demand (zstd, lz4 or none; at most one chunk held), and checks
// a chunk's CRC when it states one. Reads the data section record by record (the summary is not
// trusted), so a file whose writer died before the summary still reads up to its last whole
// record, with a warning. Throws InputError naming the file and the byte offset of the problem:
// not an MCAP file, truncated, a record that overruns, an unknown compression, a message on an
// undeclared channel.
std::unique_ptr<Rosbag2StorageReader> OpenMcapStorage(const std::filesystem::path& file);

struct McapWriteOptions {
  std::string compression = "zstd";   // "zstd", "lz4" or "none" (rosbag2's default is zstd)
  uint64_t chunk_bytes = 768 * 1024;  // a chunk is closed once it holds this much
};
// Writes what rosbag2_storage_mcap writes: profile "ros2", schemas in "ros2msg", channels in
// "cdr", chunks with message indexes, and the summary (schemas, channels, statistics, chunk
// indexes, summary offsets) and footer.
std::unique_ptr<Rosbag2StorageWriter> CreateMcapStorage(const std::filesystem::path& file,
                                                        const McapWriteOptions& options = {});

// --- SQLite 3 (io/rosbag2_sqlite.cc) -------------------------------------------------------------

// Opens a rosbag2 .db3 file read-only (the `topics` and `messages` tables, in any schema version
// from Foxy to Jazzy). Throws InputError naming the file for a file that is not SQLite, a database
// without those tables, or a corrupt one.
std::unique_ptr<Rosbag2StorageReader> OpenSqliteStorage(const std::filesystem::path& file);
// Writes the schema rosbag2 Humble writes (topics, messages, and the schema and metadata tables).
std::unique_ptr<Rosbag2StorageWriter> CreateSqliteStorage(const std::filesystem::path& file);

}  // namespace rgbdcal
