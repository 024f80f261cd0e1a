# Every third-party dependency, from Debian 12 packages (scripts/install-deps.sh). Nothing is downloaded.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(RosbagStorage REQUIRED)  # cmake/FindRosbagStorage.cmake
find_package(nlohmann_json 3.11 REQUIRED)

if(RGBDCAL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(RGBDCAL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# OpenCV's config exports plain library names; wrap them in one imported target per use.
add_library(rgbdcal_opencv_core INTERFACE)
target_include_directories(rgbdcal_opencv_core SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rgbdcal_opencv_core INTERFACE opencv_core opencv_imgproc opencv_imgcodecs)
