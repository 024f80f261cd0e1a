#include "rgbdcal/util/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

TEST(InputError, NamesFileAndReason) {
  const InputError error("data/cam_0_1.bag", "truncated chunk at offset 4096");
  EXPECT_EQ(std::string(error.what()), "data/cam_0_1.bag: truncated chunk at offset 4096");
  EXPECT_EQ(error.file(), "data/cam_0_1.bag");
  EXPECT_EQ(error.reason(), "truncated chunk at offset 4096");
}

TEST(InputError, WithFileFillsOnlyAMissingFile) {
  const InputError bare("quaternion has zero norm");
  EXPECT_EQ(std::string(bare.what()), "quaternion has zero norm");
  EXPECT_EQ(std::string(bare.WithFile("pose.txt").what()), "pose.txt: quaternion has zero norm");
  const InputError named("a.txt", "bad");
  EXPECT_EQ(named.WithFile("b.txt").file(), "a.txt");
}

TEST(ThrowCheck, PassesSilentlyAndThrowsLogicErrorWithMessage) {
  EXPECT_NO_THROW(THROW_CHECK(1 + 1 == 2) << "never built");
  try {
    const int n = 3;
    THROW_CHECK(n < 2) << "n was " << n;
    FAIL() << "THROW_CHECK did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("n < 2"));
    EXPECT_THAT(e.what(), HasSubstr("n was 3"));
    EXPECT_THAT(e.what(), HasSubstr("error_test.cc"));
  }
}

}  // namespace
}  // namespace rgbdcal
