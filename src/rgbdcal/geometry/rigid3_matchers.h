// GoogleTest matchers for transforms (for tests only): q and -q are equal.
#pragma once

#include <gmock/gmock.h>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

// Matches a Rigid3d within `max_rotation_rad` and `max_translation_m` of `expected`.
MATCHER_P3(Rigid3dNear, expected, max_rotation_rad, max_translation_m,
           "is within " + ::testing::PrintToString(max_rotation_rad) + " rad and " +
               ::testing::PrintToString(max_translation_m) + " m of " + expected.ToString()) {
  const double rotation = RotationDistanceRad(arg, expected);
  const double translation = TranslationDistance(arg, expected);
  *result_listener << arg.ToString() << " is off by " << rotation << " rad and " << translation
                   << " m";
  return rotation <= max_rotation_rad && translation <= max_translation_m;
}

}  // namespace rgbdcal
