# libFuzzer targets (RGBDCAL_FUZZ=ON, clang). One per parser of user input; `make fuzz` runs each.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RGBDCAL_FUZZ=ON needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()
