// libFuzzer target: rig files (target/rig_io.h) on arbitrary text. Every input must either give a
// rig that passes RigSpec::Check and survives RigToYaml -> ParseRigYaml unchanged, or be rejected
// with InputError.
#include "fuzz_util.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal;
  RigSpec rig;
  try {
    rig = ParseRigYaml(fuzz::AsText(data, size), "fuzz.yaml");
  } catch (const InputError&) {
    return 0;
  }
  rig.Check();  // must not throw: the parser checked
  const RigSpec again = ParseRigYaml(RigToYaml(rig), "written.yaml");
  FUZZ_CHECK(again.boards.size() == rig.boards.size());
  for (size_t i = 0; i < rig.boards.size(); ++i) {
    const BoardSpec& a = rig.boards[i];
    const BoardSpec& b = again.boards[i];
    FUZZ_CHECK(a.name == b.name && a.dictionary == b.dictionary);
    FUZZ_CHECK(a.squares_x == b.squares_x && a.squares_y == b.squares_y);
    FUZZ_CHECK(a.square_length == b.square_length && a.marker_length == b.marker_length);
    FUZZ_CHECK(a.first_marker_id == b.first_marker_id && a.margin == b.margin);
    FUZZ_CHECK(a.rig_from_board.translation == b.rig_from_board.translation);
  }
  FUZZ_CHECK(again.views == rig.views);
  return 0;
}
