#include "rgbdcal/io/ply.h"

#include <gtest/gtest.h>

#include <fstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;

class PlyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rgbdcal_ply_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WriteText(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }
  fs::path dir_;
};

ViewCloud Sample() {
  ViewCloud cloud;
  for (int i = 0; i < 5; ++i) {
    cloud.points_m.emplace_back(0.1f * i, -0.25f * i, 1.0f + 1e-4f * i);
    cloud.colors_rgb.push_back({static_cast<uint8_t>(i), 128, 255});
    cloud.view.push_back(i % 2);
  }
  cloud.view_names = {"cuboid_0_1", "cuboid_1_1"};
  return cloud;
}

TEST_F(PlyTest, RoundTripIsBitExact) {
  const ViewCloud cloud = Sample();
  WritePly(dir_ / "cloud.ply", cloud);
  EXPECT_GT(fs::file_size(dir_ / "cloud.ply"), 5 * 19u);
  const ViewCloud read = ReadPly(dir_ / "cloud.ply");
  ASSERT_EQ(read.size(), cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(read.points_m[i], cloud.points_m[i]);
    EXPECT_EQ(read.colors_rgb[i], cloud.colors_rgb[i]);
    EXPECT_EQ(read.view[i], cloud.view[i]);
  }
  EXPECT_EQ(read.view_names, cloud.view_names);
  // The header is what other tools parse.
  std::ifstream in(dir_ / "cloud.ply", std::ios::binary);
  std::string header((std::istreambuf_iterator<char>(in)), {});
  header = header.substr(0, header.find("end_header"));
  EXPECT_NE(header.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(header.find("element vertex 5\n"), std::string::npos);
  EXPECT_NE(header.find("property int view\n"), std::string::npos);
}

TEST_F(PlyTest, EmptyCloudRoundTrips) {
  WritePly(dir_ / "empty.ply", ViewCloud{});
  EXPECT_EQ(ReadPly(dir_ / "empty.ply").size(), 0u);
}

TEST_F(PlyTest, BadFilesNameTheFileAndTheProblem) {
  WritePly(dir_ / "cloud.ply", Sample());
  std::ifstream in(dir_ / "cloud.ply", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  WriteText(dir_ / "truncated.ply", bytes.substr(0, bytes.size() - 7));
  WriteText(dir_ / "ascii.ply", "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  WriteText(
      dir_ / "normals.ply",
      "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float nx\nend_header\n");
  WriteText(dir_ / "noheader.ply", "ply\nformat binary_little_endian 1.0\n");
  WriteText(dir_ / "text.ply", "hello\n");
  WriteText(dir_ / "bare.ply",  // a property line with nothing after the keyword
            "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty\nend_header\n");
  for (const char* name : {"truncated.ply", "ascii.ply", "normals.ply", "noheader.ply", "text.ply",
                           "bare.ply", "missing.ply"}) {
    try {
      ReadPly(dir_ / name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST_F(PlyTest, MismatchedArraysAreAProgrammerError) {
  ViewCloud cloud = Sample();
  cloud.view.pop_back();
  EXPECT_THROW(WritePly(dir_ / "bad.ply", cloud), std::logic_error);
  EXPECT_FALSE(fs::exists(dir_ / "bad.ply"));
}

TEST_F(PlyTest, UnwritableFolderIsAnInputError) {
  EXPECT_THROW(WritePly(dir_ / "no" / "such" / "cloud.ply", Sample()), InputError);
}

}  // namespace
}  // namespace rgbdcal
