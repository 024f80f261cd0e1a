rgbdcal_add_library(target
  SOURCES
    annotate.cc
    aruco_adapter.cc
    board.cc
    board_pattern.cc
    board_pose.cc
    board_print.cc
    corner_refine.cc
    detect.cc
    labelled_corners.cc
    rig.cc
    rig_io.cc
    view.cc
  DEPS
    rgbdcal::sensor
    rgbdcal::geometry
    rgbdcal::util
    rgbdcal_opencv_core
    Eigen3::Eigen
  PRIVATE_DEPS
    rgbdcal_opencv_aruco
    rgbdcal_yaml
)

if(RGBDCAL_BUILD_TESTS OR RGBDCAL_BUILD_BENCHMARKS)
  # Exact synthetic views of boards, shared by the target tests, the benchmark and the e2e tests.
  add_library(rgbdcal_target_test_util STATIC synthetic_view.cc)
  target_link_libraries(rgbdcal_target_test_util PUBLIC rgbdcal::target PRIVATE rgbdcal_build_flags)
endif()

rgbdcal_add_test(target detect_test SOURCES detect_test.cc DEPS rgbdcal_target_test_util)
rgbdcal_add_test(target board_test SOURCES board_test.cc DEPS rgbdcal::target rgbdcal_opencv_aruco)
rgbdcal_add_test(target board_pattern_test SOURCES board_pattern_test.cc DEPS rgbdcal::target)
rgbdcal_add_test(target rig_test SOURCES rig_test.cc DEPS rgbdcal::target)
rgbdcal_add_test(target rig_io_test SOURCES rig_io_test.cc DEPS rgbdcal::target)
rgbdcal_add_test(target labelled_corners_test SOURCES labelled_corners_test.cc
                 DEPS rgbdcal_target_test_util)
rgbdcal_add_test(target board_print_test SOURCES board_print_test.cc DEPS rgbdcal::target)
rgbdcal_add_test(target board_pose_test SOURCES board_pose_test.cc DEPS rgbdcal_target_test_util)
rgbdcal_add_test(target view_test SOURCES view_test.cc DEPS rgbdcal_target_test_util)
rgbdcal_add_test(target real_photo_test SOURCES real_photo_test.cc DEPS rgbdcal::target)
