// Error types shared by every module (docs: DESIGN.md, "Errors").
//
// Three tiers:
//  - bad user data (a file that is corrupt, missing, of the wrong format, or holds impossible
//  values)
//    -> throw InputError, which names the file and says what is wrong;
//  - expected algorithmic failure (board not seen, too few poses) -> success=false in a Summary;
//  - programmer error (violated precondition) -> std::logic_error (THROW_CHECK below).
// The library never aborts.
#pragma once

#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

namespace rgbdcal {

// Bad user input. what() reads "<file>: <reason>" (or just "<reason>" when no file is involved).
class InputError : public std::runtime_error {
 public:
  InputError(std::filesystem::path file, std::string reason);
  explicit InputError(std::string reason);

  const std::filesystem::path& file() const { return file_; }
  const std::string& reason() const { return reason_; }

  // A copy whose file is `file` when this error names none (for errors raised below the I/O layer).
  InputError WithFile(const std::filesystem::path& file) const;

 private:
  std::filesystem::path file_;
  std::string reason_;
};

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* condition, const char* file, int line,
                                    const std::string& message);
}  // namespace internal

}  // namespace rgbdcal

// Contract check for programmer errors: throws std::logic_error naming the condition and the
// location. Use as THROW_CHECK(x > 0) << "x was " << x;  the message is optional.
#define THROW_CHECK(condition) \
  if (condition) {             \
  } else                       \
    ::rgbdcal::internal::CheckMessage(#condition, __FILE__, __LINE__)

namespace rgbdcal::internal {
// Collects the streamed message and throws when it goes out of scope at the end of the statement.
class CheckMessage {
 public:
  CheckMessage(const char* condition, const char* file, int line)
      : condition_(condition), file_(file), line_(line) {}
  CheckMessage(const CheckMessage&) = delete;
  CheckMessage& operator=(const CheckMessage&) = delete;
  [[noreturn]] ~CheckMessage() noexcept(false) {
    ThrowCheckFailure(condition_, file_, line_, stream_.str());
  }
  template <typename T>
  CheckMessage& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  const char* condition_;
  const char* file_;
  int line_;
  std::ostringstream stream_;
};
}  // namespace rgbdcal::internal
