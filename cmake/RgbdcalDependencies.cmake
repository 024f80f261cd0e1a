# Every third-party dependency, from Debian 12 packages (scripts/install-deps.sh). Nothing is downloaded.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(RosbagStorage REQUIRED)  # cmake/FindRosbagStorage.cmake
find_package(BZip2 REQUIRED)  # bz2 chunks, which io/bag_container decompresses to check them
find_package(nlohmann_json 3.11 REQUIRED)
# ROS 2 recordings (io/mcap, io/rosbag2_sqlite): MCAP's chunk compressions (zstd, LZ4 frames) and
# its CRC-32 (zlib's), and rosbag2's SQLite storage.
find_package(zstd REQUIRED CONFIG)  # zstd::libzstd_shared
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)  # PkgConfig::LZ4 (lz4frame.h)
find_package(ZLIB REQUIRED)
find_package(SQLite3 REQUIRED)  # SQLite::SQLite3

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

# calib/icp.cc, the ICP baselines' adapter (its only library user): Open3D 0.16 (libopen3d-dev),
# whose exported flags lack Eigen's include directory, so Eigen3::Eigen rides along; OpenMP sets
# the number of its threads.
if(NOT TARGET Open3D::Open3D)
  find_package(Open3D REQUIRED)  # its version file accepts only exact versions (0.16.1)
endif()
find_package(OpenMP REQUIRED)
add_library(rgbdcal_open3d INTERFACE)
target_link_libraries(rgbdcal_open3d INTERFACE Open3D::Open3D Eigen3::Eigen OpenMP::OpenMP_CXX)

# Peers of the depth/ benchmarks (bench/depth_bench.cc only): OpenCV contrib's rgbd (registerDepth)
# and ximgproc (dtFilter) modules (libopencv-contrib-dev), and Open3D 0.16 (libopen3d-dev), whose
# exported flags lack Eigen's include directory, so Eigen3::Eigen rides along. OpenMP is linked to
# pin Open3D's parallel loops to one thread. Each is one interface target.
if(RGBDCAL_BUILD_BENCHMARKS)
  find_package(OpenCV 4.6 REQUIRED COMPONENTS rgbd ximgproc)
  add_library(rgbdcal_opencv_contrib_bench INTERFACE)
  target_include_directories(rgbdcal_opencv_contrib_bench SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(rgbdcal_opencv_contrib_bench INTERFACE opencv_rgbd opencv_ximgproc
                        opencv_imgproc opencv_core)
  if(NOT TARGET Open3D::Open3D)
    find_package(Open3D REQUIRED)  # its version file accepts only exact versions (0.16.1)
  endif()
  find_package(OpenMP REQUIRED)
  add_library(rgbdcal_open3d_bench INTERFACE)
  target_link_libraries(rgbdcal_open3d_bench INTERFACE Open3D::Open3D Eigen3::Eigen
                        OpenMP::OpenMP_CXX)
endif()

# target/ (ChArUco boards and rigs): OpenCV contrib's aruco module with calib3d (solvePnP), and
# yaml-cpp for rig files. aruco is linked by target/ only (its adapter); see DESIGN.md.
find_package(OpenCV 4.6 REQUIRED COMPONENTS aruco calib3d)
find_package(yaml-cpp REQUIRED)
add_library(rgbdcal_opencv_aruco INTERFACE)
target_include_directories(rgbdcal_opencv_aruco SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rgbdcal_opencv_aruco INTERFACE opencv_aruco opencv_calib3d opencv_imgproc
                      opencv_core)
add_library(rgbdcal_yaml INTERFACE)
target_link_libraries(rgbdcal_yaml INTERFACE yaml-cpp)

# calib/ (hand-eye calibration): OpenCV calib3d (calibrateHandEye, for comparison with our own
# closed form) and Ceres 2.1 (libceres-dev) for the refinements; each is one interface target.
find_package(Ceres REQUIRED)
add_library(rgbdcal_opencv_calib3d INTERFACE)
target_include_directories(rgbdcal_opencv_calib3d SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rgbdcal_opencv_calib3d INTERFACE opencv_calib3d opencv_core)
add_library(rgbdcal_ceres INTERFACE)
target_link_libraries(rgbdcal_ceres INTERFACE Ceres::ceres)

# pipeline/ (input hashes in results.json): xxHash (libxxhash-dev), which ships no CMake config.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
add_library(rgbdcal_xxhash INTERFACE)
target_include_directories(rgbdcal_xxhash SYSTEM INTERFACE ${XXHASH_INCLUDE_DIR})
target_link_libraries(rgbdcal_xxhash INTERFACE ${XXHASH_LIBRARY})
