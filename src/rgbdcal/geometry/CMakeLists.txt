rgbdcal_add_library(geometry
  SOURCES
    rigid3.cc
    align_points.cc
    rotation_averaging.cc
    symmetric_eigen.cc
  DEPS
    rgbdcal::util
    Eigen3::Eigen
)

rgbdcal_add_test(geometry rigid3_test SOURCES rigid3_test.cc DEPS rgbdcal::geometry)
rgbdcal_add_test(geometry align_points_test SOURCES align_points_test.cc DEPS rgbdcal::geometry)
rgbdcal_add_test(geometry rotation_averaging_test SOURCES rotation_averaging_test.cc
                 DEPS rgbdcal::geometry)
