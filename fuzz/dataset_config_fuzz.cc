// libFuzzer target: a dataset's rgbdcal.yaml (io/dataset.h) on arbitrary text. Every input must
// either give a configuration with a checked rig, or be rejected with InputError. A `rig: FILE`
// is looked up beside a folder that does not exist.
#include <cmath>

#include "fuzz_util.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  DatasetConfig config;
  try {
    config = ParseDatasetConfig(fuzz::AsText(data, size),
                                fuzz::ScratchDir() / "no-such-dataset" / "rgbdcal.yaml");
  } catch (const InputError&) {
    return 0;
  }
  config.rig.Check();
  if (config.tcp_from_cam) {
    FUZZ_CHECK(config.tcp_from_cam->translation.allFinite());
    FUZZ_CHECK(std::abs(config.tcp_from_cam->rotation.norm() - 1) < 1e-9);
  }
  if (config.color_intrinsics) FUZZ_CHECK(config.color_intrinsics->IsValid());
  return 0;
}
