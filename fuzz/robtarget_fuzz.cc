// libFuzzer target: the ABB robtarget parser on arbitrary text. Every input must either parse to a
// finite pose with a unit quaternion that FormatRobTarget prints and the parser reads back, or be
// rejected with InputError; anything else is a finding.
#include <cmath>
#include <cstdio>

#include "fuzz_util.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  Rigid3d pose;
  try {
    pose = ParseRobTarget(fuzz::AsText(data, size), "fuzz.txt");
  } catch (const InputError&) {
    return 0;
  }
  FUZZ_CHECK(pose.translation.allFinite());
  FUZZ_CHECK(std::abs(pose.rotation.norm() - 1) < 1e-9);
  // What we print we must read back (to the printed precision: 1e-4 mm, 1e-9 per component).
  const Rigid3d again = ParseRobTarget(FormatRobTarget(pose), "formatted.txt");
  const double scale = std::max(1.0, pose.translation.lpNorm<Eigen::Infinity>());
  FUZZ_CHECK((again.translation - pose.translation).lpNorm<Eigen::Infinity>() <= 1e-7 * scale);
  FUZZ_CHECK(std::abs(again.rotation.dot(pose.rotation)) > 1 - 1e-8);
  return 0;
}
