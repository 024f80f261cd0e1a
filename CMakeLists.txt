cmake_minimum_required(VERSION 3.25)
project(rgbdcal VERSION 0.1.0 LANGUAGES CXX)

option(RGBDCAL_BUILD_TESTS "Build the GoogleTest unit and end-to-end tests" ON)
option(RGBDCAL_BUILD_BENCHMARKS "Build the Google Benchmark binary rgbdcal_bench" ON)
option(RGBDCAL_FUZZ "Build libFuzzer targets (needs clang and libclang-rt-14-dev)" OFF)
option(RGBDCAL_WERROR "Treat compiler warnings as errors" OFF)
option(RGBDCAL_CCACHE "Compile through ccache when it is installed" ON)
set(RGBDCAL_SANITIZE "" CACHE STRING
    "Comma-separated sanitizers to build with, e.g. 'address,undefined' or 'thread'")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)

# ccache with the source tree as base directory, so that build trees with the same flags share
# their objects (a Release tree and a -Werror Release tree compile the same commands).
find_program(RGBDCAL_CCACHE_PROGRAM ccache)
if(RGBDCAL_CCACHE AND RGBDCAL_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
      CCACHE_NOHASHDIR=1 ${RGBDCAL_CCACHE_PROGRAM})
endif()

include(RgbdcalDependencies)
include(RgbdcalHelpers)

if(RGBDCAL_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/rgbdcal)
add_subdirectory(apps/rgbdcal)
if(RGBDCAL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(RGBDCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
if(RGBDCAL_BUILD_TESTS)
  add_subdirectory(tests)
  # The executables of the tests labelled "unit" and nothing else (`make sanitize` runs only those).
  get_property(rgbdcal_unit_test_targets GLOBAL PROPERTY RGBDCAL_TESTS_LABELLED_unit)
  add_custom_target(rgbdcal_unit_tests DEPENDS ${rgbdcal_unit_test_targets})
endif()
