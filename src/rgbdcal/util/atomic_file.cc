#include "rgbdcal/util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>
#include <utility>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
namespace {

// A name next to `path` that no other writer in this or another process uses.
fs::path TemporaryPathFor(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  const std::string tag =
      ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  fs::path temp = path;
  temp.replace_filename("." + path.stem().string() + tag + path.extension().string());
  return temp;
}

std::string ErrnoText(int error) { return std::strerror(error); }

// Where the file will be: `path`, or the file a symbolic link there points to (the link stays).
// What exists there must be a regular file: renaming over a device, a pipe or a socket would
// replace it (as root, /dev/null itself), and over a folder fails later with a vaguer message.
fs::path CheckDestination(const fs::path& path) {
  if (path.empty()) throw InputError("cannot write: the output path is empty");
  std::error_code ec;
  fs::path destination = path;
  if (fs::is_symlink(path, ec)) {
    destination = fs::weakly_canonical(path, ec);
    if (ec) throw InputError(path, "cannot write: cannot follow the link: " + ec.message());
  }
  const fs::file_status status = fs::status(destination, ec);
  if (fs::is_directory(status)) throw InputError(path, "cannot write: it is a folder");
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    throw InputError(path,
                     "cannot write: it exists and is not a regular file (a device, pipe "
                     "or socket)");
  }
  const fs::path parent = destination.has_parent_path() ? destination.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw InputError(path, "cannot write: folder " + parent.string() + " does not exist");
  }
  return destination;
}

void RenameInto(const fs::path& temp, const fs::path& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw InputError(path, "cannot write: " + ec.message());
  }
}

}  // namespace

void WriteFileAtomically(const fs::path& path, std::string_view contents) {
  WriteFileAtomically(path, [&](const fs::path& temp) {
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError(path, "cannot write: " + ErrnoText(errno));
    size_t written = 0;
    while (written < contents.size()) {
      const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int error = n < 0 ? errno : ENOSPC;  // a write of nothing: no room left
        ::close(fd);
        throw InputError(path, "cannot write: " + ErrnoText(error));
      }
      written += static_cast<size_t>(n);
    }
    if (::close(fd) != 0) throw InputError(path, "cannot write: " + ErrnoText(errno));
  });
}

void CheckOutputFile(const fs::path& path) { CheckDestination(path); }

AtomicOutputPath::AtomicOutputPath(fs::path path)
    : path_(std::move(path)), destination_(CheckDestination(path_)) {
  temp_path_ = TemporaryPathFor(destination_);
}

AtomicOutputPath::~AtomicOutputPath() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(temp_path_, ec);
}

void AtomicOutputPath::Commit() {
  std::error_code ec;
  if (!fs::is_regular_file(temp_path_, ec)) {
    throw InputError(path_, "cannot write: the writer produced no file");
  }
  RenameInto(temp_path_, destination_);
  committed_ = true;
}

void WriteFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path& temp_path)>& write) {
  AtomicOutputPath output(path);
  write(output.temp_path());
  output.Commit();
}

void EnsureWritableDirectory(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw InputError(dir, "cannot write: exists and is not a folder");
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create folder: " + ec.message());
  const fs::path probe = TemporaryPathFor(dir / "write-probe");
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(dir, "cannot write into folder: " + ErrnoText(errno));
  ::close(fd);
  fs::remove(probe, ec);
}

void RemoveEarlierOutput(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
  if (ec) throw InputError(path, "an earlier run's output cannot be removed: " + ec.message());
}

OutputDirectory::OutputDirectory(const fs::path& dir) {
  std::error_code ec;
  // The folders that do not exist yet, from the outermost missing one down to `dir`.
  for (fs::path p = fs::absolute(dir, ec).lexically_normal(); !p.empty() && !fs::exists(p, ec);
       p = p.parent_path()) {
    created_.insert(created_.begin(), p);
    if (p == p.parent_path()) break;
  }
  EnsureWritableDirectory(dir);
}

OutputDirectory::~OutputDirectory() {
  if (keep_) return;
  std::error_code ec;
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
    if (!fs::is_empty(*it, ec) || ec || !fs::remove(*it, ec)) break;
  }
}

}  // namespace rgbdcal
