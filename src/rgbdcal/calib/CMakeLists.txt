rgbdcal_add_library(calib
  SOURCES
    hand_eye.cc
    hand_eye_refine.cc
  DEPS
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
