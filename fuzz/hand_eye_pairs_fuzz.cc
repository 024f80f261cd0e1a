// libFuzzer target: hand-eye pairs files (pipeline/hand_eye_dataset.h) on arbitrary text. Every
// input must either be rejected with InputError or give rigid pairs that every closed-form method
// and the pose refinement then take without throwing (failures are reported in the summaries).
#include "fuzz_util.h"
#include "rgbdcal/pipeline/hand_eye_dataset.h"
#include "rgbdcal/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  HandEyeData pairs;
  try {
    pairs = ParseHandEyePairsJson(fuzz::AsText(data, size), "pairs.json");
  } catch (const InputError&) {
    return 0;
  }
  FUZZ_CHECK(pairs.views.size() >= 3);
  for (const HandEyeView& view : pairs.views) {
    FUZZ_CHECK(view.pose.base_from_tcp.translation.allFinite());
    FUZZ_CHECK(view.pose.cam_from_target.translation.allFinite());
  }
  // The calibration is cheap for the few pairs a fuzz input holds; keep it so.
  if (pairs.views.size() <= 12) {
    const HandEyeCalibration calibration = CalibrateHandEye(pairs);
    HandEyeCalibrationToJson(calibration, pairs).dump();
    HandEyeCalibrationToYaml(calibration, pairs);
  }
  return 0;
}
