#include "rgbdcal/util/error.h"

#include <utility>

namespace rgbdcal {
namespace {

std::string Describe(const std::filesystem::path& file, const std::string& reason) {
  if (file.empty()) return reason;
  return file.string() + ": " + reason;
}

}  // namespace

InputError::InputError(std::filesystem::path file, std::string reason)
    : std::runtime_error(Describe(file, reason)),
      file_(std::move(file)),
      reason_(std::move(reason)) {}

InputError::InputError(std::string reason)
    : InputError(std::filesystem::path(), std::move(reason)) {}

InputError InputError::WithFile(const std::filesystem::path& file) const {
  if (!file_.empty()) return *this;
  return InputError(file, reason_);
}

namespace internal {

void ThrowCheckFailure(const char* condition, const char* file, int line,
                       const std::string& message) {
  std::string what = std::string("Check failed: ") + condition + " at " +
                     std::filesystem::path(file).filename().string() + ":" + std::to_string(line);
  if (!message.empty()) what += ": " + message;
  throw std::logic_error(what);
}

}  // namespace internal
}  // namespace rgbdcal
