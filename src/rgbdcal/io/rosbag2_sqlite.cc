// rosbag2's SQLite 3 storage (rosbag2_storage_sqlite3): a `topics` table, a `messages` table of
// (id, topic_id, timestamp, data) with an index on timestamp, and from Humble on `schema` and
// `metadata` tables. The columns of `topics` grew over the distributions (offered_qos_profiles
// from Foxy's later releases, type_description_hash from Iron), so they are read by name.
#include <sqlite3.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>

#include "rgbdcal/io/rosbag2_storage.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
namespace {

// The schema version and distribution Humble writes into `schema`.
constexpr int kSchemaVersion = 3;
constexpr const char* kRosDistro = "humble";

// A prepared statement, finalized on destruction.
class Statement {
 public:
  Statement() = default;
  Statement(sqlite3* db, const std::string& sql, int* rc) {
    *rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr);
  }
  Statement(Statement&& other) noexcept : stmt_(std::exchange(other.stmt_, nullptr)) {}
  Statement& operator=(Statement&& other) noexcept {
    std::swap(stmt_, other.stmt_);
    return *this;
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

std::string ColumnText(sqlite3_stmt* stmt, int column) {
  const unsigned char* text = sqlite3_column_text(stmt, column);
  return text ? std::string(reinterpret_cast<const char*>(text),
                            static_cast<size_t>(sqlite3_column_bytes(stmt, column)))
              : std::string();
}

// A path as an SQLite URI ("file:" and the path, with every character that could end or escape
// it percent-encoded).
std::string FileUri(const fs::path& file) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string uri = "file:";
  for (const unsigned char c : fs::absolute(file).string()) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '/' || c == '.' || c == '_' || c == '-' || c == '~';
    if (plain) {
      uri += static_cast<char>(c);
    } else {
      uri += '%';
      uri += kHex[c >> 4];
      uri += kHex[c & 0xf];
    }
  }
  return uri;
}

class SqliteReader : public Rosbag2StorageReader {
 public:
  explicit SqliteReader(const fs::path& file) : path_(file) {
    std::error_code ec;
    if (!fs::exists(file, ec)) throw InputError(file, "file does not exist");
    if (fs::is_directory(file, ec)) throw InputError(file, "is a folder, not a .db3 file");
    file_size_bytes_ = fs::file_size(file, ec);
    if (ec) throw InputError(file, "cannot read file size: " + ec.message());
    // SQLite reads an empty file as an empty database; it is no recording.
    if (file_size_bytes_ == 0) throw InputError(file, "not a rosbag2 SQLite file: file is empty");
    CheckHeader();
    // A recorder in write-ahead-log mode that died leaves its last transactions in the log; an
    // immutable connection does not read it.
    fs::path wal = file;
    wal += "-wal";
    if (fs::exists(wal, ec)) {
      warnings_.push_back("the write-ahead log " + wal.filename().string() +
                          " beside the file is not read: the messages in it are left out");
    }
    // Read-only and immutable: SQLite neither creates a file nor a journal, a -wal or a -shm
    // beside it (a recording may sit in a read-only folder, and reading must not change it).
    const int rc = sqlite3_open_v2((FileUri(file) + "?mode=ro&immutable=1").c_str(), &db_,
                                   SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
    if (rc != SQLITE_OK) {
      const std::string reason = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
      sqlite3_close(db_);
      throw InputError(file, "cannot open the SQLite file: " + reason);
    }
    try {
      ReadTopics();
      ReadMessages();
      read_ = Prepare("SELECT data FROM messages WHERE id = ?");
    } catch (...) {
      read_ = Statement();
      sqlite3_close(db_);
      throw;
    }
  }

  ~SqliteReader() override {
    read_ = Statement();
    sqlite3_close(db_);
  }

  const fs::path& path() const override { return path_; }
  std::string storage_id() const override { return "sqlite3"; }
  std::string compression() const override { return "none"; }
  uint64_t file_size_bytes() const override { return file_size_bytes_; }
  const std::vector<Rosbag2Topic>& topics() const override { return topics_; }
  const std::vector<Rosbag2Message>& messages() const override { return messages_; }
  std::vector<std::string> warnings() const override { return warnings_; }

  std::vector<uint8_t> Read(const Rosbag2Message& message) const override {
    const std::lock_guard<std::mutex> lock(mutex_);
    sqlite3_stmt* stmt = read_.get();
    const auto id = static_cast<int64_t>(message.location);  // messages() holds ids as stored
    sqlite3_reset(stmt);
    sqlite3_bind_int64(stmt, 1, id);
    const int rc = sqlite3_step(stmt);
    if (rc == SQLITE_DONE) {
      throw InputError(path_, "message id " + std::to_string(id) + " is not in the messages table");
    }
    if (rc != SQLITE_ROW) Fail("reading message id " + std::to_string(id));
    const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(stmt, 0));
    const int size = sqlite3_column_bytes(stmt, 0);  // after the blob: the blob's own size
    std::vector<uint8_t> bytes;
    if (data != nullptr) bytes.assign(data, data + size);  // null for an empty blob
    sqlite3_reset(stmt);
    return bytes;
  }

 private:
  // SQLite's own words for the last error: "file is not a database", "database disk image is
  // malformed", ...
  [[noreturn]] void Fail(const std::string& doing) const {
    const int code = sqlite3_errcode(db_);
    const std::string reason = sqlite3_errmsg(db_);
    if (code == SQLITE_NOTADB) throw InputError(path_, "not a rosbag2 SQLite file: " + reason);
    throw InputError(path_, "corrupt SQLite database (" + doing + "): " + reason);
  }

  Statement Prepare(const std::string& sql) const {
    int rc = SQLITE_OK;
    Statement statement(db_, sql, &rc);
    if (rc != SQLITE_OK) Fail("preparing \"" + sql + "\"");
    return statement;
  }

  // A file cut short reads as zeroed pages, which can pass for a message's last bytes, and SQLite
  // notices only when it reaches a page past the end: compare the size its header declares (valid
  // when "version-valid-for" matches the change counter, as every SQLite since 3.7.0 writes).
  void CheckHeader() const {
    uint8_t header[100] = {};
    std::ifstream in(path_, std::ios::binary);
    in.read(reinterpret_cast<char*>(header), sizeof(header));
    const auto be32 = [&](int at) {
      return static_cast<uint32_t>(header[at]) << 24 | static_cast<uint32_t>(header[at + 1]) << 16 |
             static_cast<uint32_t>(header[at + 2]) << 8 | header[at + 3];
    };
    if (std::memcmp(header, "SQLite format 3", 16) != 0) {
      throw InputError(path_,
                       "not a rosbag2 SQLite file: it does not start with the SQLite header");
    }
    if (file_size_bytes_ < sizeof(header)) {
      throw InputError(path_, "truncated SQLite database: " + std::to_string(file_size_bytes_) +
                                  " bytes, less than its 100-byte header");
    }
    const uint32_t page_field = static_cast<uint32_t>(header[16]) << 8 | header[17];
    const uint64_t page_bytes = page_field == 1 ? 65536 : page_field;
    const uint32_t pages = be32(28);
    if (be32(24) == be32(92) && page_bytes * pages > file_size_bytes_) {
      throw InputError(path_, "truncated SQLite database: its header declares " +
                                  std::to_string(pages) + " pages of " +
                                  std::to_string(page_bytes) + " bytes, the file holds " +
                                  std::to_string(file_size_bytes_) + " bytes");
    }
  }

  // The column names of `table`; empty when there is no such table.
  std::set<std::string> Columns(const std::string& table) const {
    const Statement statement = Prepare("PRAGMA table_info(" + table + ")");
    std::set<std::string> columns;
    int rc;
    while ((rc = sqlite3_step(statement.get())) == SQLITE_ROW) {
      columns.insert(ColumnText(statement.get(), 1));
    }
    if (rc != SQLITE_DONE) Fail("reading the columns of " + table);
    return columns;
  }

  void RequireColumns(const std::string& table, const std::set<std::string>& columns,
                      std::initializer_list<const char*> required) const {
    if (columns.empty()) {
      throw InputError(path_, "not a rosbag2 SQLite file: it has no '" + table + "' table");
    }
    for (const char* column : required) {
      if (columns.count(column) == 0) {
        throw InputError(path_, "not a rosbag2 SQLite file: its '" + table +
                                    "' table has no column '" + column + "'");
      }
    }
  }

  void ReadTopics() {
    const std::set<std::string> columns = Columns("topics");
    RequireColumns("topics", columns, {"id", "name", "type", "serialization_format"});
    const bool has_qos = columns.count("offered_qos_profiles") > 0;
    const Statement statement =
        Prepare(std::string("SELECT id, name, type, serialization_format") +
                (has_qos ? ", offered_qos_profiles" : "") + " FROM topics ORDER BY id");
    sqlite3_stmt* stmt = statement.get();
    int rc;
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
      Rosbag2Topic topic;
      topic.name = ColumnText(stmt, 1);
      topic.type = ColumnText(stmt, 2);
      topic.serialization_format = ColumnText(stmt, 3);
      if (has_qos) topic.offered_qos_profiles = ColumnText(stmt, 4);
      topic_index_.emplace(sqlite3_column_int64(stmt, 0), static_cast<uint32_t>(topics_.size()));
      topics_.push_back(std::move(topic));
    }
    if (rc != SQLITE_DONE) Fail("reading the topics table");
  }

  void ReadMessages() {
    RequireColumns("messages", Columns("messages"), {"id", "topic_id", "timestamp", "data"});
    const Statement statement =
        Prepare("SELECT id, topic_id, timestamp FROM messages ORDER BY timestamp, id");
    sqlite3_stmt* stmt = statement.get();
    int rc;
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
      const int64_t id = sqlite3_column_int64(stmt, 0);
      const int64_t topic_id = sqlite3_column_int64(stmt, 1);
      const int64_t timestamp = sqlite3_column_int64(stmt, 2);
      if (sqlite3_column_type(stmt, 1) != SQLITE_INTEGER ||
          sqlite3_column_type(stmt, 2) != SQLITE_INTEGER) {
        throw InputError(path_, "message id " + std::to_string(id) +
                                    " has a topic_id or timestamp that is not an integer");
      }
      const auto topic = topic_index_.find(topic_id);
      if (topic == topic_index_.end()) {
        throw InputError(path_, "message id " + std::to_string(id) + " names topic id " +
                                    std::to_string(topic_id) + ", which the topics table lacks");
      }
      if (timestamp < 0) {
        throw InputError(path_, "message id " + std::to_string(id) +
                                    " has the negative timestamp " + std::to_string(timestamp));
      }
      messages_.push_back(
          {topic->second, static_cast<uint64_t>(timestamp), static_cast<uint64_t>(id)});
    }
    if (rc != SQLITE_DONE) Fail("reading the messages table");
  }

  fs::path path_;
  sqlite3* db_ = nullptr;
  uint64_t file_size_bytes_ = 0;
  std::vector<Rosbag2Topic> topics_;
  std::unordered_map<int64_t, uint32_t> topic_index_;  // topics.id -> index into topics_
  std::vector<Rosbag2Message> messages_;
  std::vector<std::string> warnings_;
  mutable std::mutex mutex_;  // a connection runs one statement at a time
  Statement read_;
};

class SqliteWriter : public Rosbag2StorageWriter {
 public:
  explicit SqliteWriter(const fs::path& file) : output_(file) {
    if (sqlite3_open_v2(output_.temp_path().c_str(), &db_,
                        SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
      const std::string reason = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw InputError(file, "cannot write: " + reason);
    }
    try {
      // The file is a temporary one, renamed only once complete: a journal would protect nothing.
      Execute("setting it up", "PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF");
      Execute("creating the tables",
              "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
              "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, "
              "metadata TEXT NOT NULL);"
              "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
              "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
              "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, "
              "timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
              "CREATE INDEX timestamp_idx ON messages (timestamp ASC);");
      Execute("writing the schema version",
              "INSERT INTO schema (schema_version, ros_distro) VALUES (" +
                  std::to_string(kSchemaVersion) + ", '" + kRosDistro + "')");
      Execute("starting the transaction", "BEGIN");
      insert_topic_ = Prepare(
          "INSERT INTO topics (id, name, type, serialization_format, offered_qos_profiles) "
          "VALUES (?, ?, ?, ?, ?)");
      insert_message_ =
          Prepare("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)");
    } catch (...) {
      CloseDatabase();
      throw;
    }
  }

  ~SqliteWriter() override { CloseDatabase(); }  // the output path removes the temporary file

  // Humble's SQLite storage keeps no message definitions (its schema has no table for them).
  uint32_t AddTopic(const Rosbag2Topic& topic, const std::string& /*message_definition*/) override {
    THROW_CHECK(db_ != nullptr) << "AddTopic after Close";
    const auto index = static_cast<uint32_t>(topic_count_);
    sqlite3_stmt* stmt = insert_topic_.get();
    sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(index) + 1);  // rosbag2 counts from 1
    BindText(stmt, 2, topic.name);
    BindText(stmt, 3, topic.type);
    BindText(stmt, 4, topic.serialization_format);
    BindText(stmt, 5, topic.offered_qos_profiles);
    Step(stmt, "adding topic " + topic.name);
    ++topic_count_;
    return index;
  }

  void Write(uint32_t topic, uint64_t record_time_ns, const std::vector<uint8_t>& data) override {
    THROW_CHECK(db_ != nullptr) << "Write after Close";
    THROW_CHECK(topic < topic_count_) << "topic " << topic << " of " << topic_count_;
    THROW_CHECK(record_time_ns >= 1 && record_time_ns <= static_cast<uint64_t>(INT64_MAX))
        << "record time " << record_time_ns << " ns";
    sqlite3_stmt* stmt = insert_message_.get();
    sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(topic) + 1);
    sqlite3_bind_int64(stmt, 2, static_cast<sqlite3_int64>(record_time_ns));
    // A zero-length blob, not NULL, for an empty message (the column is NOT NULL).
    if (data.empty()) {
      sqlite3_bind_zeroblob(stmt, 3, 0);
    } else {
      sqlite3_bind_blob64(stmt, 3, data.data(), data.size(), SQLITE_STATIC);
    }
    Step(stmt, "writing a message");
  }

  void Close() override {
    THROW_CHECK(db_ != nullptr) << "Close called twice";
    try {
      insert_topic_ = Statement();
      insert_message_ = Statement();
      Execute("committing the messages", "COMMIT");
    } catch (...) {
      CloseDatabase();
      throw;
    }
    const int rc = sqlite3_close(db_);
    db_ = nullptr;
    if (rc != SQLITE_OK) {
      throw InputError(output_.path(), std::string("cannot write: ") + sqlite3_errstr(rc));
    }
    output_.Commit();
  }

 private:
  [[noreturn]] void Fail(const std::string& doing) const {
    throw InputError(output_.path(), "cannot write (" + doing + "): " + sqlite3_errmsg(db_));
  }

  void Execute(const char* doing, const std::string& sql) {
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) Fail(doing);
  }

  Statement Prepare(const std::string& sql) {
    int rc = SQLITE_OK;
    Statement statement(db_, sql, &rc);
    if (rc != SQLITE_OK) Fail("preparing an insert");
    return statement;
  }

  static void BindText(sqlite3_stmt* stmt, int index, const std::string& text) {
    sqlite3_bind_text64(stmt, index, text.data(), text.size(), SQLITE_STATIC, SQLITE_UTF8);
  }

  void Step(sqlite3_stmt* stmt, const std::string& doing) {
    const int rc = sqlite3_step(stmt);
    sqlite3_reset(stmt);
    sqlite3_clear_bindings(stmt);
    if (rc != SQLITE_DONE) Fail(doing);
  }

  void CloseDatabase() {
    insert_topic_ = Statement();
    insert_message_ = Statement();
    sqlite3_close(db_);
    db_ = nullptr;
  }

  AtomicOutputPath output_;
  sqlite3* db_ = nullptr;
  size_t topic_count_ = 0;
  Statement insert_topic_;
  Statement insert_message_;
};

}  // namespace

std::unique_ptr<Rosbag2StorageReader> OpenSqliteStorage(const fs::path& file) {
  return std::make_unique<SqliteReader>(file);
}

std::unique_ptr<Rosbag2StorageWriter> CreateSqliteStorage(const fs::path& file) {
  return std::make_unique<SqliteWriter>(file);
}

}  // namespace rgbdcal
