// MCAP (its specification, version 0x30 "0") for rosbag2: a checked reader of the data section and
// a writer of what rosbag2_storage_mcap writes. Every record is opcode (uint8), content length
// (uint64 LE), content; integers are little-endian, strings and maps uint32 byte-length-prefixed.
#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string_view>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "rgbdcal/io/rosbag2_storage.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/version.h"

namespace rgbdcal {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kMagic("\x89MCAP0\r\n", 8);
constexpr uint8_t kOpHeader = 0x01;
constexpr uint8_t kOpFooter = 0x02;
constexpr uint8_t kOpSchema = 0x03;
constexpr uint8_t kOpChannel = 0x04;
constexpr uint8_t kOpMessage = 0x05;
constexpr uint8_t kOpChunk = 0x06;
constexpr uint8_t kOpMessageIndex = 0x07;
constexpr uint8_t kOpChunkIndex = 0x08;
constexpr uint8_t kOpStatistics = 0x0B;
constexpr uint8_t kOpSummaryOffset = 0x0E;
constexpr uint8_t kOpDataEnd = 0x0F;
constexpr uint64_t kRecordPrefixBytes = 9;    // opcode + content length
constexpr uint64_t kMessageHeaderBytes = 22;  // channel_id, sequence, log_time, publish_time
constexpr uint64_t kChunkFixedBytes = 28;     // start and end time, uncompressed size and CRC
// rosbag2 writes chunks of about 1 MiB; a claim past this is corruption, not data.
constexpr uint64_t kMaxChunkBytes = 512ull << 20;
// The most either format can expand: an LZ4 match byte yields at most 255 bytes; a 4-byte zstd RLE
// block at most 128 KiB. (Plus a block's worth for the frame headers.)
constexpr uint64_t kMaxLz4Ratio = 255;
constexpr uint64_t kMaxZstdRatio = 32 * 1024;
constexpr uint64_t kRatioSlackBytes = 128 * 1024;
constexpr uint32_t kTopLevel = std::numeric_limits<uint32_t>::max();  // a message not in a chunk

std::string Opcode(uint8_t op) {
  char text[8];
  std::snprintf(text, sizeof(text), "0x%02x", op);
  return text;
}

template <typename T>
T LoadLittleEndian(const uint8_t* bytes) {
  T value = 0;
  for (size_t i = 0; i < sizeof(T); ++i) value |= static_cast<T>(static_cast<T>(bytes[i]) << 8 * i);
  return value;
}

// The fields of one record's content, each checked against the content's end.
class FieldReader {
 public:
  FieldReader(const fs::path& file, std::string what, const uint8_t* data, uint64_t size)
      : file_(file), what_(std::move(what)), data_(data), size_(size) {}

  uint16_t U16(const char* field) { return Fixed<uint16_t>(field); }
  uint32_t U32(const char* field) { return Fixed<uint32_t>(field); }
  uint64_t U64(const char* field) { return Fixed<uint64_t>(field); }
  std::string String(const char* field) {
    const uint32_t bytes = U32(field);
    Need(bytes, field);
    std::string text(reinterpret_cast<const char*>(data_ + pos_), bytes);
    pos_ += bytes;
    return text;
  }
  std::map<std::string, std::string> StringMap(const char* field) {
    const uint32_t bytes = U32(field);
    Need(bytes, field);
    FieldReader entries(file_, what_, data_ + pos_, bytes);
    pos_ += bytes;
    std::map<std::string, std::string> map;
    while (entries.pos_ < entries.size_) {
      std::string key = entries.String(field);
      map[std::move(key)] = entries.String(field);
    }
    return map;
  }

 private:
  template <typename T>
  T Fixed(const char* field) {
    Need(sizeof(T), field);
    const T value = LoadLittleEndian<T>(data_ + pos_);
    pos_ += sizeof(T);
    return value;
  }
  void Need(uint64_t bytes, const char* field) const {
    if (bytes > size_ - pos_) {
      throw InputError(file_, what_ + ": its " + field + " runs past the end of the record");
    }
  }

  const fs::path& file_;
  std::string what_;  // the record, for errors
  const uint8_t* data_;
  uint64_t size_;
  uint64_t pos_ = 0;
};

// Where a chunk's compressed records lie in the file, and what they decompress to.
struct ChunkInfo {
  uint64_t record_offset = 0;  // of the Chunk record, for errors
  uint64_t records_offset = 0;
  uint64_t records_bytes = 0;
  uint64_t uncompressed_bytes = 0;
  uint32_t uncompressed_crc = 0;
  std::string compression;  // "", "zstd" or "lz4"
};

// A message's data: bytes of the file (chunk == kTopLevel) or of a chunk's uncompressed records.
struct MessageSpan {
  uint32_t chunk = kTopLevel;
  uint64_t offset = 0;
  uint64_t bytes = 0;
};

struct Channel {
  uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  uint32_t topic_index = 0;
};

class McapStorageReader final : public Rosbag2StorageReader {
 public:
  explicit McapStorageReader(const fs::path& file);

  const fs::path& path() const override { return path_; }
  std::string storage_id() const override { return "mcap"; }
  std::string compression() const override;
  uint64_t file_size_bytes() const override { return file_size_; }
  const std::vector<Rosbag2Topic>& topics() const override { return topics_; }
  const std::vector<Rosbag2Message>& messages() const override { return messages_; }
  std::vector<uint8_t> Read(const Rosbag2Message& message) const override;
  std::vector<std::string> warnings() const override { return warnings_; }

 private:
  [[noreturn]] void Fail(const std::string& reason) const { throw InputError(path_, reason); }
  // Callers other than the constructor hold mutex_.
  std::vector<uint8_t> ReadAt(uint64_t offset, uint64_t bytes) const;
  std::vector<uint8_t> LoadChunk(const ChunkInfo& chunk) const;
  void Scan();
  ChunkInfo ReadChunkHeader(uint64_t record_offset, uint64_t content_bytes);
  void ScanChunkRecords(uint32_t chunk_number, const std::vector<uint8_t>& records);
  // A Schema, Channel or Message record (others are skipped). `content` holds at least a
  // message's header, or a whole record of the other two; `content_offset` is where the content
  // starts in the file or in the chunk's records.
  void HandleRecord(uint8_t op, const uint8_t* content, uint64_t available, uint64_t bytes,
                    const std::string& where, uint32_t chunk, uint64_t content_offset);

  fs::path path_;
  uint64_t file_size_ = 0;
  std::vector<Rosbag2Topic> topics_;
  std::vector<Rosbag2Message> messages_;
  std::vector<MessageSpan> spans_;  // by Rosbag2Message::location
  std::vector<ChunkInfo> chunks_;
  std::set<std::string> compressions_;
  std::vector<std::string> warnings_;
  // Only while opening: the declarations seen so far.
  std::unordered_map<uint16_t, std::string> schema_names_;
  std::unordered_map<uint16_t, Channel> channels_;
  std::map<std::tuple<std::string, std::string, std::string>, uint32_t> topic_by_key_;

  mutable std::mutex mutex_;
  mutable std::ifstream in_;
  mutable uint32_t cached_chunk_ = kTopLevel;
  mutable std::vector<uint8_t> cached_records_;
};

McapStorageReader::McapStorageReader(const fs::path& file) : path_(file) {
  std::error_code ec;
  if (fs::is_directory(file, ec)) Fail("is a folder, not an MCAP file");
  in_.open(file, std::ios::binary);
  if (!in_) Fail("cannot open file for reading");
  file_size_ = fs::file_size(file, ec);
  if (ec) Fail("cannot read file size: " + ec.message());
  Scan();
  std::stable_sort(messages_.begin(), messages_.end(),
                   [](const Rosbag2Message& a, const Rosbag2Message& b) {
                     return a.record_time_ns < b.record_time_ns;
                   });
  schema_names_.clear();
  channels_.clear();
  topic_by_key_.clear();
}

std::vector<uint8_t> McapStorageReader::ReadAt(uint64_t offset, uint64_t bytes) const {
  if (offset > file_size_ || bytes > file_size_ - offset) {
    Fail("cannot read " + std::to_string(bytes) + " bytes at byte " + std::to_string(offset) +
         ": past the end of the file (" + std::to_string(file_size_) + " bytes)");
  }
  std::vector<uint8_t> data(bytes);
  in_.clear();
  in_.seekg(static_cast<std::streamoff>(offset));
  in_.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(bytes));
  if (!in_) Fail("read error at byte " + std::to_string(offset));
  return data;
}

void McapStorageReader::Scan() {
  if (file_size_ == 0) Fail("not an MCAP file: the file is empty");
  if (file_size_ < kMagic.size() ||
      std::memcmp(ReadAt(0, kMagic.size()).data(), kMagic.data(), kMagic.size()) != 0) {
    Fail("not an MCAP file (no MCAP magic)");
  }
  // A file that ends in the magic is whole, so a record overrunning it is corruption; one that
  // does not was cut off (its writer died), and its whole records are still good.
  const bool closed = file_size_ >= 2 * kMagic.size() + kRecordPrefixBytes &&
                      std::memcmp(ReadAt(file_size_ - kMagic.size(), kMagic.size()).data(),
                                  kMagic.data(), kMagic.size()) == 0;
  const uint64_t end = closed ? file_size_ - kMagic.size() : file_size_;
  const auto truncated = [&](uint64_t offset) {
    warnings_.push_back("file is truncated at byte " + std::to_string(offset) + " of " +
                        std::to_string(file_size_) + " (its writer did not finish it); read " +
                        std::to_string(messages_.size()) + " messages before the cut");
  };

  uint64_t offset = kMagic.size();
  bool header = false;
  while (true) {
    if (end - offset < kRecordPrefixBytes) {
      if (!header)
        Fail("no whole Header record: the file is truncated at byte " + std::to_string(offset));
      if (closed) Fail("no Footer record before the closing magic at byte " + std::to_string(end));
      truncated(offset);
      return;
    }
    const std::vector<uint8_t> prefix = ReadAt(offset, kRecordPrefixBytes);
    const uint8_t op = prefix[0];
    const uint64_t bytes = LoadLittleEndian<uint64_t>(prefix.data() + 1);
    const uint64_t content_offset = offset + kRecordPrefixBytes;
    // No record has opcode 0: in a file cut off, it is the zeros a file system may leave at the
    // end of a file whose writer crashed.
    if (op == 0 && header && !closed) {
      truncated(offset);
      return;
    }
    if (bytes > end - content_offset) {
      if (!header) {
        Fail("no whole Header record: the record at byte " + std::to_string(offset) + " declares " +
             std::to_string(bytes) + " bytes, past the end of the file (" +
             std::to_string(file_size_) + " bytes)");
      }
      if (closed) {
        Fail("record at byte " + std::to_string(offset) + " (opcode " + Opcode(op) + ") declares " +
             std::to_string(bytes) + " bytes, past the end of the file (" +
             std::to_string(file_size_) + " bytes)");
      }
      truncated(offset);
      return;
    }
    const std::string where = "record at byte " + std::to_string(offset);
    if (!header) {
      if (op != kOpHeader) {
        Fail("first record (at byte " + std::to_string(offset) + ", opcode " + Opcode(op) +
             ") is not a Header record");
      }
      const std::vector<uint8_t> content = ReadAt(content_offset, bytes);
      FieldReader fields(path_, "Header " + where, content.data(), content.size());
      fields.String("profile");
      fields.String("library");
      header = true;
    } else if (op == kOpChunk) {
      const uint32_t number = static_cast<uint32_t>(chunks_.size());
      chunks_.push_back(ReadChunkHeader(offset, bytes));
      compressions_.insert(chunks_.back().compression.empty() ? "none"
                                                              : chunks_.back().compression);
      ScanChunkRecords(number, LoadChunk(chunks_.back()));
    } else if (op == kOpSchema || op == kOpChannel || op == kOpMessage) {
      // Of a message only its header: the data stays in the file until Read().
      const uint64_t available = op == kOpMessage ? std::min(bytes, kMessageHeaderBytes) : bytes;
      const std::vector<uint8_t> content = ReadAt(content_offset, available);
      HandleRecord(op, content.data(), available, bytes, where, kTopLevel, content_offset);
    }  // Others (indexes, attachments, metadata, unknown opcodes) are not needed.
    offset = content_offset + bytes;
    // The summary after Data End only repeats the data section, which has been read.
    if (op == kOpDataEnd || op == kOpFooter) {
      if (!closed) truncated(file_size_);
      return;
    }
  }
}

ChunkInfo McapStorageReader::ReadChunkHeader(uint64_t record_offset, uint64_t content_bytes) {
  const std::string where = "chunk at byte " + std::to_string(record_offset);
  const uint64_t content_offset = record_offset + kRecordPrefixBytes;
  // The fixed fields and the compression's length, then the name and the records' length.
  const uint64_t head_bytes = std::min(content_bytes, kChunkFixedBytes + 4);
  const std::vector<uint8_t> head = ReadAt(content_offset, head_bytes);
  FieldReader fields(path_, where, head.data(), head.size());
  ChunkInfo chunk;
  chunk.record_offset = record_offset;
  fields.U64("message_start_time");
  fields.U64("message_end_time");
  chunk.uncompressed_bytes = fields.U64("uncompressed_size");
  chunk.uncompressed_crc = fields.U32("uncompressed_crc");
  const uint32_t name_bytes = fields.U32("compression");
  if (name_bytes + 8ull > content_bytes - head_bytes) {
    Fail(where + ": its compression and records run past the end of the record");
  }
  const std::vector<uint8_t> name = ReadAt(content_offset + head_bytes, name_bytes + 8ull);
  chunk.compression.assign(name.begin(), name.begin() + name_bytes);
  chunk.records_bytes = LoadLittleEndian<uint64_t>(name.data() + name_bytes);
  chunk.records_offset = content_offset + head_bytes + name_bytes + 8;
  if (chunk.records_bytes > content_bytes - (head_bytes + name_bytes + 8)) {
    Fail(where + ": its records (" + std::to_string(chunk.records_bytes) +
         " bytes) run past the end of the record");
  }
  const std::string& kind = chunk.compression;
  if (kind != "" && kind != "zstd" && kind != "lz4") {
    Fail(where + ": unknown compression '" + kind + "' (supported: zstd, lz4, none)");
  }
  const uint64_t max_ratio = kind == "zstd" ? kMaxZstdRatio : kMaxLz4Ratio;
  const bool impossible =
      kind.empty()
          ? chunk.uncompressed_bytes != chunk.records_bytes
          : chunk.uncompressed_bytes > kRatioSlackBytes &&
                (chunk.uncompressed_bytes - kRatioSlackBytes) / max_ratio > chunk.records_bytes;
  if (chunk.uncompressed_bytes > kMaxChunkBytes || impossible) {
    Fail(where + ": declares " + std::to_string(chunk.uncompressed_bytes) +
         " bytes uncompressed, which its " + std::to_string(chunk.records_bytes) + " bytes of " +
         (kind.empty() ? "uncompressed" : kind) + " records cannot hold");
  }
  return chunk;
}

std::vector<uint8_t> McapStorageReader::LoadChunk(const ChunkInfo& chunk) const {
  std::vector<uint8_t> stored = ReadAt(chunk.records_offset, chunk.records_bytes);
  const std::string where = "chunk at byte " + std::to_string(chunk.record_offset);
  std::vector<uint8_t> records;
  bool size_ok = true;
  if (chunk.compression.empty()) {
    records = std::move(stored);
  } else if (chunk.compression == "zstd") {
    records.resize(chunk.uncompressed_bytes);
    const size_t size =
        ZSTD_decompress(records.data(), records.size(), stored.data(), stored.size());
    if (ZSTD_isError(size)) {
      Fail(where + ": zstd records do not decompress to the " +
           std::to_string(chunk.uncompressed_bytes) + " bytes the chunk declares (" +
           ZSTD_getErrorName(size) + ")");
    }
    size_ok = size == records.size();
  } else {
    records.resize(chunk.uncompressed_bytes);
    LZ4F_dctx* context = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION))) {
      Fail(where + ": cannot start LZ4 decompression");
    }
    size_t in_pos = 0;
    size_t out_pos = 0;
    size_t hint = 1;  // 0 once a frame is complete
    while (in_pos < stored.size()) {
      size_t in_bytes = stored.size() - in_pos;
      size_t out_bytes = records.size() - out_pos;
      hint = LZ4F_decompress(context, records.data() + out_pos, &out_bytes, stored.data() + in_pos,
                             &in_bytes, nullptr);
      if (LZ4F_isError(hint)) {
        LZ4F_freeDecompressionContext(context);
        Fail(where + ": LZ4 data is corrupt (" + LZ4F_getErrorName(hint) + ")");
      }
      in_pos += in_bytes;
      out_pos += out_bytes;
      if (in_bytes == 0 && out_bytes == 0) break;  // output full, input left
    }
    LZ4F_freeDecompressionContext(context);
    if (hint != 0 && in_pos == stored.size() && out_pos < records.size()) {
      Fail(where + ": LZ4 data ends inside a frame");
    }
    size_ok = hint == 0 && in_pos == stored.size() && out_pos == records.size();
  }
  if (!size_ok) {
    Fail(where + ": " + chunk.compression + " records do not decompress to the " +
         std::to_string(chunk.uncompressed_bytes) + " bytes the chunk declares");
  }
  if (chunk.uncompressed_crc != 0 &&
      crc32_z(0, records.data(), records.size()) != chunk.uncompressed_crc) {
    Fail(where + ": CRC mismatch: its records are corrupt");
  }
  return records;
}

void McapStorageReader::ScanChunkRecords(uint32_t chunk_number,
                                         const std::vector<uint8_t>& records) {
  const std::string chunk_where =
      " in the chunk at byte " + std::to_string(chunks_[chunk_number].record_offset);
  uint64_t offset = 0;
  while (offset < records.size()) {
    const std::string where = "record at byte " + std::to_string(offset) + chunk_where;
    const uint64_t left = records.size() - offset;
    if (left < kRecordPrefixBytes) Fail(where + " is cut off by the end of the chunk");
    const uint8_t op = records[offset];
    const uint64_t bytes = LoadLittleEndian<uint64_t>(records.data() + offset + 1);
    if (bytes > left - kRecordPrefixBytes) {
      Fail(where + " (opcode " + Opcode(op) + ") declares " + std::to_string(bytes) +
           " bytes, past the end of the chunk (" + std::to_string(records.size()) + " bytes)");
    }
    const uint64_t content_offset = offset + kRecordPrefixBytes;
    HandleRecord(op, records.data() + content_offset, bytes, bytes, where, chunk_number,
                 content_offset);
    offset = content_offset + bytes;
  }
}

void McapStorageReader::HandleRecord(uint8_t op, const uint8_t* content, uint64_t available,
                                     uint64_t bytes, const std::string& where, uint32_t chunk,
                                     uint64_t content_offset) {
  if (op == kOpSchema) {
    FieldReader fields(path_, "Schema " + where, content, available);
    const uint16_t id = fields.U16("id");
    std::string name = fields.String("name");
    if (id == 0) return;  // invalid, and to be ignored (the specification)
    const auto [it, added] = schema_names_.emplace(id, name);
    if (!added && it->second != name) {
      Fail("Schema " + where + " redeclares schema " + std::to_string(id) + " ('" + it->second +
           "') as '" + name + "'");
    }
  } else if (op == kOpChannel) {
    FieldReader fields(path_, "Channel " + where, content, available);
    const uint16_t id = fields.U16("id");
    Channel channel;
    channel.schema_id = fields.U16("schema_id");
    channel.topic = fields.String("topic");
    channel.message_encoding = fields.String("message_encoding");
    const std::map<std::string, std::string> metadata = fields.StringMap("metadata");
    const auto known = channels_.find(id);
    if (known != channels_.end()) {
      const Channel& was = known->second;
      if (was.topic != channel.topic || was.schema_id != channel.schema_id ||
          was.message_encoding != channel.message_encoding) {
        Fail("Channel " + where + " redeclares channel " + std::to_string(id) + " ('" + was.topic +
             "') differently");
      }
      return;
    }
    std::string type;
    if (channel.schema_id != 0) {
      const auto schema = schema_names_.find(channel.schema_id);
      if (schema == schema_names_.end()) {
        Fail("Channel " + where + " (channel " + std::to_string(id) + ", '" + channel.topic +
             "') refers to schema " + std::to_string(channel.schema_id) +
             ", which no Schema record declares");
      }
      type = schema->second;
    }
    // Channels of one topic, type and encoding are one rosbag2 topic.
    const auto [topic, added] = topic_by_key_.emplace(
        std::make_tuple(channel.topic, type, channel.message_encoding), topics_.size());
    if (added) {
      const auto qos = metadata.find("offered_qos_profiles");
      topics_.push_back({channel.topic, type, channel.message_encoding,
                         qos == metadata.end() ? "" : qos->second});
    }
    channel.topic_index = topic->second;
    channels_.emplace(id, std::move(channel));
  } else if (op == kOpMessage) {
    if (bytes < kMessageHeaderBytes) {
      Fail("message " + where + " is shorter (" + std::to_string(bytes) + " bytes) than its " +
           std::to_string(kMessageHeaderBytes) + "-byte header");
    }
    const uint16_t channel_id = LoadLittleEndian<uint16_t>(content);
    const uint64_t log_time = LoadLittleEndian<uint64_t>(content + 6);
    const auto channel = channels_.find(channel_id);
    if (channel == channels_.end()) {
      Fail("message " + where + " is on channel " + std::to_string(channel_id) +
           ", which no Channel record declares");
    }
    messages_.push_back({channel->second.topic_index, log_time, spans_.size()});
    spans_.push_back({chunk, content_offset + kMessageHeaderBytes, bytes - kMessageHeaderBytes});
    if (chunk == kTopLevel) compressions_.insert("none");
  }
}

std::string McapStorageReader::compression() const {
  if (compressions_.empty()) return "none";
  std::string joined;
  for (const std::string& kind : compressions_) joined += (joined.empty() ? "" : "+") + kind;
  return joined;
}

std::vector<uint8_t> McapStorageReader::Read(const Rosbag2Message& message) const {
  THROW_CHECK(message.location < spans_.size())
      << "message location " << message.location << " is not one of this file's";
  const MessageSpan& span = spans_[message.location];
  const std::lock_guard<std::mutex> lock(mutex_);
  if (span.chunk == kTopLevel) return ReadAt(span.offset, span.bytes);
  if (cached_chunk_ != span.chunk) {
    cached_chunk_ = kTopLevel;  // stays so if loading throws
    cached_records_ = LoadChunk(chunks_[span.chunk]);
    cached_chunk_ = span.chunk;
  }
  const auto begin = cached_records_.begin() + static_cast<std::ptrdiff_t>(span.offset);
  return std::vector<uint8_t>(begin, begin + static_cast<std::ptrdiff_t>(span.bytes));
}

// --- Writer ------------------------------------------------------------------------------------

// Appends little-endian fields to a record's content.
class RecordBuilder {
 public:
  RecordBuilder& U8(uint8_t value) { return Fixed(value); }
  RecordBuilder& U16(uint16_t value) { return Fixed(value); }
  RecordBuilder& U32(uint32_t value) { return Fixed(value); }
  RecordBuilder& U64(uint64_t value) { return Fixed(value); }
  RecordBuilder& String(std::string_view text) {
    U32(static_cast<uint32_t>(text.size()));
    bytes_.append(text);
    return *this;
  }
  RecordBuilder& Bytes(std::string_view data) {
    bytes_.append(data);
    return *this;
  }
  // The record: opcode, content length, content.
  std::string Record(uint8_t op) const {
    RecordBuilder record;
    record.U8(op).U64(bytes_.size()).Bytes(bytes_);
    return std::move(record.bytes_);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  template <typename T>
  RecordBuilder& Fixed(T value) {
    for (size_t i = 0; i < sizeof(T); ++i) bytes_.push_back(static_cast<char>(value >> 8 * i));
    return *this;
  }
  std::string bytes_;
};

class McapStorageWriter final : public Rosbag2StorageWriter {
 public:
  McapStorageWriter(const fs::path& file, const McapWriteOptions& options)
      : output_(file), options_(options) {
    const std::string& kind = options_.compression;
    THROW_CHECK(kind == "zstd" || kind == "lz4" || kind == "none")
        << "unknown MCAP compression '" << kind << "' (zstd, lz4 or none)";
    out_.open(output_.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out_) throw InputError(output_.path(), "cannot write: cannot create the file");
    Put(kMagic);
    Put(RecordBuilder()
            .String("ros2")
            .String(std::string("rgbdcal ") + kVersion)
            .Record(kOpHeader));
  }

  uint32_t AddTopic(const Rosbag2Topic& topic, const std::string& message_definition) override;
  void Write(uint32_t topic, uint64_t record_time_ns, const std::vector<uint8_t>& data) override;
  // Throws std::logic_error when called again, or after a failed Close().
  void Close() override;

 private:
  struct Topic {
    Rosbag2Topic topic;
    uint16_t schema_id = 0;
    uint32_t next_sequence = 0;
    uint64_t message_count = 0;
  };

  void Put(std::string_view bytes) {
    out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out_) throw InputError(output_.path(), "cannot write (disk full?)");
    position_ += bytes.size();
  }
  std::string Compress(const std::string& records) const;
  void FlushChunk();

  AtomicOutputPath output_;
  McapWriteOptions options_;
  std::ofstream out_;
  uint64_t position_ = 0;  // bytes written so far
  bool closed_ = false;
  std::vector<Topic> topics_;  // channel id = index + 1
  std::map<std::string, uint16_t> schema_by_type_;
  std::string schema_records_;  // the summary's copies
  std::string channel_records_;
  std::string chunk_index_records_;
  uint64_t message_count_ = 0;
  uint64_t start_time_ns_ = std::numeric_limits<uint64_t>::max();
  uint64_t end_time_ns_ = 0;
  uint32_t chunk_count_ = 0;
  // The open chunk: its uncompressed records, and per channel (log_time, offset) of its messages.
  std::string chunk_;
  uint64_t chunk_start_ns_ = std::numeric_limits<uint64_t>::max();
  uint64_t chunk_end_ns_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;
};

uint32_t McapStorageWriter::AddTopic(const Rosbag2Topic& topic,
                                     const std::string& message_definition) {
  THROW_CHECK(!closed_) << "AddTopic after Close";
  for (size_t i = 0; i < topics_.size(); ++i) {
    if (topics_[i].topic.name == topic.name) {
      THROW_CHECK(topics_[i].topic.type == topic.type)
          << "topic " << topic.name << " added as " << topics_[i].topic.type << " and "
          << topic.type;
      return static_cast<uint32_t>(i);
    }
  }
  THROW_CHECK(topics_.size() < std::numeric_limits<uint16_t>::max()) << "too many topics";
  const auto [schema, added] =
      schema_by_type_.emplace(topic.type, static_cast<uint16_t>(schema_by_type_.size() + 1));
  if (added) {
    const std::string record = RecordBuilder()
                                   .U16(schema->second)
                                   .String(topic.type)
                                   .String("ros2msg")
                                   .String(message_definition)
                                   .Record(kOpSchema);
    Put(record);
    schema_records_ += record;
  }
  const auto channel_id = static_cast<uint16_t>(topics_.size() + 1);
  RecordBuilder metadata;
  metadata.String("offered_qos_profiles").String(topic.offered_qos_profiles);
  const std::string record = RecordBuilder()
                                 .U16(channel_id)
                                 .U16(schema->second)
                                 .String(topic.name)
                                 .String(topic.serialization_format)
                                 .String(metadata.bytes())
                                 .Record(kOpChannel);
  Put(record);
  channel_records_ += record;
  topics_.push_back({topic, schema->second});
  return static_cast<uint32_t>(topics_.size() - 1);
}

void McapStorageWriter::Write(uint32_t topic, uint64_t record_time_ns,
                              const std::vector<uint8_t>& data) {
  THROW_CHECK(!closed_) << "Write after Close";
  THROW_CHECK(topic < topics_.size()) << "topic " << topic << " was not added";
  Topic& entry = topics_[topic];
  const auto channel_id = static_cast<uint16_t>(topic + 1);
  chunk_index_[channel_id].emplace_back(record_time_ns, chunk_.size());
  RecordBuilder message;
  message.U16(channel_id).U32(entry.next_sequence++).U64(record_time_ns).U64(record_time_ns);
  message.Bytes({reinterpret_cast<const char*>(data.data()), data.size()});
  chunk_ += message.Record(kOpMessage);
  ++entry.message_count;
  ++message_count_;
  chunk_start_ns_ = std::min(chunk_start_ns_, record_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, record_time_ns);
  start_time_ns_ = std::min(start_time_ns_, record_time_ns);
  end_time_ns_ = std::max(end_time_ns_, record_time_ns);
  if (chunk_.size() >= options_.chunk_bytes) FlushChunk();
}

std::string McapStorageWriter::Compress(const std::string& records) const {
  std::string compressed;
  if (options_.compression == "zstd") {
    compressed.resize(ZSTD_compressBound(records.size()));
    const size_t size = ZSTD_compress(compressed.data(), compressed.size(), records.data(),
                                      records.size(), /*compressionLevel=*/1);
    if (ZSTD_isError(size)) {
      throw InputError(output_.path(), std::string("zstd failed: ") + ZSTD_getErrorName(size));
    }
    compressed.resize(size);
  } else {
    LZ4F_preferences_t preferences;
    std::memset(&preferences, 0, sizeof(preferences));
    preferences.frameInfo.contentSize = records.size();
    compressed.resize(LZ4F_compressFrameBound(records.size(), &preferences));
    const size_t size = LZ4F_compressFrame(compressed.data(), compressed.size(), records.data(),
                                           records.size(), &preferences);
    if (LZ4F_isError(size)) {
      throw InputError(output_.path(), std::string("LZ4 failed: ") + LZ4F_getErrorName(size));
    }
    compressed.resize(size);
  }
  return compressed;
}

void McapStorageWriter::FlushChunk() {
  if (chunk_.empty()) return;
  const bool none = options_.compression == "none";
  const std::string compressed = none ? std::string() : Compress(chunk_);
  const std::string& records = none ? chunk_ : compressed;
  const uint64_t chunk_offset = position_;
  RecordBuilder chunk;
  chunk.U64(chunk_start_ns_).U64(chunk_end_ns_).U64(chunk_.size());
  chunk.U32(static_cast<uint32_t>(
      crc32_z(0, reinterpret_cast<const Bytef*>(chunk_.data()), chunk_.size())));
  chunk.String(none ? "" : options_.compression).U64(records.size()).Bytes(records);
  Put(chunk.Record(kOpChunk));
  const uint64_t chunk_bytes = position_ - chunk_offset;

  RecordBuilder index_offsets;
  for (const auto& [channel_id, entries] : chunk_index_) {
    index_offsets.U16(channel_id).U64(position_);
    RecordBuilder index;
    index.U16(channel_id).U32(static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [time_ns, offset] : entries) index.U64(time_ns).U64(offset);
    Put(index.Record(kOpMessageIndex));
  }
  chunk_index_records_ += RecordBuilder()
                              .U64(chunk_start_ns_)
                              .U64(chunk_end_ns_)
                              .U64(chunk_offset)
                              .U64(chunk_bytes)
                              .String(index_offsets.bytes())
                              .U64(position_ - chunk_offset - chunk_bytes)
                              .String(none ? "" : options_.compression)
                              .U64(records.size())
                              .U64(chunk_.size())
                              .Record(kOpChunkIndex);
  ++chunk_count_;
  chunk_.clear();
  chunk_index_.clear();
  chunk_start_ns_ = std::numeric_limits<uint64_t>::max();
  chunk_end_ns_ = 0;
}

void McapStorageWriter::Close() {
  THROW_CHECK(!closed_) << "Close called twice";
  closed_ = true;
  FlushChunk();
  Put(RecordBuilder().U32(0).Record(kOpDataEnd));

  // The summary (its groups in the order of their opcodes), a Summary Offset per group, Footer.
  const uint64_t summary_start = position_;
  RecordBuilder channel_counts;
  for (size_t i = 0; i < topics_.size(); ++i) {
    channel_counts.U16(static_cast<uint16_t>(i + 1)).U64(topics_[i].message_count);
  }
  const std::string statistics = RecordBuilder()
                                     .U64(message_count_)
                                     .U16(static_cast<uint16_t>(schema_by_type_.size()))
                                     .U32(static_cast<uint32_t>(topics_.size()))
                                     .U32(0)  // attachments
                                     .U32(0)  // metadata
                                     .U32(chunk_count_)
                                     .U64(message_count_ == 0 ? 0 : start_time_ns_)
                                     .U64(end_time_ns_)
                                     .String(channel_counts.bytes())
                                     .Record(kOpStatistics);
  std::string summary;
  RecordBuilder offsets;
  for (const auto& [op, group] :
       {std::pair<uint8_t, const std::string*>{kOpSchema, &schema_records_},
        {kOpChannel, &channel_records_},
        {kOpChunkIndex, &chunk_index_records_},
        {kOpStatistics, &statistics}}) {
    if (group->empty()) continue;
    offsets.Bytes(RecordBuilder()
                      .U8(op)
                      .U64(summary_start + summary.size())
                      .U64(group->size())
                      .Record(kOpSummaryOffset));
    summary += *group;
  }
  const uint64_t summary_offset_start = summary_start + summary.size();
  summary += offsets.bytes();
  // The footer's CRC covers the summary and the footer up to its own two offsets.
  RecordBuilder footer;
  footer.U8(kOpFooter).U64(/*content bytes=*/20).U64(summary_start).U64(summary_offset_start);
  summary += footer.bytes();
  const auto crc = static_cast<uint32_t>(
      crc32_z(0, reinterpret_cast<const Bytef*>(summary.data()), summary.size()));
  Put(summary);
  Put(RecordBuilder().U32(crc).bytes());
  Put(kMagic);
  out_.close();
  if (!out_) throw InputError(output_.path(), "cannot write (disk full?)");
  output_.Commit();
}

}  // namespace

std::unique_ptr<Rosbag2StorageReader> OpenMcapStorage(const fs::path& file) {
  return std::make_unique<McapStorageReader>(file);
}

std::unique_ptr<Rosbag2StorageWriter> CreateMcapStorage(const fs::path& file,
                                                        const McapWriteOptions& options) {
  return std::make_unique<McapStorageWriter>(file, options);
}

}  // namespace rgbdcal
