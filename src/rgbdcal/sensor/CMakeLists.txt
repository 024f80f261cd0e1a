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

rgbdcal_add_test(sensor intrinsics_test SOURCES intrinsics_test.cc DEPS rgbdcal::sensor)
rgbdcal_add_test(sensor image_test SOURCES image_test.cc DEPS rgbdcal::sensor)
