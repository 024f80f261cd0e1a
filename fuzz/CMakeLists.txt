# libFuzzer targets (RGBDCAL_FUZZ=ON, clang). One per parser of user input; `make fuzz` runs each
# (scripts/run-fuzzers.sh), seeded by rgbdcal_fuzz_seeds. They build beside the tests in the same
# tree (e.g. a clang AddressSanitizer + UndefinedBehaviorSanitizer build) or on their own.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RGBDCAL_FUZZ=ON needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()
# Everything else in the tree (libraries, tests, the seed tool) is compiled with coverage
# instrumentation (-fsanitize=fuzzer-no-link); a sanitizer runtime supplies its callbacks outside
# the fuzzers, which link libFuzzer itself.
if(NOT RGBDCAL_SANITIZE)
  message(FATAL_ERROR "RGBDCAL_FUZZ=ON needs a sanitizer, e.g. -DRGBDCAL_SANITIZE=address,undefined")
endif()

rgbdcal_add_fuzzer(bag_reader_fuzz SOURCES bag_reader_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(robtarget_fuzz SOURCES robtarget_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(rig_yaml_fuzz SOURCES rig_yaml_fuzz.cc DEPS rgbdcal::target)
rgbdcal_add_fuzzer(dataset_config_fuzz SOURCES dataset_config_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(dataset_truth_fuzz SOURCES dataset_truth_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(hand_eye_pairs_fuzz SOURCES hand_eye_pairs_fuzz.cc DEPS rgbdcal::pipeline)
rgbdcal_add_fuzzer(intrinsics_json_fuzz SOURCES intrinsics_json_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(image_folder_fuzz SOURCES image_folder_fuzz.cc DEPS rgbdcal::io)
set(RGBDCAL_FUZZ_TARGETS bag_reader_fuzz robtarget_fuzz rig_yaml_fuzz dataset_config_fuzz
    dataset_truth_fuzz hand_eye_pairs_fuzz intrinsics_json_fuzz image_folder_fuzz)

add_executable(rgbdcal_fuzz_seeds make_seeds.cc)
target_link_libraries(rgbdcal_fuzz_seeds PRIVATE rgbdcal_io_test_util rgbdcal_opencv_core
                      rgbdcal_build_flags)

# Everything `make fuzz` needs, and nothing else.
add_custom_target(rgbdcal_fuzzers DEPENDS ${RGBDCAL_FUZZ_TARGETS} rgbdcal_fuzz_seeds)
