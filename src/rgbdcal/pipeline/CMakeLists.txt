rgbdcal_add_library(pipeline
  SOURCES
    evaluate.cc
    fuse.cc
    view_processing.cc
  DEPS
    rgbdcal::io
    rgbdcal::eval
    rgbdcal::calib
    rgbdcal::target
    rgbdcal::depth
    rgbdcal::util
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    rgbdcal_xxhash
)

rgbdcal_add_test(pipeline fuse_test SOURCES fuse_test.cc
                 DEPS rgbdcal::pipeline rgbdcal::sim rgbdcal_io_test_util)
