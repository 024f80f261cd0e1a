# libFuzzer targets (RGBDCAL_FUZZ=ON, clang). One per parser of user input; `make fuzz` runs each
# (scripts/run-fuzzers.sh), seeded by rgbdcal_fuzz_seeds.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RGBDCAL_FUZZ=ON needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()

rgbdcal_add_fuzzer(bag_reader_fuzz SOURCES bag_reader_fuzz.cc DEPS rgbdcal::io)

add_executable(rgbdcal_fuzz_seeds make_seeds.cc)
target_link_libraries(rgbdcal_fuzz_seeds PRIVATE rgbdcal_io_test_util rgbdcal_build_flags)

# Everything `make fuzz` needs, and nothing else.
add_custom_target(rgbdcal_fuzzers DEPENDS bag_reader_fuzz rgbdcal_fuzz_seeds)
