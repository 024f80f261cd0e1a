rgbdcal_add_library(eval
  SOURCES
    error_stats.cc
    published.cc
    references.cc
  DEPS
    rgbdcal::target
    rgbdcal::geometry
)

rgbdcal_add_test(eval error_stats_test SOURCES error_stats_test.cc DEPS rgbdcal::eval)
rgbdcal_add_test(eval references_test SOURCES references_test.cc DEPS rgbdcal::eval)
