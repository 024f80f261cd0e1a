# All benchmarks in one Google Benchmark binary: build/bin/rgbdcal_bench (--benchmark_filter selects).
add_executable(rgbdcal_bench
  geometry_bench.cc
)
target_link_libraries(rgbdcal_bench PRIVATE rgbdcal::geometry rgbdcal::sensor benchmark::benchmark_main
                      rgbdcal_build_flags)
