rgbdcal_add_library(sensor
  SOURCES
    intrinsics.cc
    image.cc
  DEPS
    rgbdcal::geometry
    rgbdcal::util
    rgbdcal_opencv_core
    Eigen3::Eigen
)

# OpenCV's projectPoints is the test's ground truth for the Brown-Conrady and rational models.
rgbdcal_add_test(sensor intrinsics_test SOURCES intrinsics_test.cc
                 DEPS rgbdcal::sensor rgbdcal_opencv_calib3d)
rgbdcal_add_test(sensor image_test SOURCES image_test.cc DEPS rgbdcal::sensor)
