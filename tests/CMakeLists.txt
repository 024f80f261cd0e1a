# End-to-end tests: the real CLI on small inputs (unit tests live beside the code).
add_library(rgbdcal_cli_runner STATIC e2e/cli_runner.cc)
target_include_directories(rgbdcal_cli_runner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rgbdcal_cli_runner PRIVATE rgbdcal_build_flags)

rgbdcal_add_test(e2e cli_test SOURCES e2e/cli_test.cc DEPS rgbdcal_cli_runner rgbdcal::util
                 LABELS e2e)
rgbdcal_add_test(e2e inspect_export_test SOURCES e2e/inspect_export_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal_io_test_util LABELS e2e)
rgbdcal_add_test(e2e detect_test SOURCES e2e/detect_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal_io_test_util rgbdcal_target_test_util LABELS e2e)
rgbdcal_add_test(e2e export_align_test SOURCES e2e/export_align_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal::sim LABELS e2e)
rgbdcal_add_test(e2e handeye_test SOURCES e2e/handeye_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal::io LABELS e2e)
rgbdcal_add_test(e2e demo_test SOURCES e2e/demo_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal::io LABELS e2e)
rgbdcal_add_test(e2e fixed_cameras_test SOURCES e2e/fixed_cameras_test.cc
                 DEPS rgbdcal_cli_runner LABELS e2e)
rgbdcal_add_test(e2e bad_input_test SOURCES e2e/bad_input_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal_io_test_util LABELS e2e)
# The HTML report in headless Chromium (Debian's chromium) and the exports through Open3D's and
# OpenCV's readers; label "browser" (make browser-test).
if(NOT TARGET Open3D::Open3D)
  find_package(Open3D REQUIRED)  # its version file accepts only exact versions (0.16.1)
endif()
rgbdcal_add_test(e2e report_test SOURCES e2e/report_test.cc
                 DEPS rgbdcal_cli_runner rgbdcal::io rgbdcal::geometry rgbdcal_opencv_core
                      Open3D::Open3D Eigen3::Eigen
                 LABELS browser)
