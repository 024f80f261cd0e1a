// Writing output files so that a reader never sees a half-written one.
//
// Every output of the tool is first written to a temporary file in the destination's folder and
// renamed over the destination only once it is complete (rename is atomic on POSIX within one file
// system). A failure at any point leaves the destination as it was and removes the temporary file.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>
#include <vector>

namespace rgbdcal {

// Writes `contents` to `path` atomically. Throws InputError naming `path` if the folder is missing
// or not writable, or the write fails (e.g. disk full).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

// For writers that want a path of their own (OpenCV's imwrite, a PLY writer, rosbag): calls
// `write(temp_path)`, which must create `temp_path`, then renames it to `path`. If `write` throws,
// the temporary file is removed and the exception propagates. The temporary keeps `path`'s
// extension, since some writers choose the format by it.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temp_path)>& write);

// For outputs written over many calls (a .bag recording): a temporary path next to `path` that
// Commit() renames to `path`. Destroyed uncommitted, it removes the temporary file. Throws
// InputError naming `path` if it is empty, a folder, a device, pipe or socket, or its folder does
// not exist. A symbolic link at `path` is followed: the file it points to is written.
class AtomicOutputPath {
 public:
  explicit AtomicOutputPath(std::filesystem::path path);
  ~AtomicOutputPath();
  AtomicOutputPath(const AtomicOutputPath&) = delete;
  AtomicOutputPath& operator=(const AtomicOutputPath&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // Where to write; keeps `path`'s extension, since some writers choose the format by it.
  const std::filesystem::path& temp_path() const { return temp_path_; }
  // Renames the temporary file to path(). Throws InputError if it is missing or cannot be moved.
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path destination_;  // path_, or the file its symbolic link points to
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// The checks AtomicOutputPath makes of `path` (see there), for a command to run before its long
// work so that an output it cannot write fails first, not last.
void CheckOutputFile(const std::filesystem::path& path);

// Removes an earlier run's output file at `path` that this run replaces by none (so it cannot pass
// for this run's); nothing if there is none. Throws InputError naming `path` if it cannot be
// removed.
void RemoveEarlierOutput(const std::filesystem::path& path);

// Creates `dir` (and parents) if needed and checks that files can be created in it. Throws
// InputError naming `dir` otherwise. Call before long work so that an unwritable output fails
// first, not last.
void EnsureWritableDirectory(const std::filesystem::path& dir);

// A command's output folder for the length of the command: EnsureWritableDirectory(dir), and, if
// the command fails before Keep() (the destructor runs during the exception), the folders it
// created are removed again while they are empty, so a failed run leaves no trace. Folders that
// existed before, and anything written into them, are never touched.
class OutputDirectory {
 public:
  explicit OutputDirectory(const std::filesystem::path& dir);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  void Keep() { keep_ = true; }

 private:
  std::vector<std::filesystem::path> created_;  // the outermost first
  bool keep_ = false;
};

}  // namespace rgbdcal
