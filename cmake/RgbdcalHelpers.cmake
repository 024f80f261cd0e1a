# One helper per target kind. Every target gets the same warnings and sanitizer flags.

add_library(rgbdcal_build_flags INTERFACE)
target_compile_options(rgbdcal_build_flags INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(RGBDCAL_WERROR)
  target_compile_options(rgbdcal_build_flags INTERFACE -Werror)
endif()
if(RGBDCAL_SANITIZE)
  target_compile_options(rgbdcal_build_flags INTERFACE -fsanitize=${RGBDCAL_SANITIZE}
                         -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(rgbdcal_build_flags INTERFACE -fsanitize=${RGBDCAL_SANITIZE})
  # Eigen switches to its own aligned allocator under AddressSanitizer, but the Ceres we link was built
  # without it: inline Eigen code from both sides then frees what the other allocated. glibc's (and the
  # sanitizer's) malloc is 16-byte aligned on LP64, so keep one allocator everywhere.
  target_compile_definitions(rgbdcal_build_flags INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  # GCC 12's -Wmaybe-uninitialized fires falsely inside libstdc++ (std::regex, std::function) once
  # sanitizer instrumentation changes inlining; real uninitialised reads are what the sanitizers catch.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(rgbdcal_build_flags INTERFACE -Wno-maybe-uninitialized)
    # GCC warns that ThreadSanitizer does not model std::atomic_thread_fence, which TBB's headers
    # use; the fences are TBB's, the warning not actionable here.
    if(RGBDCAL_SANITIZE MATCHES "thread")
      target_compile_options(rgbdcal_build_flags INTERFACE -Wno-tsan)
    endif()
  endif()
endif()

# rgbdcal_add_library(<module> SOURCES ... [DEPS ...]) -> target rgbdcal_<module>, alias rgbdcal::<module>.
function(rgbdcal_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target rgbdcal_${module})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(rgbdcal::${module} ALIAS ${target})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/src)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE rgbdcal_build_flags ${ARG_PRIVATE_DEPS})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Seconds the longest tests took in CI's clang sanitizer tree (the e2e and study tests, which run
# only in Release: there), two cores, -j2. CTest starts the costliest first, so that on a fresh
# build tree (no timing history) a long test does not start last and run alone on one core.
set(RGBDCAL_TEST_COSTS
    pipeline/hand_eye_dataset_test=95 pipeline/evaluate_test=64 calib/hand_eye_refine_test=63
    e2e/demo_test=52 pipeline/hand_eye_study_test=43 target/detect_test=41 e2e/report_test=39
    sim/scenario_test=38 depth/align_test=35 e2e/detect_test=35 depth/filter_chain_test=29
    e2e/bad_input_test=24 sim/dataset_writer_test=22 pipeline/threads_test=21 pipeline/fuse_test=20)

# rgbdcal_add_test(<module> <name> SOURCES ... DEPS ... [LABELS ...]) -> CTest test <module>/<name>,
# labelled "unit" unless LABELS says otherwise; the target rgbdcal_unit_tests builds the unit tests.
function(rgbdcal_add_test module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT RGBDCAL_BUILD_TESTS)
    return()
  endif()
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gmock GTest::gtest_main rgbdcal_build_flags)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME ${module}/${name} COMMAND ${target})
  set(labels unit)
  if(ARG_LABELS)
    set(labels ${ARG_LABELS})
  endif()
  foreach(entry ${RGBDCAL_TEST_COSTS})
    if(entry MATCHES "^${module}/${name}=(.*)$")
      set_tests_properties(${module}/${name} PROPERTIES COST ${CMAKE_MATCH_1})
    endif()
  endforeach()
  set_tests_properties(${module}/${name} PROPERTIES LABELS "${labels}"
                       ENVIRONMENT "RGBDCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};RGBDCAL_BINARY_DIR=${PROJECT_BINARY_DIR}")
  foreach(label ${labels})
    set_property(GLOBAL APPEND PROPERTY RGBDCAL_TESTS_LABELLED_${label} ${target})
  endforeach()
endfunction()

# rgbdcal_add_fuzzer(<name> SOURCES ... DEPS ...) -> libFuzzer binary build/bin/<name>.
function(rgbdcal_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} rgbdcal_build_flags)
endfunction()

if(RGBDCAL_FUZZ AND NOT RGBDCAL_BUILD_TESTS)
  # Coverage instrumentation for everything the fuzzers link; the fuzzer main comes from -fsanitize=fuzzer.
  # In a tree with the tests, only the parsers' sources get it (fuzz/CMakeLists.txt).
  target_compile_options(rgbdcal_build_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
