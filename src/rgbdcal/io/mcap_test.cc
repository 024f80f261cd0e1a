#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/rosbag2_storage.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using testing::TempDir;

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good());
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
T Load(const std::string& bytes, size_t offset) {
  T value = 0;
  for (size_t i = 0; i < sizeof(T); ++i) {
    value |= static_cast<T>(static_cast<T>(static_cast<uint8_t>(bytes.at(offset + i))) << 8 * i);
  }
  return value;
}

// --- MCAP written by hand, for the reader's tests --------------------------------------------

std::string Le(uint64_t value, int bytes) {
  std::string out;
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>(value >> 8 * i));
  return out;
}
std::string U16(uint64_t value) { return Le(value, 2); }
std::string U32(uint64_t value) { return Le(value, 4); }
std::string U64(uint64_t value) { return Le(value, 8); }
std::string Str(const std::string& text) { return U32(text.size()) + text; }

const std::string kMagic("\x89MCAP0\r\n", 8);

std::string Record(uint8_t op, const std::string& content) {
  return std::string(1, static_cast<char>(op)) + U64(content.size()) + content;
}
std::string Header() { return Record(0x01, Str("ros2") + Str("test")); }
std::string Schema(uint16_t id, const std::string& name) {
  return Record(0x03, U16(id) + Str(name) + Str("ros2msg") + Str("string data\n"));
}
std::string Channel(uint16_t id, uint16_t schema_id, const std::string& topic,
                    const std::string& qos = "") {
  const std::string metadata = Str("offered_qos_profiles") + Str(qos) + Str("other") + Str("x");
  return Record(0x04, U16(id) + U16(schema_id) + Str(topic) + Str("cdr") + Str(metadata));
}
std::string Message(uint16_t channel_id, uint64_t time_ns, const std::string& data) {
  return Record(0x05, U16(channel_id) + U32(7) + U64(time_ns) + U64(time_ns) + data);
}
uint32_t Crc(const std::string& bytes) {
  return static_cast<uint32_t>(
      crc32(0, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}
// A Chunk of `records`, stored as `stored` (the records compressed by `compression`).
std::string Chunk(const std::string& records, const std::string& compression,
                  const std::string& stored, uint64_t declared_size) {
  return Record(0x06, U64(1) + U64(2) + U64(declared_size) + U32(Crc(records)) + Str(compression) +
                          U64(stored.size()) + stored);
}
std::string Chunk(const std::string& records) {
  return Chunk(records, "", records, records.size());
}
std::string Zstd(const std::string& records) {
  std::string out(ZSTD_compressBound(records.size()), '\0');
  out.resize(ZSTD_compress(out.data(), out.size(), records.data(), records.size(), 3));
  return out;
}
std::string DataEnd() { return Record(0x0F, U32(0)); }
std::string Footer() { return Record(0x02, U64(0) + U64(0) + U32(0)); }
std::string Close(const std::string& data) { return data + DataEnd() + Footer() + kMagic; }

std::string Bytes(const std::vector<uint8_t>& data) { return {data.begin(), data.end()}; }

// The reason of the InputError that opening `path` throws ("" if it opens).
std::string OpenError(const fs::path& path) {
  try {
    OpenMcapStorage(path);
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), path);
    return error.reason();
  }
  return "";
}

// --- Round trips through the writer ----------------------------------------------------------

struct Written {
  uint32_t topic;
  uint64_t time_ns;
  std::vector<uint8_t> data;
};

std::vector<uint8_t> RandomBytes(size_t size, std::mt19937& rng) {
  std::vector<uint8_t> bytes(size);
  // Compressible, like images: runs of a few values.
  std::uniform_int_distribution<int> value(0, 3);
  for (uint8_t& byte : bytes) byte = static_cast<uint8_t>(value(rng) * 40);
  return bytes;
}

const std::vector<Rosbag2Topic> kTopics = {
    {"/camera/color/image_raw", "sensor_msgs/msg/Image", "cdr", "- history: 1\n  depth: 5\n"},
    {"/camera/depth/image_rect_raw", "sensor_msgs/msg/Image", "cdr", ""},
    {"/tf_static", "tf2_msgs/msg/TFMessage", "cdr", "- durability: 1\n"}};

// Three topics interleaved, times out of order across topics, a tie, and messages larger than a
// chunk.
std::vector<Written> WriteRecording(const fs::path& path, const McapWriteOptions& options) {
  std::mt19937 rng(7);
  std::vector<Written> written;
  const std::unique_ptr<Rosbag2StorageWriter> writer = CreateMcapStorage(path, options);
  for (size_t i = 0; i < kTopics.size(); ++i) {
    EXPECT_EQ(writer->AddTopic(kTopics[i], "uint32 height\n"), i);
  }
  for (int i = 0; i < 40; ++i) {
    const uint32_t topic = static_cast<uint32_t>(i % 3);
    // Topic 1 is stamped 25 ms before topic 0 of its round, though written after it; topic 2 ties
    // with topic 0.
    const uint64_t round_ns = 1'000'000'000ull + static_cast<uint64_t>(i / 3) * 33'000'000ull;
    const uint64_t time_ns = topic == 1 ? round_ns - 25'000'000ull : round_ns;
    const size_t size = i == 10 ? 3 * options.chunk_bytes : 50 + 37 * static_cast<size_t>(i);
    written.push_back({topic, time_ns, RandomBytes(size, rng)});
    writer->Write(topic, time_ns, written.back().data);
  }
  writer->Close();
  return written;
}

class McapRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(McapRoundTrip, ReadsBackTopicsAndMessagesInRecordTimeOrder) {
  const TempDir dir("round_trip_" + GetParam());
  const fs::path path = dir / "rec.mcap";
  McapWriteOptions options;
  options.compression = GetParam();
  options.chunk_bytes = 1000;
  const std::vector<Written> written = WriteRecording(path, options);

  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(path);
  EXPECT_EQ(reader->storage_id(), "mcap");
  EXPECT_EQ(reader->compression(), GetParam());
  EXPECT_EQ(reader->file_size_bytes(), fs::file_size(path));
  EXPECT_EQ(reader->path(), path);
  EXPECT_TRUE(reader->warnings().empty());
  ASSERT_EQ(reader->topics().size(), kTopics.size());
  for (size_t i = 0; i < kTopics.size(); ++i) {
    EXPECT_EQ(reader->topics()[i].name, kTopics[i].name);
    EXPECT_EQ(reader->topics()[i].type, kTopics[i].type);
    EXPECT_EQ(reader->topics()[i].serialization_format, "cdr");
    EXPECT_EQ(reader->topics()[i].offered_qos_profiles, kTopics[i].offered_qos_profiles);
  }

  // Expected: stable by time (a tie keeps the order written).
  std::vector<size_t> order(written.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return written[a].time_ns < written[b].time_ns; });
  const std::vector<Rosbag2Message>& messages = reader->messages();
  ASSERT_EQ(messages.size(), written.size());
  for (size_t k = 0; k < messages.size(); ++k) {
    const Written& expected = written[order[k]];
    EXPECT_EQ(messages[k].topic, expected.topic) << k;
    EXPECT_EQ(messages[k].record_time_ns, expected.time_ns) << k;
    EXPECT_EQ(reader->Read(messages[k]), expected.data) << k;
  }
  EXPECT_NE(order, [&] {
    std::vector<size_t> file_order(order.size());
    for (size_t i = 0; i < order.size(); ++i) file_order[i] = i;
    return file_order;
  }()) << "the recording should not already be in time order";
}

TEST_P(McapRoundTrip, ReadsFromSeveralThreads) {
  const TempDir dir("threads_" + GetParam());
  const fs::path path = dir / "rec.mcap";
  McapWriteOptions options;
  options.compression = GetParam();
  options.chunk_bytes = 500;
  WriteRecording(path, options);
  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(path);
  std::vector<std::vector<uint8_t>> expected;
  for (const Rosbag2Message& message : reader->messages())
    expected.push_back(reader->Read(message));

  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      // Each thread walks the messages from a different start, so chunks keep changing.
      const size_t n = expected.size();
      for (size_t i = 0; i < 3 * n; ++i) {
        const size_t k = (i * (t + 1) + static_cast<size_t>(t) * 7) % n;
        if (reader->Read(reader->messages()[k]) != expected[k]) ++mismatches[t];
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches, std::vector<int>(4, 0));
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip, ::testing::Values("zstd", "lz4", "none"));

TEST(McapWriter, WritesTheIndexAndSummaryItsFooterPointsTo) {
  const TempDir dir("summary");
  const fs::path path = dir / "rec.mcap";
  McapWriteOptions options;
  options.chunk_bytes = 800;
  const std::vector<Written> written = WriteRecording(path, options);
  const std::string file = ReadFile(path);
  ASSERT_GT(file.size(), 2 * kMagic.size() + 29);
  EXPECT_EQ(file.substr(0, 8), kMagic);
  EXPECT_EQ(file.substr(file.size() - 8), kMagic);
  EXPECT_EQ(file.substr(8 + 9, 8), Str("ros2"));

  const size_t footer = file.size() - 8 - 29;
  ASSERT_EQ(file[footer], 0x02);
  const auto summary_start = Load<uint64_t>(file, footer + 9);
  const auto summary_offset_start = Load<uint64_t>(file, footer + 17);
  const auto summary_crc = Load<uint32_t>(file, footer + 25);
  EXPECT_EQ(summary_crc, Crc(file.substr(summary_start, footer + 25 - summary_start)));
  // Data End just before the summary.
  EXPECT_EQ(file[summary_start - 13], 0x0F);

  // Every group a Summary Offset names holds records of its opcode, back to back.
  std::map<int, std::vector<size_t>> groups;  // opcode -> record offsets
  for (size_t at = summary_offset_start; at < footer;) {
    ASSERT_EQ(file[at], 0x0E);
    const int op = static_cast<uint8_t>(file[at + 9]);
    const auto start = Load<uint64_t>(file, at + 10);
    const auto length = Load<uint64_t>(file, at + 18);
    for (size_t record = start; record < start + length;
         record += 9 + Load<uint64_t>(file, record + 1)) {
      ASSERT_EQ(static_cast<uint8_t>(file[record]), op);
      groups[op].push_back(record);
    }
    at += 9 + Load<uint64_t>(file, at + 1);
  }
  EXPECT_EQ(groups[0x03].size(), 2u);  // two types
  EXPECT_EQ(groups[0x04].size(), 3u);
  ASSERT_EQ(groups[0x0B].size(), 1u);
  EXPECT_EQ(Load<uint64_t>(file, groups[0x0B][0] + 9), written.size());
  ASSERT_GT(groups[0x08].size(), 2u);

  // Each Chunk Index points at its chunk and at Message Index records after it; together the
  // message indexes list every message.
  size_t indexed = 0;
  for (const size_t index : groups[0x08]) {
    const auto chunk = Load<uint64_t>(file, index + 9 + 16);
    const auto chunk_bytes = Load<uint64_t>(file, index + 9 + 24);
    ASSERT_EQ(file[chunk], 0x06);
    EXPECT_EQ(chunk_bytes, 9 + Load<uint64_t>(file, chunk + 1));
    const auto map_bytes = Load<uint32_t>(file, index + 9 + 32);
    for (size_t entry = index + 9 + 36; entry < index + 9 + 36 + map_bytes; entry += 10) {
      const auto message_index = Load<uint64_t>(file, entry + 2);
      EXPECT_GE(message_index, chunk + chunk_bytes);
      ASSERT_EQ(file[message_index], 0x07);
      EXPECT_EQ(Load<uint16_t>(file, message_index + 9), Load<uint16_t>(file, entry));
      indexed += Load<uint32_t>(file, message_index + 11) / 16;
    }
    EXPECT_EQ(file.substr(chunk + 9 + 28, 8), Str("zstd"));
  }
  EXPECT_EQ(indexed, written.size());
}

TEST(McapWriter, DestroyedWithoutCloseLeavesNothing) {
  const TempDir dir("unclosed");
  const fs::path path = dir / "rec.mcap";
  {
    const std::unique_ptr<Rosbag2StorageWriter> writer = CreateMcapStorage(path);
    const uint32_t topic = writer->AddTopic(kTopics[0], "");
    writer->Write(topic, 5, {1, 2, 3});
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(McapWriter, RejectsMisuseAndUnwritablePaths) {
  const TempDir dir("misuse");
  const std::unique_ptr<Rosbag2StorageWriter> writer = CreateMcapStorage(dir / "rec.mcap");
  const uint32_t topic = writer->AddTopic(kTopics[0], "");
  EXPECT_EQ(writer->AddTopic(kTopics[0], ""), topic);  // the same topic again: the same index
  EXPECT_THROW(writer->Write(topic + 1, 5, {1}), std::logic_error);
  writer->Close();
  EXPECT_TRUE(fs::exists(dir / "rec.mcap"));
  EXPECT_THROW(writer->Close(), std::logic_error);
  EXPECT_THROW(writer->Write(topic, 5, {1}), std::logic_error);

  try {
    CreateMcapStorage(dir / "missing" / "rec.mcap");
    ADD_FAILURE() << "no error for a missing folder";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), dir / "missing" / "rec.mcap");
  }
  McapWriteOptions bz2;
  bz2.compression = "bz2";
  EXPECT_THROW(CreateMcapStorage(dir / "bz2.mcap", bz2), std::logic_error);
}

TEST(McapWriter, EmptyRecordingReadsBack) {
  const TempDir dir("empty_recording");
  CreateMcapStorage(dir / "rec.mcap")->Close();
  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(dir / "rec.mcap");
  EXPECT_TRUE(reader->topics().empty());
  EXPECT_TRUE(reader->messages().empty());
  EXPECT_TRUE(reader->warnings().empty());
  EXPECT_EQ(reader->compression(), "none");
}

// --- Files written by hand -------------------------------------------------------------------

TEST(McapReader, ReadsEveryTopLevelRecordTypeAndSkipsUnknownOnes) {
  const TempDir dir("every_record");
  const std::string chunk_records = Schema(2, "tf2_msgs/msg/TFMessage") +
                                    Channel(5, 2, "/tf", "qos: tf") + Record(0x81, "private") +
                                    Message(5, 30, "in chunk") + Message(1, 10, "in chunk too");
  const std::string attachment =
      U64(1) + U64(2) + Str("calib.yaml") + Str("text/plain") + U64(5) + "hello" + U32(0);
  const std::string metadata =
      Str("rosbag2") + Str(Str("serialized_bag_info") + Str("...") + Str("k") + Str("v"));
  const std::string data =
      kMagic + Header() + Schema(1, "sensor_msgs/msg/Image") + Channel(1, 1, "/image", "qos: a") +
      Channel(3, 0, "/no_schema") + Message(1, 20, "top level") + Record(0x09, attachment) +
      Record(0x0C, metadata) + Record(0x42, "a future record") + Record(0xF0, "") +
      Message(3, 5, "") + Chunk(chunk_records) + Record(0x07, U16(5) + U32(16) + U64(30) + U64(0)) +
      Record(0x07, U16(1) + U32(0)) + Schema(1, "sensor_msgs/msg/Image");
  const std::string summary =
      Schema(1, "sensor_msgs/msg/Image") + Channel(1, 1, "/image", "qos: a") +
      Record(0x0B,
             U64(4) + U16(2) + U32(3) + U32(1) + U32(1) + U32(1) + U64(5) + U64(30) + U32(0)) +
      Record(0x0A,
             U64(0) + U64(0) + U64(1) + U64(2) + U64(5) + Str("calib.yaml") + Str("text/plain")) +
      Record(0x0D, U64(0) + U64(0) + Str("rosbag2")) + Record(0x0E, "\x03" + U64(0) + U64(0));
  const fs::path path = dir / "all.mcap";
  WriteFile(path, data + DataEnd() + summary + Footer() + kMagic);

  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(path);
  EXPECT_TRUE(reader->warnings().empty());
  EXPECT_EQ(reader->compression(), "none");
  ASSERT_EQ(reader->topics().size(), 3u);
  EXPECT_EQ(reader->topics()[0].name, "/image");
  EXPECT_EQ(reader->topics()[0].type, "sensor_msgs/msg/Image");
  EXPECT_EQ(reader->topics()[0].offered_qos_profiles, "qos: a");
  EXPECT_EQ(reader->topics()[1].name, "/no_schema");
  EXPECT_EQ(reader->topics()[1].type, "");
  EXPECT_EQ(reader->topics()[2].name, "/tf");
  EXPECT_EQ(reader->topics()[2].type, "tf2_msgs/msg/TFMessage");
  EXPECT_EQ(reader->topics()[2].offered_qos_profiles, "qos: tf");
  const std::vector<Rosbag2Message>& messages = reader->messages();
  ASSERT_EQ(messages.size(), 4u);
  const std::vector<std::pair<uint64_t, std::string>> expected = {
      {5, ""}, {10, "in chunk too"}, {20, "top level"}, {30, "in chunk"}};
  const std::vector<uint32_t> topics = {1, 0, 0, 2};
  for (size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(messages[k].record_time_ns, expected[k].first);
    EXPECT_EQ(messages[k].topic, topics[k]);
    EXPECT_EQ(Bytes(reader->Read(messages[k])), expected[k].second);
  }
}

TEST(McapReader, NamesMixedCompressionsAndNeedsNoSummaryOrDataEnd) {
  const TempDir dir("mixed");
  const std::string records = Schema(1, "a/msg/B") + Channel(1, 1, "/a") + Message(1, 2, "zz");
  const fs::path path = dir / "mixed.mcap";
  // No Data End, no summary: the footer follows the data.
  WriteFile(path, kMagic + Header() + Chunk(records, "zstd", Zstd(records), records.size()) +
                      Message(1, 1, "plain") + Footer() + kMagic);
  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(path);
  EXPECT_EQ(reader->compression(), "none+zstd");
  EXPECT_TRUE(reader->warnings().empty());
  ASSERT_EQ(reader->messages().size(), 2u);
  EXPECT_EQ(Bytes(reader->Read(reader->messages()[0])), "plain");
  EXPECT_EQ(Bytes(reader->Read(reader->messages()[1])), "zz");
}

TEST(McapReader, MergesChannelsOfOneTopic) {
  const TempDir dir("merge");
  const fs::path path = dir / "merge.mcap";
  WriteFile(path, Close(kMagic + Header() + Schema(1, "a/msg/B") + Channel(1, 1, "/a") +
                        Channel(2, 1, "/a") + Message(2, 1, "x") + Message(1, 2, "y")));
  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(path);
  ASSERT_EQ(reader->topics().size(), 1u);
  ASSERT_EQ(reader->messages().size(), 2u);
  EXPECT_EQ(reader->messages()[0].topic, 0u);
  EXPECT_EQ(reader->messages()[1].topic, 0u);
}

// --- Bad input -------------------------------------------------------------------------------

TEST(McapReader, RejectsFilesThatAreNotMcap) {
  const TempDir dir("not_mcap");
  WriteFile(dir / "empty.mcap", "");
  EXPECT_THAT(OpenError(dir / "empty.mcap"), HasSubstr("empty"));
  WriteFile(dir / "short.mcap", "\x89MC");
  EXPECT_THAT(OpenError(dir / "short.mcap"), HasSubstr("no MCAP magic"));
  WriteFile(dir / "bag.mcap", "#ROSBAG V2.0\n" + std::string(100, '\0'));
  EXPECT_THAT(OpenError(dir / "bag.mcap"), HasSubstr("not an MCAP file (no MCAP magic)"));
  WriteFile(dir / "no_header.mcap", Close(kMagic + Schema(1, "a/msg/B")));
  EXPECT_THAT(OpenError(dir / "no_header.mcap"), HasSubstr("is not a Header record"));
  WriteFile(dir / "magic_only.mcap", kMagic);
  EXPECT_THAT(OpenError(dir / "magic_only.mcap"), HasSubstr("no whole Header record"));
  WriteFile(dir / "cut_header.mcap", kMagic + Header().substr(0, 12));
  EXPECT_THAT(OpenError(dir / "cut_header.mcap"), HasSubstr("no whole Header record"));
  EXPECT_THAT(OpenError(dir / "missing.mcap"), HasSubstr("cannot open"));
  EXPECT_THAT(OpenError(dir.path()), HasSubstr("folder"));
}

TEST(McapReader, RejectsARecordLongerThanTheFile) {
  const TempDir dir("overflow");
  const fs::path path = dir / "overflow.mcap";
  const std::string prefix = kMagic + Header() + Schema(1, "a/msg/B");
  WriteFile(path, Close(prefix + "\x05" + U64(1ull << 63) + std::string(30, '\0')));
  const std::string expected = "record at byte " + std::to_string(prefix.size()) +
                               " (opcode 0x05) declares 9223372036854775808 bytes, past the end";
  EXPECT_THAT(OpenError(path), HasSubstr(expected));

  // Inside a chunk: against the chunk.
  const std::string records = Schema(1, "a/msg/B") + "\x04" + U64(~0ull);
  WriteFile(path, Close(kMagic + Header() + Chunk(records)));
  EXPECT_THAT(OpenError(path), HasSubstr("past the end of the chunk"));

  // A string longer than its record.
  WriteFile(path, Close(kMagic + Header() + Record(0x03, U16(1) + U32(1000) + "abc")));
  EXPECT_THAT(OpenError(path), HasSubstr("its name runs past the end of the record"));

  // A message too short for its header.
  WriteFile(path, Close(kMagic + Header() + Schema(1, "a/msg/B") + Channel(1, 1, "/a") +
                        Record(0x05, U16(1) + U32(0))));
  EXPECT_THAT(OpenError(path), HasSubstr("shorter (6 bytes) than its 22-byte header"));
}

TEST(McapReader, RejectsUndeclaredChannelsAndSchemas) {
  const TempDir dir("undeclared");
  const fs::path path = dir / "undeclared.mcap";
  const std::string prefix = kMagic + Header() + Schema(1, "a/msg/B") + Channel(1, 1, "/a");
  WriteFile(path, Close(prefix + Message(7, 1, "x")));
  EXPECT_THAT(OpenError(path), HasSubstr("message record at byte " + std::to_string(prefix.size()) +
                                         " is on channel 7, which no Channel record declares"));
  WriteFile(path, Close(prefix + Chunk(Message(1, 1, "x") + Message(2, 1, "y"))));
  EXPECT_THAT(OpenError(path), HasSubstr("is on channel 2, which no Channel record declares"));
  // A channel declared only after its message.
  WriteFile(path, Close(prefix + Message(2, 1, "x") + Channel(2, 1, "/b")));
  EXPECT_THAT(OpenError(path), HasSubstr("channel 2"));
  WriteFile(path, Close(prefix + Channel(2, 9, "/b")));
  EXPECT_THAT(OpenError(path), HasSubstr("refers to schema 9, which no Schema record declares"));
  WriteFile(path, Close(prefix + Channel(1, 1, "/other")));
  EXPECT_THAT(OpenError(path), HasSubstr("redeclares channel 1"));
}

TEST(McapReader, RejectsCorruptChunks) {
  const TempDir dir("chunks");
  const fs::path path = dir / "chunk.mcap";
  const std::string prefix = kMagic + Header();
  const std::string records = Schema(1, "a/msg/B") + Channel(1, 1, "/a") +
                              Message(1, 1, std::string(2000, 'a')) + Message(1, 2, "b");

  WriteFile(path, Close(prefix + Chunk(records, "bz2", records, records.size())));
  EXPECT_THAT(OpenError(path), HasSubstr("chunk at byte " + std::to_string(prefix.size()) +
                                         ": unknown compression 'bz2'"));

  // A flipped byte: uncompressed, the CRC catches it; in zstd, the CRC or zstd's own checks.
  std::string flipped = Chunk(records);
  flipped[flipped.size() - 32 - 100] ^= 0x01;  // in the first message's data
  WriteFile(path, Close(prefix + flipped));
  EXPECT_THAT(OpenError(path), HasSubstr("CRC mismatch"));
  const std::string compressed = Zstd(records);
  size_t rejected = 0;
  for (size_t at = 0; at < compressed.size(); ++at) {
    std::string bad = compressed;
    bad[at] ^= 0x10;
    WriteFile(path, Close(prefix + Chunk(records, "zstd", bad, records.size())));
    // (A few bits of a zstd frame header change nothing.)
    const std::string reason = OpenError(path);
    if (reason.empty()) continue;
    EXPECT_THAT(reason, HasSubstr("chunk at byte " + std::to_string(prefix.size())))
        << "flipped byte " << at;
    ++rejected;
  }
  EXPECT_GT(rejected, compressed.size() / 2);

  // Declared sizes other than the decompressed one.
  for (const uint64_t declared : {records.size() - 1, records.size() + 1}) {
    WriteFile(path, Close(prefix + Chunk(records, "zstd", compressed, declared)));
    EXPECT_THAT(OpenError(path),
                HasSubstr("do not decompress to the " + std::to_string(declared) + " bytes"));
  }
  WriteFile(path, Close(prefix + Chunk(records, "", records, records.size() + 1)));
  EXPECT_THAT(OpenError(path), HasSubstr("cannot hold"));
  // More than the format can expand to, or than any chunk holds: refused before allocating.
  WriteFile(path, Close(prefix + Chunk(records, "lz4", compressed, 1ull << 40)));
  EXPECT_THAT(OpenError(path), HasSubstr("declares 1099511627776 bytes uncompressed"));
  WriteFile(path, Close(prefix + Chunk(records, "zstd", compressed, 300'000'000)));
  EXPECT_THAT(OpenError(path), HasSubstr("cannot hold"));

  // Records that overrun the chunk record.
  std::string overrun = Chunk(records);
  const size_t records_length_at = 9 + 28 + 4;
  overrun.replace(records_length_at, 8, U64(records.size() + 1));
  WriteFile(path, Close(prefix + overrun));
  EXPECT_THAT(OpenError(path), HasSubstr("run past the end of the record"));
}

TEST(McapReader, ReadsTheWholeRecordsOfATruncatedFile) {
  const TempDir dir("truncated");
  const fs::path full_path = dir / "full.mcap";
  McapWriteOptions options;
  options.chunk_bytes = 300;
  options.compression = "lz4";
  std::mt19937 rng(3);
  {
    const std::unique_ptr<Rosbag2StorageWriter> writer = CreateMcapStorage(full_path, options);
    writer->AddTopic(kTopics[0], "uint8 x\n");
    writer->AddTopic(kTopics[1], "");
    for (uint64_t i = 0; i < 12; ++i) {
      writer->Write(static_cast<uint32_t>(i % 2), 100 + i, RandomBytes(40 + 20 * i, rng));
    }
    writer->Close();
  }
  const std::string file = ReadFile(full_path);
  const std::unique_ptr<Rosbag2StorageReader> full = OpenMcapStorage(full_path);
  ASSERT_EQ(full->messages().size(), 12u);

  const size_t header_end = 8 + 9 + Load<uint64_t>(file, 9);
  const fs::path path = dir / "cut.mcap";
  size_t opened = 0;
  size_t previous_count = 0;
  for (size_t size = 0; size < file.size(); ++size) {
    WriteFile(path, file.substr(0, size));
    std::unique_ptr<Rosbag2StorageReader> reader;
    try {
      reader = OpenMcapStorage(path);
    } catch (const InputError& error) {
      EXPECT_LT(size, header_end) << "only a cut Header may fail; reason: " << error.reason();
      continue;
    }
    ++opened;
    ASSERT_EQ(reader->warnings().size(), 1u) << size;
    EXPECT_THAT(reader->warnings()[0], HasSubstr("truncated at byte"));
    const std::vector<Rosbag2Message>& messages = reader->messages();
    EXPECT_THAT(reader->warnings()[0],
                HasSubstr("read " + std::to_string(messages.size()) + " messages"));
    ASSERT_LE(messages.size(), full->messages().size());
    EXPECT_GE(messages.size(), previous_count) << size;
    previous_count = messages.size();
    for (size_t k = 0; k < messages.size(); ++k) {
      EXPECT_EQ(messages[k].record_time_ns, full->messages()[k].record_time_ns);
      EXPECT_EQ(reader->Read(messages[k]), full->Read(full->messages()[k])) << size << " " << k;
    }
  }
  EXPECT_GT(opened, file.size() / 2);
  EXPECT_EQ(previous_count, 12u) << "a file cut in its summary still has every message";
}

TEST(McapReader, StopsAtTheZerosACrashLeavesAfterTheLastRecord) {
  const TempDir dir("zero_tail");
  const fs::path path = dir / "crashed.mcap";
  const std::string data = kMagic + Header() + Schema(1, "a/msg/B") + Channel(1, 1, "/a") +
                           Message(1, 1, "abc") + Message(1, 2, "def");
  WriteFile(path, data + std::string(4096, '\0'));
  const std::unique_ptr<Rosbag2StorageReader> reader = OpenMcapStorage(path);
  ASSERT_EQ(reader->messages().size(), 2u);
  ASSERT_EQ(reader->warnings().size(), 1u);
  EXPECT_THAT(reader->warnings()[0], HasSubstr("truncated at byte " + std::to_string(data.size())));
  EXPECT_THAT(reader->warnings()[0], HasSubstr("read 2 messages"));
  EXPECT_EQ(Bytes(reader->Read(reader->messages()[1])), "def");
}

TEST(McapReader, RejectsATruncatedFileThatClaimsToBeWhole) {
  // The closing magic says the file is whole: a record running into it is corruption.
  const TempDir dir("claims_whole");
  const fs::path path = dir / "cut.mcap";
  const std::string data = kMagic + Header() + Schema(1, "a/msg/B") + Channel(1, 1, "/a");
  const std::string message = Message(1, 1, "abcdef");
  WriteFile(path, data + message.substr(0, message.size() - 2) + kMagic);
  EXPECT_THAT(OpenError(path), HasSubstr("past the end of the file"));
  WriteFile(path, data + kMagic);
  EXPECT_THAT(OpenError(path), HasSubstr("no Footer record"));
}

}  // namespace
}  // namespace rgbdcal
