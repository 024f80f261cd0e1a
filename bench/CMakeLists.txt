# All benchmarks in one Google Benchmark binary: build/bin/rgbdcal_bench (--benchmark_filter selects).
add_executable(rgbdcal_bench
  bag_bench.cc
  calib_bench.cc
  depth_bench.cc
  geometry_bench.cc
  sim_bench.cc
  target_bench.cc
)
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::geometry rgbdcal::sensor benchmark::benchmark_main
                      rgbdcal_build_flags)
# The bare-decompression baseline of the bag reader uses liblz4's frame API directly.
find_path(LZ4_INCLUDE_DIR lz4frame.h REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)
target_include_directories(rgbdcal_bench SYSTEM PRIVATE ${LZ4_INCLUDE_DIR})
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::io ${LZ4_LIBRARY})
# depth_bench.cc: the depth/ kernels and their OpenCV contrib / Open3D peers.
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::depth rgbdcal_opencv_contrib_bench
                      rgbdcal_open3d_bench)
# target_bench.cc: ChArUco detection and OpenCV's bare detect + interpolate (via target's adapter).
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::target rgbdcal_target_test_util)
# calib_bench.cc: the bundle method on one simulated set.
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::calib)
# sim_bench.cc: the simulator's cell and ray casting.
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::sim)
