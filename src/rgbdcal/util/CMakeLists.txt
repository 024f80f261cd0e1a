configure_file(version.h.in ${PROJECT_BINARY_DIR}/src/rgbdcal/util/version.h @ONLY)

rgbdcal_add_library(util
  SOURCES
    atomic_file.cc
    error.cc
    parallel.cc
    progress.cc
  DEPS
    TBB::tbb
    Threads::Threads
)

rgbdcal_add_test(util atomic_file_test SOURCES atomic_file_test.cc DEPS rgbdcal::util)
rgbdcal_add_test(util error_test SOURCES error_test.cc DEPS rgbdcal::util)
rgbdcal_add_test(util parallel_test SOURCES parallel_test.cc DEPS rgbdcal::util rgbdcal_opencv_core)
rgbdcal_add_test(util progress_test SOURCES progress_test.cc DEPS rgbdcal::util)
