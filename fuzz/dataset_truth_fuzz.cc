// libFuzzer target: a simulated dataset's truth.json (io/dataset.h) on arbitrary text. Every input
// must either parse to finite poses and points, or be rejected with InputError.
#include "fuzz_util.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  DatasetTruth truth;
  try {
    truth = ParseDatasetTruth(fuzz::AsText(data, size), "truth.json");
  } catch (const InputError&) {
    return 0;
  }
  FUZZ_CHECK(truth.tcp_from_cam.translation.allFinite());
  for (const auto& [view, pose] : truth.base_from_cam) {
    FUZZ_CHECK(view.first >= 0 && view.second >= 0 && pose.translation.allFinite());
  }
  for (const auto& [board, corners] : truth.corners_in_base) {
    for (const auto& [label, point] : corners) FUZZ_CHECK(label >= 0 && point.allFinite());
  }
  return 0;
}
