#include "rgbdcal/io/rosbag2.h"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <set>
#include <system_error>

#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
namespace {

constexpr const char* kMetadataFile = "metadata.yaml";

bool IsStorageFile(const fs::path& path) {
  const std::string extension = path.extension().string();
  return extension == ".mcap" || extension == ".db3";
}

std::string StorageIdOf(const fs::path& file) {
  return file.extension() == ".mcap" ? "mcap" : "sqlite3";
}

std::unique_ptr<Rosbag2StorageReader> OpenStorage(const fs::path& file) {
  return StorageIdOf(file) == "mcap" ? OpenMcapStorage(file) : OpenSqliteStorage(file);
}

// The storage files of a recording folder, as its metadata.yaml lists them.
std::vector<fs::path> ListedFiles(const fs::path& folder, std::string* storage_id) {
  const fs::path metadata_path = folder / kMetadataFile;
  YAML::Node root;
  try {
    root = YAML::LoadFile(metadata_path.string());
  } catch (const YAML::Exception& e) {
    throw InputError(metadata_path, std::string("not valid YAML: ") + e.what());
  }
  const YAML::Node info = root["rosbag2_bagfile_information"];
  if (!info || !info.IsMap()) {
    throw InputError(metadata_path, "no rosbag2_bagfile_information: not a rosbag2 recording");
  }
  try {
    *storage_id = info["storage_identifier"] ? info["storage_identifier"].as<std::string>() : "";
    const std::string compression =
        info["compression_format"] ? info["compression_format"].as<std::string>() : "";
    if (!compression.empty()) {
      const std::string mode =
          info["compression_mode"] ? info["compression_mode"].as<std::string>() : "";
      throw InputError(metadata_path,
                       "the recording is compressed (" + compression + ", mode " + mode +
                           "), which is not read: record with the storage's own chunk "
                           "compression (MCAP's default), or decompress it with `ros2 bag "
                           "convert`");
    }
    std::vector<fs::path> files;
    if (const YAML::Node paths = info["relative_file_paths"]; paths && paths.IsSequence()) {
      for (const YAML::Node& entry : paths) files.push_back(folder / entry.as<std::string>());
    }
    return files;
  } catch (const YAML::Exception& e) {
    throw InputError(metadata_path, std::string("malformed: ") + e.what());
  }
}

std::string TopicTypeKey(const Rosbag2Topic& topic) {
  return topic.type + " (" + topic.serialization_format + ")";
}

}  // namespace

bool IsRosbag2Path(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fs::exists(path / kMetadataFile, ec);
  return IsStorageFile(path);
}

Rosbag2Recording::Rosbag2Recording(const fs::path& path) : path_(path) {
  std::error_code ec;
  std::vector<fs::path> files;
  if (fs::is_directory(path, ec)) {
    if (!fs::exists(path / kMetadataFile, ec)) {
      throw InputError(path, "a folder without metadata.yaml: not a rosbag2 recording");
    }
    files = ListedFiles(path, &storage_id_);
    if (storage_id_ != "mcap" && storage_id_ != "sqlite3") {
      throw InputError(path / kMetadataFile,
                       "storage '" + storage_id_ + "' is not read (mcap and sqlite3 are)");
    }
    if (files.empty()) throw InputError(path / kMetadataFile, "lists no storage files");
  } else {
    if (!fs::exists(path, ec)) throw InputError(path, "does not exist");
    files = {path};
    storage_id_ = StorageIdOf(path);
  }

  std::map<std::string, uint32_t> topic_index;  // name -> index into topics_
  std::set<std::string> compressions;
  for (const fs::path& file : files) {
    if (!fs::exists(file, ec)) {
      throw InputError(file, "is listed in metadata.yaml but does not exist");
    }
    if (StorageIdOf(file) != storage_id_ || !IsStorageFile(file)) {
      throw InputError(file, "is not a " + storage_id_ + " file, the recording's storage");
    }
    std::unique_ptr<Rosbag2StorageReader> storage = OpenStorage(file);
    const uint32_t file_index = static_cast<uint32_t>(files_.size());
    // This file's topic indices in the merged list.
    std::vector<uint32_t> merged;
    for (const Rosbag2Topic& topic : storage->topics()) {
      const auto [it, added] =
          topic_index.emplace(topic.name, static_cast<uint32_t>(topics_.size()));
      if (added) {
        topics_.push_back(topic);
      } else if (TopicTypeKey(topics_[it->second]) != TopicTypeKey(topic)) {
        throw InputError(file, "topic " + topic.name + " is " + TopicTypeKey(topic) + " here and " +
                                   TopicTypeKey(topics_[it->second]) + " in an earlier file");
      }
      merged.push_back(it->second);
    }
    for (const Rosbag2Message& stored : storage->messages()) {
      THROW_CHECK(stored.topic < merged.size()) << "storage message on an unlisted topic";
      messages_.push_back({merged[stored.topic], stored.record_time_ns, file_index, stored});
    }
    for (const std::string& warning : storage->warnings()) {
      warnings_.push_back(file.filename().string() + ": " + warning);
    }
    compressions.insert(storage->compression());
    file_size_bytes_ += storage->file_size_bytes();
    files_.push_back(std::move(storage));
  }
  for (const std::string& compression : compressions) {
    compression_ += (compression_.empty() ? "" : "+") + compression;
  }
  std::stable_sort(messages_.begin(), messages_.end(), [](const Message& a, const Message& b) {
    return a.record_time_ns < b.record_time_ns;
  });
}

Rosbag2Recording::~Rosbag2Recording() = default;
Rosbag2Recording::Rosbag2Recording(Rosbag2Recording&&) noexcept = default;
Rosbag2Recording& Rosbag2Recording::operator=(Rosbag2Recording&&) noexcept = default;

std::vector<uint8_t> Rosbag2Recording::Read(const Message& message) const {
  THROW_CHECK(message.file < files_.size()) << "message of another recording";
  return files_[message.file]->Read(message.stored);
}

// --- Writing -------------------------------------------------------------------------------------

std::string Rosbag2QosProfiles(bool transient_local) {
  // rmw's enums: reliability 1 reliable; durability 1 transient local, 2 volatile; history 3
  // unknown (as rosbag2 records a publisher's profile). Durations at "infinite".
  const std::string infinite = "    sec: 9223372036\n    nsec: 854775807\n";
  return std::string("- history: 3\n  depth: 0\n  reliability: 1\n  durability: ") +
         (transient_local ? "1" : "2") + "\n  deadline:\n" + infinite + "  lifespan:\n" + infinite +
         "  liveliness: 1\n  liveliness_lease_duration:\n" + infinite +
         "  avoid_ros_namespace_conventions: false";
}

struct Rosbag2Writer::Impl {
  fs::path folder;
  fs::path temp_folder;
  std::string storage_id;
  std::string file_name;
  std::unique_ptr<Rosbag2StorageWriter> storage;
  std::vector<Rosbag2Topic> topics;
  std::vector<uint64_t> counts;
  uint64_t first_ns = 0, last_ns = 0, message_count = 0;
  bool closed = false;

  ~Impl() {
    storage.reset();  // removes its temporary file when not closed
    std::error_code ec;
    if (!temp_folder.empty()) fs::remove_all(temp_folder, ec);
  }

  std::string Metadata() const {
    YAML::Emitter out;
    const uint64_t duration_ns = message_count ? last_ns - first_ns : 0;
    auto time_and_count = [&](YAML::Emitter& emitter) {
      emitter << YAML::Key << "starting_time" << YAML::Value << YAML::BeginMap << YAML::Key
              << "nanoseconds_since_epoch" << YAML::Value << first_ns << YAML::EndMap;
      emitter << YAML::Key << "duration" << YAML::Value << YAML::BeginMap << YAML::Key
              << "nanoseconds" << YAML::Value << duration_ns << YAML::EndMap;
      emitter << YAML::Key << "message_count" << YAML::Value << message_count;
    };
    out << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value
        << YAML::BeginMap;
    out << YAML::Key << "version" << YAML::Value << 5;
    out << YAML::Key << "storage_identifier" << YAML::Value << storage_id;
    time_and_count(out);  // of the recording, and of its one file below
    out << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
    for (size_t i = 0; i < topics.size(); ++i) {
      out << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "name" << YAML::Value << topics[i].name;
      out << YAML::Key << "type" << YAML::Value << topics[i].type;
      out << YAML::Key << "serialization_format" << YAML::Value << topics[i].serialization_format;
      out << YAML::Key << "offered_qos_profiles" << YAML::Value << YAML::DoubleQuoted
          << topics[i].offered_qos_profiles;
      out << YAML::EndMap << YAML::Key << "message_count" << YAML::Value << counts[i]
          << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::Key << "compression_format" << YAML::Value << YAML::DoubleQuoted << "";
    out << YAML::Key << "compression_mode" << YAML::Value << YAML::DoubleQuoted << "";
    out << YAML::Key << "relative_file_paths" << YAML::Value << YAML::BeginSeq << file_name
        << YAML::EndSeq;
    out << YAML::Key << "files" << YAML::Value << YAML::BeginSeq << YAML::BeginMap;
    out << YAML::Key << "path" << YAML::Value << file_name;
    time_and_count(out);
    out << YAML::EndMap << YAML::EndSeq;
    out << YAML::EndMap << YAML::EndMap;
    return std::string(out.c_str()) + "\n";
  }
};

Rosbag2Writer::Rosbag2Writer(const fs::path& folder, const std::string& storage_id,
                             const McapWriteOptions& mcap_options)
    : impl_(std::make_unique<Impl>()) {
  THROW_CHECK(storage_id == "mcap" || storage_id == "sqlite3")
      << "storage '" << storage_id << "' (mcap or sqlite3)";
  Impl& impl = *impl_;
  impl.folder = folder;
  impl.storage_id = storage_id;
  std::error_code ec;
  const fs::path parent = folder.has_parent_path() ? folder.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw InputError(folder, "cannot write: folder " + parent.string() + " does not exist");
  }
  if (fs::exists(folder, ec) && !IsRosbag2Path(folder)) {
    throw InputError(folder, "cannot write: it exists and is not a rosbag2 recording");
  }
  static std::atomic<unsigned> counter{0};
  impl.temp_folder =
      parent / ("." + folder.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                std::to_string(counter.fetch_add(1)));
  if (!fs::create_directory(impl.temp_folder, ec)) {
    impl.temp_folder.clear();
    throw InputError(folder, "cannot write: " + ec.message());
  }
  impl.file_name = folder.filename().string() + (storage_id == "mcap" ? "_0.mcap" : "_0.db3");
  const fs::path file = impl.temp_folder / impl.file_name;
  impl.storage =
      storage_id == "mcap" ? CreateMcapStorage(file, mcap_options) : CreateSqliteStorage(file);
}

Rosbag2Writer::~Rosbag2Writer() = default;

uint32_t Rosbag2Writer::AddTopic(const Rosbag2Topic& topic, const std::string& definition) {
  THROW_CHECK(!impl_->closed) << "writer is closed";
  impl_->topics.push_back(topic);
  impl_->counts.push_back(0);
  return impl_->storage->AddTopic(topic, definition);
}

void Rosbag2Writer::Write(uint32_t topic, uint64_t record_time_ns,
                          const std::vector<uint8_t>& data) {
  Impl& impl = *impl_;
  THROW_CHECK(!impl.closed) << "writer is closed";
  THROW_CHECK(topic < impl.counts.size()) << "unknown topic " << topic;
  impl.storage->Write(topic, record_time_ns, data);
  ++impl.counts[topic];
  impl.first_ns = impl.message_count ? std::min(impl.first_ns, record_time_ns) : record_time_ns;
  impl.last_ns = std::max(impl.last_ns, record_time_ns);
  ++impl.message_count;
}

void Rosbag2Writer::Close() {
  Impl& impl = *impl_;
  THROW_CHECK(!impl.closed) << "writer is closed";
  try {
    impl.storage->Close();
    WriteFileAtomically(impl.temp_folder / kMetadataFile, impl.Metadata());
  } catch (const InputError& e) {
    throw InputError(impl.folder, "cannot write: " + e.reason());
  }
  std::error_code ec;
  if (fs::exists(impl.folder, ec)) fs::remove_all(impl.folder, ec);  // an earlier recording
  if (!ec) fs::rename(impl.temp_folder, impl.folder, ec);
  if (ec) throw InputError(impl.folder, "cannot write: " + ec.message());
  impl.temp_folder.clear();
  impl.closed = true;
}

}  // namespace rgbdcal
