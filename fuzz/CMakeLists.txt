# libFuzzer targets (RGBDCAL_FUZZ=ON, clang). One per parser of user input; `make fuzz` runs each
# (scripts/run-fuzzers.sh), seeded by rgbdcal_fuzz_seeds. They build beside the tests in the same
# tree (CI's clang AddressSanitizer + UndefinedBehaviorSanitizer build) or on their own.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RGBDCAL_FUZZ=ON needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()
# Coverage instrumentation (-fsanitize=fuzzer-no-link) guides the fuzzers; a sanitizer runtime
# supplies its callbacks outside the fuzzers, which link libFuzzer itself. A fuzz-only tree
# (RGBDCAL_BUILD_TESTS=OFF, `make fuzz`) instruments everything (cmake/RgbdcalHelpers.cmake). In a
# tree with the tests (CI's clang sanitizer tree) only the parsers' own sources are instrumented:
# on everything, the instrumentation slows the tests' pixel loops several times over. (Not the lens
# model, sensor/intrinsics.cc, though the intrinsics fuzzer calls it: every rendered or deprojected
# pixel goes through it.)
if(NOT RGBDCAL_SANITIZE)
  message(FATAL_ERROR "RGBDCAL_FUZZ=ON needs a sanitizer, e.g. -DRGBDCAL_SANITIZE=address,undefined")
endif()
if(RGBDCAL_BUILD_TESTS)
  set(parser_sources io/bag_container.cc io/dataset.cc io/image_folder.cc io/k4a_recording.cc
      io/mcap.cc
      io/realsense_bag.cc io/rgbd_source.cc io/robtarget.cc io/ros2_cdr.cc io/ros_compressed_image.cc
      io/rosbag2.cc target/rig.cc target/rig_io.cc calib/hand_eye.cc
      pipeline/hand_eye_dataset.cc)
  foreach(source ${parser_sources})
    set(path ${PROJECT_SOURCE_DIR}/src/rgbdcal/${source})
    get_filename_component(dir ${path} DIRECTORY)
    set_source_files_properties(${path} DIRECTORY ${dir} PROPERTIES COMPILE_OPTIONS
                                -fsanitize=fuzzer-no-link)
  endforeach()
endif()

rgbdcal_add_fuzzer(bag_reader_fuzz SOURCES bag_reader_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(ros2_recording_fuzz SOURCES ros2_recording_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(mcap_storage_fuzz SOURCES mcap_storage_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(compressed_image_fuzz SOURCES compressed_image_fuzz.cc
                   DEPS rgbdcal::io RosbagStorage::RosbagStorage rgbdcal_opencv_core)
rgbdcal_add_fuzzer(robtarget_fuzz SOURCES robtarget_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(rig_yaml_fuzz SOURCES rig_yaml_fuzz.cc DEPS rgbdcal::target)
rgbdcal_add_fuzzer(dataset_config_fuzz SOURCES dataset_config_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(dataset_truth_fuzz SOURCES dataset_truth_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(hand_eye_pairs_fuzz SOURCES hand_eye_pairs_fuzz.cc DEPS rgbdcal::pipeline)
rgbdcal_add_fuzzer(intrinsics_json_fuzz SOURCES intrinsics_json_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(image_folder_fuzz SOURCES image_folder_fuzz.cc DEPS rgbdcal::io)
rgbdcal_add_fuzzer(k4a_recording_fuzz SOURCES k4a_recording_fuzz.cc DEPS rgbdcal::io)
set(RGBDCAL_FUZZ_TARGETS bag_reader_fuzz ros2_recording_fuzz mcap_storage_fuzz compressed_image_fuzz
    robtarget_fuzz rig_yaml_fuzz dataset_config_fuzz dataset_truth_fuzz hand_eye_pairs_fuzz intrinsics_json_fuzz
    image_folder_fuzz k4a_recording_fuzz)

add_executable(rgbdcal_fuzz_seeds make_seeds.cc)
target_link_libraries(rgbdcal_fuzz_seeds PRIVATE rgbdcal_io_test_util rgbdcal_opencv_core
                      rgbdcal_build_flags)

# Everything `make fuzz` needs, and nothing else.
add_custom_target(rgbdcal_fuzzers DEPENDS ${RGBDCAL_FUZZ_TARGETS} rgbdcal_fuzz_seeds)
