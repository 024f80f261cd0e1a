#include "rgbdcal/eval/published.h"

namespace rgbdcal {

const std::vector<PublishedResult>& PaperPublishedResults() {
  // Esper et al. 2022, Tables 1-3 as printed. Table 1 is one set (about 1188 points); its TCP row
  // was measured on the cuboid recording.
  static const std::vector<PublishedResult> kRows = {
      {1, "Table 1 (one set)", "cuboid", "cuboid", "charuco cuboid", "off", 1, 7.5812, 5.7475e-2,
       6.8093, 1188},
      {1, "Table 1 (one set)", "double-sided", "double-sided", "double-sided angled", "off", 1,
       10.12, 0.1156, 10.75, 1188},
      {1, "Table 1 (one set)", "cuboid", "tcp", "robotic arm (TCP)", "off", 1, 3.9888, 1.5886e-2,
       3.7121, 1188},
      {2, "Table 2 (20 sets, unfiltered)", "cuboid", "cuboid", "charuco cuboid", "off", 20, 1.10809,
       8.6994e-3, 2.6417, 23117},
      {2, "Table 2 (20 sets, unfiltered)", "cuboid", "tcp", "robotic arm (TCP)", "off", 20, 0.8734,
       4.8808e-3, 1.9651, 23117},
      {3, "Table 3 (20 sets, filtered)", "cuboid", "cuboid", "charuco cuboid", "on", 20, 1.2708,
       1.0987e-2, 2.9837, 23603},
      {3, "Table 3 (20 sets, filtered)", "cuboid", "tcp", "robotic arm (TCP)", "on", 20, 0.6983,
       3.1597e-3, 1.7432, 23603},
  };
  return kRows;
}

}  // namespace rgbdcal
