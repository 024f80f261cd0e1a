// libFuzzer target: intrinsics JSON (io/image_folder.h: an image folder's intrinsics.json and
// `detect --intrinsics`) on arbitrary text. Every input must either give valid intrinsics that
// project and deproject without trouble, or be rejected with InputError.
#include "fuzz_util.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/util/error.h"

namespace {

void Exercise(const rgbdcal::Intrinsics& intrinsics) {
  FUZZ_CHECK(intrinsics.IsValid());
  for (const Eigen::Vector2d& pixel :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(intrinsics.cx, intrinsics.cy),
        Eigen::Vector2d(intrinsics.width - 1, intrinsics.height - 1)}) {
    const Eigen::Vector3d point = intrinsics.Deproject(pixel, 1.0);
    intrinsics.Project(point);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  const std::string_view text = fuzz::AsText(data, size);
  try {
    const ImageFolderMetadata metadata = ParseIntrinsicsJson(text, "intrinsics.json");
    Exercise(metadata.geometry.depth_intrinsics);
    Exercise(metadata.geometry.color_intrinsics);
    FUZZ_CHECK(metadata.depth_units_m > 0);
    FUZZ_CHECK(metadata.geometry.color_from_depth.translation.allFinite());
  } catch (const InputError&) {
  }
  try {
    Exercise(ParseColorIntrinsicsJson(text, "color.json"));
  } catch (const InputError&) {
  }
  return 0;
}
