#include "rgbdcal/util/progress.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "rgbdcal/util/parallel.h"

namespace rgbdcal {
namespace {

using ::testing::HasSubstr;

ProgressOptions Options(bool enabled, bool force, std::FILE* stream) {
  ProgressOptions options;
  options.enabled = enabled;
  options.force = force;
  options.stream = stream;
  return options;
}

std::string ReadAll(std::FILE* file) {
  std::rewind(file);
  std::string text;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), file)) > 0) text.append(buffer, n);
  return text;
}

TEST(Progress, FormatLineShowsCountsPercentAndEta) {
  const std::string line = Progress::FormatLine("views", 3, 12, 6.0, 8);
  EXPECT_THAT(line, HasSubstr("views [##......]"));
  EXPECT_THAT(line, HasSubstr("3/12"));
  EXPECT_THAT(line, HasSubstr("25%"));
  // 3 items took 6 s, so the other 9 take 18 s.
  EXPECT_THAT(line, HasSubstr("eta 00:18"));
  EXPECT_THAT(Progress::FormatLine("x", 0, 5, 1.0, 4), HasSubstr("eta --:--"));
  EXPECT_THAT(Progress::FormatLine("x", 5, 5, 4000.0, 4), HasSubstr("elapsed 1:06:40"));
}

TEST(Progress, SilentWhenNotATerminalOrDisabled) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  {
    Progress progress("sets", 4, Options(true, false, file));
    EXPECT_FALSE(progress.drawing());
    progress.Advance(4);
  }
  {
    Progress progress("sets", 4, Options(false, true, file));
    EXPECT_FALSE(progress.drawing());
    progress.Advance(4);
  }
  EXPECT_EQ(ReadAll(file), "");
  std::fclose(file);
}

TEST(Progress, ForcedDrawingEndsWithTheFinalCountFromManyThreads) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  {
    Progress progress("frames", 500, Options(true, true, file));
    ParallelFor(500, [&](size_t) { progress.Advance(); }, {2});
    EXPECT_EQ(progress.done(), 500u);
  }
  const std::string text = ReadAll(file);
  EXPECT_THAT(text, HasSubstr("500/500 100%"));
  EXPECT_EQ(text.back(), '\n');
  std::fclose(file);
}

}  // namespace
}  // namespace rgbdcal
