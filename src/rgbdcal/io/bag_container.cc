#include "rgbdcal/io/bag_container.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <cstring>
#include <fstream>
#include <optional>
#include <string_view>
#include <vector>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
constexpr uint8_t kOpBagHeader = 0x03;
constexpr uint8_t kOpIndexData = 0x04;
constexpr uint8_t kOpChunk = 0x05;
constexpr uint8_t kOpChunkInfo = 0x06;
constexpr uint8_t kOpConnection = 0x07;
// Record headers are a handful of short fields; anything larger is corruption.
constexpr uint32_t kMaxHeaderBytes = 1u << 20;

// Header fields of one record: name -> raw value bytes.
using Fields = std::map<std::string, std::string, std::less<>>;

class Scanner {
 public:
  explicit Scanner(const std::filesystem::path& path) : path_(path) {
    in_.open(path, std::ios::binary);
    if (!in_) throw InputError(path, "cannot open file for reading");
    std::error_code ec;
    size_ = std::filesystem::file_size(path, ec);
    if (ec) throw InputError(path, "cannot read file size: " + ec.message());
  }

  [[noreturn]] void Fail(uint64_t offset, const std::string& what) const {
    throw InputError(path_, "not a valid ROS bag: " + what + " (at byte " + std::to_string(offset) +
                                " of " + std::to_string(size_) + ")");
  }

  uint64_t size() const { return size_; }

  void ReadAt(uint64_t offset, void* out, uint64_t n, const char* what) {
    if (offset > size_ || n > size_ - offset) {
      Fail(offset, std::string("file is truncated: ") + what + " runs past the end");
    }
    in_.seekg(static_cast<std::streamoff>(offset));
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in_) Fail(offset, std::string("read error in ") + what);
  }

  uint32_t ReadU32At(uint64_t offset, const char* what) {
    uint8_t bytes[4];
    ReadAt(offset, bytes, 4, what);
    return static_cast<uint32_t>(bytes[0]) | static_cast<uint32_t>(bytes[1]) << 8 |
           static_cast<uint32_t>(bytes[2]) << 16 | static_cast<uint32_t>(bytes[3]) << 24;
  }

  struct Record {
    uint64_t offset = 0;
    Fields fields;
    uint8_t op = 0;
    uint64_t data_offset = 0;
    uint32_t data_len = 0;
    uint64_t end = 0;
  };

  // Reads the record at `offset`: its header fields and where its data lies (the data is not read).
  Record ReadRecord(uint64_t offset) {
    Record record;
    record.offset = offset;
    const uint32_t header_len = ReadU32At(offset, "record header length");
    if (header_len > kMaxHeaderBytes)
      Fail(offset, "record header length " + std::to_string(header_len));
    std::string header(header_len, '\0');
    ReadAt(offset + 4, header.data(), header_len, "record header");
    record.fields = ParseFields(header, offset + 4);
    const auto op = record.fields.find("op");
    if (op == record.fields.end() || op->second.size() != 1)
      Fail(offset, "record without an op field");
    record.op = static_cast<uint8_t>(op->second[0]);
    const uint64_t data_len_offset = offset + 4 + header_len;
    record.data_len = ReadU32At(data_len_offset, "record data length");
    record.data_offset = data_len_offset + 4;
    if (record.data_offset > size_ || record.data_len > size_ - record.data_offset) {
      Fail(offset, "file is truncated: record data of " + std::to_string(record.data_len) +
                       " bytes runs past the end");
    }
    record.end = record.data_offset + record.data_len;
    return record;
  }

  Fields ParseFields(std::string_view buffer, uint64_t base) const {
    Fields fields;
    size_t pos = 0;
    while (pos < buffer.size()) {
      if (buffer.size() - pos < 4) Fail(base + pos, "truncated header field");
      uint32_t len;
      std::memcpy(&len, buffer.data() + pos, 4);
      pos += 4;
      if (len > buffer.size() - pos) Fail(base + pos, "header field runs past its header");
      const std::string_view field(buffer.data() + pos, len);
      const size_t eq = field.find('=');
      if (eq == std::string_view::npos) Fail(base + pos, "header field without '='");
      fields.emplace(std::string(field.substr(0, eq)), std::string(field.substr(eq + 1)));
      pos += len;
    }
    return fields;
  }

  template <typename T>
  T Field(const Record& record, std::string_view name) const {
    const auto it = record.fields.find(name);
    if (it == record.fields.end() || it->second.size() != sizeof(T)) {
      Fail(record.offset, "record lacks a valid '" + std::string(name) + "' field");
    }
    T value;
    std::memcpy(&value, it->second.data(), sizeof(T));
    return value;
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  uint64_t size_ = 0;
};

// Decompresses `chunk` and walks its records (message data and connection records): each header
// and each connection header parsed as the library will, each length within the chunk.
void CheckChunkRecords(Scanner& scanner, const Scanner::Record& chunk, const std::string& kind,
                       uint32_t uncompressed) {
  std::string stored(chunk.data_len, '\0');
  scanner.ReadAt(chunk.data_offset, stored.data(), stored.size(), "chunk data");
  std::string plain;
  if (kind == "none") {
    plain = std::move(stored);
  } else {
    plain.resize(uncompressed);
    unsigned int size = uncompressed;
    const bool ok =
        kind == "lz4"
            ? roslz4_buffToBuffDecompress(stored.data(), static_cast<unsigned int>(stored.size()),
                                          plain.data(), &size) == ROSLZ4_OK
            : BZ2_bzBuffToBuffDecompress(plain.data(), &size, stored.data(),
                                         static_cast<unsigned int>(stored.size()), 0, 0) == BZ_OK;
    if (!ok || size != uncompressed) {
      scanner.Fail(chunk.offset, kind + " chunk does not decompress to the " +
                                     std::to_string(uncompressed) + " bytes it declares");
    }
  }
  const auto u32_at = [&](size_t pos) {
    uint32_t value;
    std::memcpy(&value, plain.data() + pos, 4);
    return value;
  };
  const uint64_t base = chunk.data_offset;  // (offsets in errors: the chunk's data, then inside)
  const std::string_view records(plain);
  size_t pos = 0;
  while (pos < plain.size()) {
    if (plain.size() - pos < 4) scanner.Fail(base, "truncated record in a chunk");
    const uint32_t header_len = u32_at(pos);
    if (header_len > plain.size() - pos - 4) {
      scanner.Fail(base, "record header in a chunk runs past the chunk");
    }
    const Fields fields = scanner.ParseFields(records.substr(pos + 4, header_len), base);
    const auto op = fields.find("op");
    if (op == fields.end() || op->second.size() != 1) {
      scanner.Fail(base, "record without an op field in a chunk");
    }
    pos += 4 + header_len;
    if (plain.size() - pos < 4) scanner.Fail(base, "truncated record in a chunk");
    const uint32_t data_len = u32_at(pos);
    pos += 4;
    if (data_len > plain.size() - pos) scanner.Fail(base, "record data in a chunk runs past it");
    if (static_cast<uint8_t>(op->second[0]) == kOpConnection) {
      scanner.ParseFields(records.substr(pos, data_len), base);
    }
    pos += data_len;
  }
}

}  // namespace

BagContainerInfo ScanBagContainer(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, "file does not exist");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, "is a folder, not a .bag file");
  Scanner scanner(path);
  BagContainerInfo info;
  info.file_size = scanner.size();
  if (info.file_size == 0) throw InputError(path, "file is empty");

  char magic[13] = {};
  if (info.file_size < kMagic.size()) {
    throw InputError(path, "not a ROS bag: file is too short to hold the '#ROSBAG V2.0' magic");
  }
  scanner.ReadAt(0, magic, kMagic.size(), "magic");
  if (std::string_view(magic, kMagic.size()) != kMagic) {
    if (std::string_view(magic, 9) == "#ROSBAG V") {
      throw InputError(path, "unsupported ROS bag version '" +
                                 std::string(magic + 8, strnlen(magic + 8, 5) - 1) +
                                 "' (only V2.0, as the RealSense SDK writes, is supported)");
    }
    // A ROS 2 recording's storage is chosen by its name (rosbag2.h): say so for one misnamed.
    const std::string_view start(magic, kMagic.size());
    const char* ros2 = start.substr(0, 5) == "\x89MCAP"         ? "an MCAP file"
                       : start.substr(0, 13) == "SQLite format" ? "an SQLite database"
                                                                : nullptr;
    throw InputError(path, std::string("not a ROS bag v2.0 file (no '#ROSBAG V2.0' magic)") +
                               (ros2 ? std::string(": ") + ros2 +
                                           ", as a ROS 2 recording stores its messages; name it "
                                           ".mcap or .db3, or give its rosbag2 folder"
                                     : ""));
  }

  const Scanner::Record header = scanner.ReadRecord(kMagic.size());
  if (header.op != kOpBagHeader) scanner.Fail(header.offset, "first record is not the bag header");
  info.index_pos = scanner.Field<uint64_t>(header, "index_pos");
  info.connection_count = scanner.Field<uint32_t>(header, "conn_count");
  info.chunk_count = scanner.Field<uint32_t>(header, "chunk_count");
  if (info.index_pos == 0) {
    throw InputError(
        path, "recording has no index: it was not closed properly (cut off while recording)");
  }
  if (info.index_pos < header.end || info.index_pos >= info.file_size) {
    scanner.Fail(header.offset, "index position " + std::to_string(info.index_pos) +
                                    " lies outside the file (truncated?)");
  }

  // The index section: connection records, then one chunk-info record per chunk.
  uint64_t offset = info.index_pos;
  uint32_t connections = 0;
  std::vector<uint64_t> chunk_positions;
  while (offset < info.file_size) {
    const Scanner::Record record = scanner.ReadRecord(offset);
    if (record.op == kOpConnection) {
      // Its data is the connection header (topic, type, md5sum, message_definition) in the same
      // field encoding, which the bag library parses without checking each field's length
      // against the data's: checked here.
      if (record.data_len > kMaxHeaderBytes) {
        scanner.Fail(offset, "connection header of " + std::to_string(record.data_len) + " bytes");
      }
      std::string data(record.data_len, '\0');
      scanner.ReadAt(record.data_offset, data.data(), data.size(), "connection header");
      scanner.ParseFields(data, record.data_offset);
      ++connections;
    } else if (record.op == kOpChunkInfo) {
      chunk_positions.push_back(scanner.Field<uint64_t>(record, "chunk_pos"));
    } else {
      scanner.Fail(offset, "unexpected record type " + std::to_string(record.op) + " in the index");
    }
    offset = record.end;
  }
  if (connections != info.connection_count) {
    throw InputError(
        path, "not a valid ROS bag: header declares " + std::to_string(info.connection_count) +
                  " connections, index holds " + std::to_string(connections) + " (truncated?)");
  }
  if (chunk_positions.size() != info.chunk_count) {
    throw InputError(path, "not a valid ROS bag: header declares " +
                               std::to_string(info.chunk_count) + " chunks, index holds " +
                               std::to_string(chunk_positions.size()) + " (truncated?)");
  }

  for (const uint64_t chunk_pos : chunk_positions) {
    if (chunk_pos < header.end || chunk_pos >= info.index_pos) {
      scanner.Fail(chunk_pos, "chunk position outside the chunk section");
    }
    const Scanner::Record chunk = scanner.ReadRecord(chunk_pos);
    if (chunk.op != kOpChunk) scanner.Fail(chunk_pos, "chunk-info points at a non-chunk record");
    const auto compression = chunk.fields.find("compression");
    if (compression == chunk.fields.end())
      scanner.Fail(chunk_pos, "chunk without compression field");
    const std::string& kind = compression->second;
    if (kind != "none" && kind != "lz4" && kind != "bz2") {
      scanner.Fail(chunk_pos, "unknown chunk compression '" + kind + "'");
    }
    const uint32_t uncompressed = scanner.Field<uint32_t>(chunk, "size");
    if (uncompressed > kMaxChunkBytes) {
      scanner.Fail(chunk_pos, "chunk declares " + std::to_string(uncompressed) + " bytes");
    }
    // LZ4 cannot expand data by more than ~255:1, so a larger claim is corruption; checking it here
    // keeps a damaged size field from making the bag library allocate hundreds of megabytes.
    if (kind == "lz4" && uncompressed > 255ull * chunk.data_len + 65536) {
      scanner.Fail(chunk_pos, "LZ4 chunk of " + std::to_string(chunk.data_len) +
                                  " bytes cannot hold the " + std::to_string(uncompressed) +
                                  " bytes it declares");
    }
    if (kind == "none" && uncompressed != chunk.data_len) {
      scanner.Fail(chunk_pos, "uncompressed chunk size differs from its data length");
    }
    CheckChunkRecords(scanner, chunk, kind, uncompressed);
    ++info.chunks_by_compression[kind];
    info.chunks.push_back({chunk.data_offset, chunk.data_len, uncompressed, kind});
    info.largest_chunk_bytes = std::max<uint64_t>(info.largest_chunk_bytes, uncompressed);

    // Index-data records follow the chunk, one per connection in it, until the next chunk or index.
    offset = chunk.end;
    while (offset < info.index_pos) {
      const Scanner::Record index = scanner.ReadRecord(offset);
      if (index.op != kOpIndexData) break;
      const uint32_t count = scanner.Field<uint32_t>(index, "count");
      if (static_cast<uint64_t>(count) * 12 != index.data_len) {
        scanner.Fail(offset, "index record's entry count does not match its size");
      }
      std::vector<uint8_t> entries(index.data_len);
      scanner.ReadAt(index.data_offset, entries.data(), entries.size(), "index entries");
      for (uint32_t i = 0; i < count; ++i) {
        uint32_t message_offset;
        std::memcpy(&message_offset, entries.data() + 12 * i + 8, 4);
        // A message record needs at least its two length words inside the chunk.
        if (static_cast<uint64_t>(message_offset) + 8 > uncompressed) {
          scanner.Fail(offset, "index entry points past the end of its chunk");
        }
      }
      info.message_count += count;
      offset = index.end;
    }
  }
  return info;
}

}  // namespace rgbdcal
