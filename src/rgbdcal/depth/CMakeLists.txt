rgbdcal_add_library(depth
  SOURCES
    align.cc
    decimation_filter.cc
    disparity.cc
    filter_chain.cc
    hole_filling_filter.cc
    point_cloud.cc
    sharpen.cc
    spatial_filter.cc
    temporal_filter.cc
    threshold_filter.cc
  DEPS
    rgbdcal::sensor
    rgbdcal::util
    Eigen3::Eigen
)
# The kernels never rely on floating-point exceptions; without -fno-trapping-math GCC will not turn
# their per-pixel float selects into vector blends (a comparison "may trap"). No FP contraction:
# the ISA-specific kernels (some with FMA available) must round exactly as the portable ones.
target_compile_options(rgbdcal_depth PRIVATE -fno-trapping-math -ffp-contract=off)

rgbdcal_add_test(depth align_test SOURCES align_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth decimation_filter_test SOURCES decimation_filter_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth disparity_test SOURCES disparity_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth filter_chain_test SOURCES filter_chain_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth hole_filling_filter_test SOURCES hole_filling_filter_test.cc
                 DEPS rgbdcal::depth)
rgbdcal_add_test(depth point_cloud_test SOURCES point_cloud_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth sharpen_test SOURCES sharpen_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth spatial_filter_test SOURCES spatial_filter_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth temporal_filter_test SOURCES temporal_filter_test.cc DEPS rgbdcal::depth)
rgbdcal_add_test(depth threshold_filter_test SOURCES threshold_filter_test.cc DEPS rgbdcal::depth)
