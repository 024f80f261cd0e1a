rgbdcal_add_library(calib
  SOURCES
    hand_eye.cc
    hand_eye_refine.cc
    pose_methods.cc
  DEPS
    rgbdcal::target
    rgbdcal::sensor
    rgbdcal::geometry
    rgbdcal::util
    Eigen3::Eigen
  PRIVATE_DEPS
    rgbdcal_opencv_calib3d
    rgbdcal_ceres
)

rgbdcal_add_test(calib hand_eye_test SOURCES hand_eye_test.cc DEPS rgbdcal::calib
                 rgbdcal_opencv_calib3d)
rgbdcal_add_test(calib hand_eye_refine_test SOURCES hand_eye_refine_test.cc DEPS rgbdcal::calib)
rgbdcal_add_test(calib pose_methods_test SOURCES pose_methods_test.cc DEPS rgbdcal::calib)
