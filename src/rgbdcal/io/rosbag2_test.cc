#include "rgbdcal/io/rosbag2.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

std::vector<uint8_t> Bytes(const std::string& text) { return {text.begin(), text.end()}; }

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// A metadata.yaml of these fields (each "  key: value\n").
std::string Metadata(const std::string& fields) {
  return "rosbag2_bagfile_information:\n" + fields;
}

// Two topics, written out of record-time order across them, as messages arrive.
void WriteSmallRecording(const fs::path& folder, const std::string& storage_id,
                         uint64_t time_offset_ns = 0) {
  Rosbag2Writer writer(folder, storage_id);
  Rosbag2Topic images{"/camera/camera/color/image_raw", "sensor_msgs/msg/Image", "cdr",
                      Rosbag2QosProfiles(false)};
  Rosbag2Topic tf_static{"/tf_static", "tf2_msgs/msg/TFMessage", "cdr", Rosbag2QosProfiles(true)};
  const uint32_t a = writer.AddTopic(images, "uint32 height\n");
  const uint32_t b = writer.AddTopic(tf_static, "");
  writer.Write(a, time_offset_ns + 30, Bytes("image 30"));
  writer.Write(b, time_offset_ns + 10, Bytes("tf 10"));
  writer.Write(a, time_offset_ns + 20, Bytes("image 20"));
  writer.Close();
}

std::vector<std::string> ReadAll(const Rosbag2Recording& recording) {
  std::vector<std::string> texts;
  for (const Rosbag2Recording::Message& message : recording.messages()) {
    const std::vector<uint8_t> bytes = recording.Read(message);
    texts.emplace_back(bytes.begin(), bytes.end());
  }
  return texts;
}

void ExpectOpenError(const fs::path& path, const fs::path& named, const std::string& reason_part) {
  try {
    const Rosbag2Recording recording(path);
    ADD_FAILURE() << path << ": no error, expected one containing '" << reason_part << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), named);
    EXPECT_THAT(e.what(), HasSubstr(reason_part)) << path;
  }
}

class Rosbag2Test : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Storages, Rosbag2Test, ::testing::Values("mcap", "sqlite3"));

// The folder `ros2 bag record -o` writes, read back whole and through its one storage file.
TEST_P(Rosbag2Test, AFolderRoundTripsAndItsStorageFileReadsAlone) {
  const std::string storage_id = GetParam();
  TempDir dir("rosbag2_round_trip");
  const fs::path folder = dir / "cuboid_0_1";
  WriteSmallRecording(folder, storage_id);
  const std::string file_name = storage_id == "mcap" ? "cuboid_0_1_0.mcap" : "cuboid_0_1_0.db3";
  ASSERT_TRUE(fs::exists(folder / "metadata.yaml"));
  ASSERT_TRUE(fs::exists(folder / file_name));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1)
      << "no temporary folder is left beside the recording";
  EXPECT_TRUE(IsRosbag2Path(folder));
  EXPECT_TRUE(IsRosbag2Path(folder / file_name));
  EXPECT_FALSE(IsRosbag2Path(dir.path()));

  for (const fs::path& path : {folder, folder / file_name}) {
    const Rosbag2Recording recording(path);
    EXPECT_EQ(recording.storage_id(), storage_id);
    EXPECT_EQ(recording.file_count(), 1u);
    ASSERT_EQ(recording.topics().size(), 2u);
    EXPECT_EQ(recording.topics()[0].name, "/camera/camera/color/image_raw");
    EXPECT_EQ(recording.topics()[1].type, "tf2_msgs/msg/TFMessage");
    EXPECT_EQ(recording.topics()[1].offered_qos_profiles, Rosbag2QosProfiles(true));
    EXPECT_THAT(ReadAll(recording), ::testing::ElementsAre("tf 10", "image 20", "image 30"));
    EXPECT_EQ(recording.messages()[0].record_time_ns, 10u);
  }
}

// What rosbag2 needs to play the folder back: the storage, the files and the counts.
TEST_P(Rosbag2Test, MetadataStatesTheStorageFilesAndCounts) {
  TempDir dir("rosbag2_metadata");
  WriteSmallRecording(dir / "rec", GetParam());
  std::ifstream in(dir / "rec" / "metadata.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("storage_identifier: " + GetParam()));
  EXPECT_THAT(text, HasSubstr("message_count: 3"));
  EXPECT_THAT(text, HasSubstr("nanoseconds_since_epoch: 10"));
  EXPECT_THAT(text, HasSubstr("nanoseconds: 20"));  // the duration, 30 - 10
  EXPECT_THAT(text, HasSubstr("- rec_0." + std::string(GetParam() == "mcap" ? "mcap" : "db3")));
}

// A split recording (rosbag2's --max-bag-size): its files' messages merge in record-time order.
TEST_P(Rosbag2Test, TheFilesOfASplitRecordingMerge) {
  TempDir dir("rosbag2_split");
  WriteSmallRecording(dir / "a", GetParam());
  WriteSmallRecording(dir / "b", GetParam(), 5);
  const std::string extension = GetParam() == "mcap" ? ".mcap" : ".db3";
  fs::create_directory(dir / "split");
  fs::copy_file(dir / "a" / ("a_0" + extension), dir / "split" / ("split_0" + extension));
  fs::copy_file(dir / "b" / ("b_0" + extension), dir / "split" / ("split_1" + extension));
  WriteText(
      dir / "split" / "metadata.yaml",
      Metadata("  version: 5\n  storage_identifier: " + GetParam() +
               "\n  relative_file_paths: [split_0" + extension + ", split_1" + extension + "]\n"));
  const Rosbag2Recording recording(dir / "split");
  EXPECT_EQ(recording.file_count(), 2u);
  EXPECT_EQ(recording.topics().size(), 2u);
  EXPECT_THAT(ReadAll(recording), ::testing::ElementsAre("tf 10", "tf 10", "image 20", "image 20",
                                                         "image 30", "image 30"));
  EXPECT_EQ(recording.messages()[1].record_time_ns, 15u);
  EXPECT_EQ(recording.messages()[1].file, 1u);
}

TEST(Rosbag2, WhatIsNotARecordingIsNamed) {
  TempDir dir("rosbag2_errors");
  const fs::path folder = dir / "rec";
  fs::create_directory(folder);
  ExpectOpenError(folder, folder, "without metadata.yaml");
  WriteText(folder / "metadata.yaml", "{not yaml");
  ExpectOpenError(folder, folder / "metadata.yaml", "not valid YAML");
  WriteText(folder / "metadata.yaml", "other: 1\n");
  ExpectOpenError(folder, folder / "metadata.yaml", "not a rosbag2 recording");
  WriteText(folder / "metadata.yaml",
            Metadata("  storage_identifier: bag\n  relative_file_paths: [rec_0.bag]\n"));
  ExpectOpenError(folder, folder / "metadata.yaml", "storage 'bag' is not read");
  WriteText(folder / "metadata.yaml",
            Metadata("  storage_identifier: mcap\n  compression_format: zstd\n  compression_mode: "
                     "FILE\n  relative_file_paths: [rec_0.mcap.zstd]\n"));
  ExpectOpenError(folder, folder / "metadata.yaml", "compressed (zstd, mode FILE)");
  WriteText(folder / "metadata.yaml",
            Metadata("  storage_identifier: mcap\n  relative_file_paths: [rec_0.mcap]\n"));
  ExpectOpenError(folder, folder / "rec_0.mcap", "listed in metadata.yaml but does not exist");
  WriteText(folder / "metadata.yaml",
            Metadata("  storage_identifier: mcap\n  relative_file_paths: []\n"));
  ExpectOpenError(folder, folder / "metadata.yaml", "lists no storage files");
  ExpectOpenError(dir / "none.mcap", dir / "none.mcap", "does not exist");

  // One topic with two types across the files of a recording.
  {
    Rosbag2Writer writer(dir / "other", "mcap");
    writer.Write(writer.AddTopic({"/tf_static", "std_msgs/msg/String", "cdr", ""}, ""), 1,
                 Bytes("x"));
    writer.Close();
  }
  WriteSmallRecording(dir / "small", "mcap");
  fs::copy_file(dir / "small" / "small_0.mcap", folder / "rec_0.mcap");
  fs::copy_file(dir / "other" / "other_0.mcap", folder / "rec_1.mcap");
  WriteText(
      folder / "metadata.yaml",
      Metadata("  storage_identifier: mcap\n  relative_file_paths: [rec_0.mcap, rec_1.mcap]\n"));
  ExpectOpenError(folder, folder / "rec_1.mcap", "topic /tf_static is std_msgs/msg/String (cdr)");
}

TEST(Rosbag2, AWriterLeavesNothingUnlessClosedAndReplacesOnlyARecording) {
  TempDir dir("rosbag2_writer");
  {
    Rosbag2Writer writer(dir / "rec", "mcap");
    writer.Write(writer.AddTopic({"/a", "std_msgs/msg/String", "cdr", ""}, ""), 1, Bytes("x"));
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 0);

  WriteSmallRecording(dir / "rec", "mcap");
  WriteSmallRecording(dir / "rec", "sqlite3");  // an earlier recording is replaced
  EXPECT_EQ(Rosbag2Recording(dir / "rec").storage_id(), "sqlite3");
  EXPECT_FALSE(fs::exists(dir / "rec" / "rec_0.mcap"));

  fs::create_directory(dir / "photos");
  try {
    Rosbag2Writer writer(dir / "photos", "mcap");
    ADD_FAILURE() << "wrote over a folder that is not a recording";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("exists and is not a rosbag2 recording"));
  }
  EXPECT_THROW(Rosbag2Writer(dir / "no" / "rec", "mcap"), InputError);
}

}  // namespace
}  // namespace rgbdcal
