#include "rgbdcal/util/atomic_file.h"

#include <sys/stat.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rgbdcal_atomic_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string Read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  size_t CountEntries() const {
    return static_cast<size_t>(std::distance(fs::directory_iterator(dir_), {}));
  }

  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesAndReplacesContents) {
  const fs::path path = dir_ / "results.json";
  WriteFileAtomically(path, "first");
  EXPECT_EQ(Read(path), "first");
  WriteFileAtomically(path, std::string(1 << 20, 'x'));
  EXPECT_EQ(Read(path).size(), 1u << 20);
  EXPECT_EQ(CountEntries(), 1u);
}

TEST_F(AtomicFileTest, FailedWriterLeavesOldFileAndNoTemporary) {
  const fs::path path = dir_ / "cloud.ply";
  WriteFileAtomically(path, "old");
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](const fs::path& temp) {
                                     std::ofstream(temp) << "half";
                                     throw std::runtime_error("disk full");
                                   }),
               std::runtime_error);
  EXPECT_EQ(Read(path), "old");
  EXPECT_EQ(CountEntries(), 1u);
}

TEST_F(AtomicFileTest, TemporaryKeepsExtension) {
  fs::path seen;
  WriteFileAtomically(dir_ / "color_0001.png", [&](const fs::path& temp) {
    seen = temp;
    std::ofstream(temp) << "png";
  });
  EXPECT_EQ(seen.extension(), ".png");
  EXPECT_EQ(seen.parent_path(), dir_);
  EXPECT_FALSE(fs::exists(seen));
}

TEST_F(AtomicFileTest, WriterThatCreatesNothingIsAnError) {
  EXPECT_THROW(WriteFileAtomically(dir_ / "x.txt", [](const fs::path&) {}), InputError);
  EXPECT_EQ(CountEntries(), 0u);
}

TEST_F(AtomicFileTest, OutputPathCommitsOrCleansUp) {
  const fs::path path = dir_ / "cam_0_1.bag";
  {
    AtomicOutputPath output(path);
    std::ofstream(output.temp_path()) << "partial";
    EXPECT_FALSE(fs::exists(path));
  }  // abandoned: nothing is left
  EXPECT_EQ(CountEntries(), 0u);
  AtomicOutputPath output(path);
  std::ofstream(output.temp_path()) << "whole";
  output.Commit();
  EXPECT_EQ(Read(path), "whole");
  EXPECT_EQ(CountEntries(), 1u);
}

TEST_F(AtomicFileTest, MissingFolderNamesThePath) {
  const fs::path path = dir_ / "no" / "such" / "out.json";
  try {
    WriteFileAtomically(path, "x");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_THAT(e.reason(), ::testing::HasSubstr("does not exist"));
  }
}

TEST_F(AtomicFileTest, EnsureWritableDirectoryCreatesAndRejects) {
  EnsureWritableDirectory(dir_ / "a" / "b");
  EXPECT_TRUE(fs::is_directory(dir_ / "a" / "b"));
  EXPECT_EQ(static_cast<size_t>(std::distance(fs::directory_iterator(dir_ / "a" / "b"), {})), 0u);
  // A regular file where a folder is expected cannot be written into, even by root.
  WriteFileAtomically(dir_ / "file", "x");
  EXPECT_THROW(EnsureWritableDirectory(dir_ / "file"), InputError);
  EXPECT_THROW(EnsureWritableDirectory(dir_ / "file" / "sub"), InputError);
}

// Only a regular file (or nothing) is replaced: a pipe or a folder at the path is refused and left
// as it was (as root, renaming over a device would replace the device node itself). A symbolic
// link is followed: its target gets the contents and the link stays a link.
TEST_F(AtomicFileTest, OnlyRegularFilesAreReplacedAndLinksAreFollowed) {
  const fs::path pipe = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(pipe.c_str(), 0644), 0);
  const fs::path folder = dir_ / "folder.json";
  fs::create_directory(folder);
  for (const fs::path& path : {pipe, folder}) {
    try {
      WriteFileAtomically(path, "x");
      ADD_FAILURE() << path << " was replaced";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_THAT(e.reason(), ::testing::StartsWith("cannot write: "));
    }
    EXPECT_THROW(CheckOutputFile(path), InputError);
  }
  EXPECT_TRUE(fs::is_fifo(pipe));
  EXPECT_TRUE(fs::is_directory(folder));
  EXPECT_THROW(WriteFileAtomically("", "x"), InputError);

  fs::create_directory(dir_ / "real");
  WriteFileAtomically(dir_ / "real" / "target.txt", "old");
  fs::create_symlink(dir_ / "real" / "target.txt", dir_ / "link.txt");
  WriteFileAtomically(dir_ / "link.txt", "new");
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.txt"));
  std::ifstream in(dir_ / "real" / "target.txt");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "new");
  EXPECT_EQ(static_cast<size_t>(std::distance(fs::directory_iterator(dir_ / "real"), {})), 1u);
}

TEST_F(AtomicFileTest, OutputDirectoryOfAFailedRunLeavesNoTrace) {
  {
    OutputDirectory out(dir_ / "new" / "deeper");
    EXPECT_TRUE(fs::is_directory(dir_ / "new" / "deeper"));
  }  // not kept: both folders it made go
  EXPECT_FALSE(fs::exists(dir_ / "new"));
  {
    OutputDirectory out(dir_ / "kept" / "out");
    out.Keep();
  }
  EXPECT_TRUE(fs::is_directory(dir_ / "kept" / "out"));
  // A folder that existed, or one that got a file, stays.
  { OutputDirectory out(dir_ / "kept" / "out"); }
  EXPECT_TRUE(fs::is_directory(dir_ / "kept" / "out"));
  {
    OutputDirectory out(dir_ / "written" / "out");
    WriteFileAtomically(dir_ / "written" / "out" / "results.json", "{}");
  }
  EXPECT_TRUE(fs::exists(dir_ / "written" / "out" / "results.json"));
}

}  // namespace
}  // namespace rgbdcal
