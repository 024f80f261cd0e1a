// libFuzzer target: image-folder views (io/image_folder.h). An input is a folder: files separated
// by kSeparator, each a name line then its bytes (names are reduced to [a-z0-9_.], so they stay
// inside the scratch folder). Every folder must either open and read every frame, or be rejected
// with InputError.
#include <algorithm>
#include <string>

#include "fuzz_util.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/util/error.h"

namespace {

constexpr std::string_view kSeparator = "\n--rgbdcal-file--\n";

std::string SafeName(std::string_view name) {
  std::string safe;
  for (const char c : name.substr(0, 64)) {
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.') safe += c;
  }
  if (safe.empty() || safe == "." || safe == "..") safe = "x";
  return safe;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  namespace fs = std::filesystem;
  const fs::path dir = fuzz::ScratchDir() / "view";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  std::string_view rest = fuzz::AsText(data, size);
  int files = 0;
  while (!rest.empty() && files < 16) {
    const size_t end = std::min(rest.find(kSeparator), rest.size());
    const std::string_view file = rest.substr(0, end);
    rest = end < rest.size() ? rest.substr(end + kSeparator.size()) : std::string_view();
    const size_t newline = std::min(file.find('\n'), file.size());
    const std::string_view contents =
        newline < file.size() ? file.substr(newline + 1) : std::string_view();
    fuzz::WriteBytes(dir / SafeName(file.substr(0, newline)), contents);
    ++files;
  }
  try {
    const ImageFolderSource source(dir);
    FUZZ_CHECK(source.NumFrames() > 0);
    for (size_t k = 0; k < source.NumFrames(); ++k) {
      try {
        const RgbdFrame frame = source.ReadFrame(k);
        FUZZ_CHECK(frame.depth.data.cols == source.geometry().depth_intrinsics.width);
        FUZZ_CHECK(frame.color.data.rows == source.geometry().color_intrinsics.height);
      } catch (const InputError&) {
        // A bad frame; the others may still be readable.
      }
    }
  } catch (const InputError&) {
  }
  return 0;
}
