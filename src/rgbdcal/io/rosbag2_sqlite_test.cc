#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <random>
#include <set>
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

std::set<std::string> FileNames(const TempDir& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    names.insert(entry.path().filename().string());
  }
  return names;
}

// Runs `sql` on the database at `file` (created if missing), as another tool would write it.
void ExecSql(const fs::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  EXPECT_EQ(rc, SQLITE_OK) << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(db);
}

void WriteFile(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary) << bytes;
}

std::vector<uint8_t> RandomBytes(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> bytes(n);
  for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
  return bytes;
}

std::string ErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Opens `file` and reads every message: the error on the way, if any.
std::string OpenAndReadError(const fs::path& file) {
  return ErrorOf([&] {
    const auto reader = OpenSqliteStorage(file);
    for (const Rosbag2Message& message : reader->messages()) reader->Read(message);
  });
}

struct Written {
  uint32_t topic;
  uint64_t time_ns;
  std::vector<uint8_t> data;
};

const std::string kQos =
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: "
    "2147483647\n    nsec: 4294967295\n";

// Three topics; record times out of order across topics, a tie, an empty and a multi-page blob.
std::vector<Written> WriteSample(const fs::path& file) {
  const auto writer = CreateSqliteStorage(file);
  EXPECT_EQ(writer->AddTopic({"/camera/color/image_raw", "sensor_msgs/msg/Image", "cdr", kQos},
                             "uint32 height\n"),
            0u);
  EXPECT_EQ(
      writer->AddTopic({"/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", "cdr", ""}, ""),
      1u);
  EXPECT_EQ(
      writer->AddTopic({"/tf_static", "tf2_msgs/msg/TFMessage", "cdr", "- durability: 1\n"}, ""),
      2u);
  const std::vector<Written> written = {
      {0, 300, RandomBytes(100000, 1)}, {1, 100, RandomBytes(17, 2)},  {2, 200, {}},
      {1, 300, RandomBytes(5, 3)},      {0, 50, RandomBytes(3000, 4)}, {2, 1, RandomBytes(1, 5)},
  };
  for (const Written& w : written) writer->Write(w.topic, w.time_ns, w.data);
  writer->Close();
  return written;
}

// --- Round trip ----------------------------------------------------------------------------------

TEST(Rosbag2Sqlite, ReadsWhatItWrote) {
  TempDir dir("sqlite_roundtrip");
  const fs::path file = dir / "bag_0.db3";
  const std::vector<Written> written = WriteSample(file);
  EXPECT_EQ(FileNames(dir), std::set<std::string>{"bag_0.db3"});

  const auto reader = OpenSqliteStorage(file);
  EXPECT_EQ(reader->path(), file);
  EXPECT_EQ(reader->storage_id(), "sqlite3");
  EXPECT_EQ(reader->compression(), "none");
  EXPECT_EQ(reader->file_size_bytes(), fs::file_size(file));
  EXPECT_TRUE(reader->warnings().empty());
  ASSERT_EQ(reader->topics().size(), 3u);
  EXPECT_EQ(reader->topics()[0].name, "/camera/color/image_raw");
  EXPECT_EQ(reader->topics()[0].type, "sensor_msgs/msg/Image");
  EXPECT_EQ(reader->topics()[0].serialization_format, "cdr");
  EXPECT_EQ(reader->topics()[0].offered_qos_profiles, kQos);
  EXPECT_EQ(reader->topics()[1].type, "sensor_msgs/msg/CameraInfo");
  EXPECT_EQ(reader->topics()[1].offered_qos_profiles, "");
  EXPECT_EQ(reader->topics()[2].offered_qos_profiles, "- durability: 1\n");

  // By record time; the tie at 300 ns in the order written.
  const std::vector<size_t> order = {5, 4, 1, 2, 0, 3};
  ASSERT_EQ(reader->messages().size(), order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    const Rosbag2Message& message = reader->messages()[i];
    const Written& w = written[order[i]];
    EXPECT_EQ(message.topic, w.topic) << i;
    EXPECT_EQ(message.record_time_ns, w.time_ns) << i;
    EXPECT_EQ(reader->Read(message), w.data) << i;
  }

  // Humble's schema table, and no file created beside the database by reading it.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(
      sqlite3_prepare_v2(db, "SELECT schema_version, ros_distro FROM schema", -1, &stmt, nullptr),
      SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), 3);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 1)), "humble");
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  EXPECT_EQ(FileNames(dir), std::set<std::string>{"bag_0.db3"});
}

TEST(Rosbag2Sqlite, WriterWithoutCloseLeavesNothing) {
  TempDir dir("sqlite_abandoned");
  {
    const auto writer = CreateSqliteStorage(dir / "bag_0.db3");
    writer->AddTopic({"/tf", "tf2_msgs/msg/TFMessage", "cdr", ""}, "");
    writer->Write(0, 10, RandomBytes(10, 1));
    EXPECT_FALSE(fs::exists(dir / "bag_0.db3"));
  }
  EXPECT_TRUE(FileNames(dir).empty());
}

TEST(Rosbag2Sqlite, WriterNamesAMissingFolder) {
  TempDir dir("sqlite_no_folder");
  EXPECT_THAT(ErrorOf([&] { CreateSqliteStorage(dir / "missing" / "bag_0.db3"); }),
              HasSubstr("does not exist"));
}

TEST(Rosbag2Sqlite, ConcurrentReadsReturnTheRightBlobs) {
  TempDir dir("sqlite_threads");
  const fs::path file = dir / "bag_0.db3";
  std::vector<std::vector<uint8_t>> blobs;
  {
    const auto writer = CreateSqliteStorage(file);
    writer->AddTopic({"/a", "std_msgs/msg/String", "cdr", ""}, "");
    for (unsigned i = 0; i < 64; ++i) {
      blobs.push_back(RandomBytes(100 + 997 * (i % 7), i));
      writer->Write(0, i + 1, blobs.back());
    }
    writer->Close();
  }
  const auto reader = OpenSqliteStorage(file);
  ASSERT_EQ(reader->messages().size(), blobs.size());
  std::atomic<int> mismatches{0};
  const auto read_all = [&](bool reverse) {
    for (int round = 0; round < 20; ++round) {
      for (size_t k = 0; k < blobs.size(); ++k) {
        const size_t i = reverse ? blobs.size() - 1 - k : k;
        if (reader->Read(reader->messages()[i]) != blobs[i]) ++mismatches;
      }
    }
  };
  std::thread first(read_all, false);
  std::thread second(read_all, true);
  first.join();
  second.join();
  EXPECT_EQ(mismatches.load(), 0);
}

// --- Other distributions' layouts ----------------------------------------------------------------

TEST(Rosbag2Sqlite, ReadsIronLayout) {
  TempDir dir("sqlite_iron");
  const fs::path file = dir / "iron_0.db3";
  ExecSql(file,
          "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
          "INSERT INTO schema VALUES (4, 'iron');"
          "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, "
          "metadata TEXT NOT NULL);"
          "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
          "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, "
          "type_description_hash TEXT NOT NULL);"
          "CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, "
          "encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL, "
          "type_description_hash TEXT NOT NULL);"
          "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, "
          "timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
          "CREATE INDEX timestamp_idx ON messages (timestamp ASC);"
          "INSERT INTO topics VALUES (7, '/tf', 'tf2_msgs/msg/TFMessage', 'cdr', 'qos-tf', "
          "'RIHS01_abc');"
          "INSERT INTO topics VALUES (3, '/image', 'sensor_msgs/msg/Image', 'cdr', 'qos-image', "
          "'RIHS01_def');"
          "INSERT INTO messages (id, topic_id, timestamp, data) VALUES "
          "(10, 7, 2000, x'000100000000'), (11, 3, 1000, x'0001'), (12, 7, 1000, x'');");
  const auto reader = OpenSqliteStorage(file);
  ASSERT_EQ(reader->topics().size(), 2u);  // in id order
  EXPECT_EQ(reader->topics()[0].name, "/image");
  EXPECT_EQ(reader->topics()[0].offered_qos_profiles, "qos-image");
  EXPECT_EQ(reader->topics()[1].name, "/tf");
  ASSERT_EQ(reader->messages().size(), 3u);
  EXPECT_EQ(reader->messages()[0].topic, 0u);
  EXPECT_EQ(reader->messages()[0].record_time_ns, 1000u);
  EXPECT_EQ(reader->messages()[0].location, 11u);
  EXPECT_EQ(reader->messages()[1].topic, 1u);
  EXPECT_EQ(reader->messages()[1].location, 12u);
  EXPECT_EQ(reader->messages()[2].record_time_ns, 2000u);
  EXPECT_EQ(reader->Read(reader->messages()[0]), (std::vector<uint8_t>{0x00, 0x01}));
  EXPECT_TRUE(reader->Read(reader->messages()[1]).empty());
  EXPECT_EQ(reader->Read(reader->messages()[2]).size(), 6u);
}

TEST(Rosbag2Sqlite, WarnsOfAWriteAheadLogItDoesNotRead) {
  TempDir dir("sqlite_wal");
  const fs::path file = dir / "bag_0.db3";
  WriteSample(file);
  WriteFile(dir / "bag_0.db3-wal", "");
  const auto reader = OpenSqliteStorage(file);
  EXPECT_EQ(reader->messages().size(), 6u);
  ASSERT_EQ(reader->warnings().size(), 1u);
  EXPECT_THAT(reader->warnings()[0], HasSubstr("bag_0.db3-wal"));
}

TEST(Rosbag2Sqlite, ReadsFoxyLayoutWithoutQos) {
  TempDir dir("sqlite_foxy");
  const fs::path file = dir / "foxy_0.db3";
  ExecSql(file,
          "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
          "serialization_format TEXT NOT NULL);"
          "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, "
          "timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
          "INSERT INTO topics VALUES (1, '/camera_info', 'sensor_msgs/msg/CameraInfo', 'cdr');"
          "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, 5, x'00010000');");
  const auto reader = OpenSqliteStorage(file);
  ASSERT_EQ(reader->topics().size(), 1u);
  EXPECT_EQ(reader->topics()[0].type, "sensor_msgs/msg/CameraInfo");
  EXPECT_EQ(reader->topics()[0].offered_qos_profiles, "");
  ASSERT_EQ(reader->messages().size(), 1u);
  EXPECT_EQ(reader->Read(reader->messages()[0]), (std::vector<uint8_t>{0, 1, 0, 0}));
}

// --- Errors --------------------------------------------------------------------------------------

TEST(Rosbag2Sqlite, RejectsFilesThatAreNoRecording) {
  TempDir dir("sqlite_not");
  EXPECT_THAT(OpenAndReadError(dir / "missing.db3"), HasSubstr("does not exist"));
  EXPECT_TRUE(FileNames(dir).empty());  // nothing created by trying

  WriteFile(dir / "empty.db3", "");
  EXPECT_THAT(OpenAndReadError(dir / "empty.db3"),
              HasSubstr("not a rosbag2 SQLite file: file is empty"));
  WriteFile(dir / "text.db3", "topics:\n  - name: /tf\n    type: tf2_msgs/msg/TFMessage\n");
  EXPECT_THAT(OpenAndReadError(dir / "text.db3"), HasSubstr("not a rosbag2 SQLite file"));
  const std::vector<uint8_t> noise = RandomBytes(8192, 9);
  WriteFile(dir / "noise.db3", std::string(noise.begin(), noise.end()));
  EXPECT_THAT(OpenAndReadError(dir / "noise.db3"), HasSubstr("not a rosbag2 SQLite file"));
  fs::create_directory(dir / "folder.db3");
  EXPECT_THAT(OpenAndReadError(dir / "folder.db3"), HasSubstr("is a folder"));

  ExecSql(dir / "other.db3",
          "CREATE TABLE points(x REAL, y REAL); INSERT INTO points VALUES (1, 2);");
  EXPECT_THAT(OpenAndReadError(dir / "other.db3"),
              HasSubstr("not a rosbag2 SQLite file: it has no 'topics' table"));
  ExecSql(dir / "no_messages.db3",
          "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
          "serialization_format TEXT NOT NULL);");
  EXPECT_THAT(OpenAndReadError(dir / "no_messages.db3"), HasSubstr("it has no 'messages' table"));
  ExecSql(dir / "no_data.db3",
          "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, "
          "serialization_format TEXT);"
          "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER);");
  EXPECT_THAT(OpenAndReadError(dir / "no_data.db3"),
              HasSubstr("its 'messages' table has no column 'data'"));
}

TEST(Rosbag2Sqlite, RejectsInconsistentMessages) {
  TempDir dir("sqlite_inconsistent");
  const std::string tables =
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
      "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, "
      "timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
      "INSERT INTO topics VALUES (1, '/tf', 'tf2_msgs/msg/TFMessage', 'cdr', '');";
  ExecSql(dir / "dangling.db3", tables +
                                    "INSERT INTO messages VALUES (1, 1, 5, x'00'), "
                                    "(2, 4, 6, x'00');");
  EXPECT_THAT(OpenAndReadError(dir / "dangling.db3"),
              HasSubstr("message id 2 names topic id 4, which the topics table lacks"));
  ExecSql(dir / "negative.db3", tables + "INSERT INTO messages VALUES (1, 1, -5, x'00');");
  EXPECT_THAT(OpenAndReadError(dir / "negative.db3"),
              HasSubstr("message id 1 has the negative timestamp -5"));
  ExecSql(dir / "text_time.db3", tables + "INSERT INTO messages VALUES (1, 1, 'noon', x'00');");
  EXPECT_THAT(OpenAndReadError(dir / "text_time.db3"), HasSubstr("is not an integer"));

  ExecSql(dir / "fine.db3", tables + "INSERT INTO messages VALUES (1, 1, 5, x'00');");
  const auto reader = OpenSqliteStorage(dir / "fine.db3");
  Rosbag2Message gone = reader->messages().at(0);
  gone.location = 99;
  EXPECT_THAT(ErrorOf([&] { reader->Read(gone); }),
              HasSubstr("message id 99 is not in the messages table"));
}

TEST(Rosbag2Sqlite, TruncatedFilesAreErrorsNotCrashes) {
  TempDir dir("sqlite_truncated");
  const fs::path whole = dir / "whole.db3";
  WriteSample(whole);
  std::ifstream in(whole, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 8192u);
  for (const size_t size : {size_t{10}, size_t{100}, size_t{1000}, size_t{4096}, size_t{5000},
                            bytes.size() / 2, bytes.size() - 4096, bytes.size() - 1}) {
    const fs::path cut = dir / ("cut_" + std::to_string(size) + ".db3");
    WriteFile(cut, bytes.substr(0, size));
    const std::string error = OpenAndReadError(cut);
    EXPECT_THAT(error, ::testing::AnyOf(HasSubstr("truncated"), HasSubstr("not a rosbag2 SQLite"),
                                        HasSubstr("corrupt")))
        << "cut at " << size << " of " << bytes.size() << " bytes";
  }
  // The schema's b-tree page overwritten: SQLite's own words name the problem.
  std::string corrupt = bytes;
  std::fill(corrupt.begin() + 100, corrupt.begin() + 4096, '\xff');
  WriteFile(dir / "corrupt.db3", corrupt);
  EXPECT_THAT(OpenAndReadError(dir / "corrupt.db3"),
              HasSubstr("corrupt SQLite database (preparing \"PRAGMA table_info(topics)\"): "
                        "database disk image is malformed"));
}

}  // namespace
}  // namespace rgbdcal
