rgbdcal_add_library(pipeline
  SOURCES
    evaluate.cc
    fuse.cc
    hand_eye_dataset.cc
    view_processing.cc
  DEPS
    rgbdcal::io
    rgbdcal::eval
    rgbdcal::calib
    rgbdcal::calib_icp
    rgbdcal::target
    rgbdcal::depth
    rgbdcal::util
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    rgbdcal_xxhash
    rgbdcal_yaml
)

rgbdcal_add_test(pipeline hand_eye_dataset_test SOURCES hand_eye_dataset_test.cc
                 DEPS rgbdcal::pipeline rgbdcal::sim)
rgbdcal_add_test(pipeline hand_eye_study_test SOURCES hand_eye_study_test.cc
                 DEPS rgbdcal::pipeline rgbdcal::sim LABELS study)
rgbdcal_add_test(pipeline evaluate_test SOURCES evaluate_test.cc
                 DEPS rgbdcal::pipeline rgbdcal::sim rgbdcal_io_test_util)
rgbdcal_add_test(pipeline fuse_test SOURCES fuse_test.cc
                 DEPS rgbdcal::pipeline rgbdcal::sim rgbdcal_io_test_util)
# The parallel pipeline on tiny datasets, one thread against two: what `make tsan` runs.
rgbdcal_add_test(pipeline threads_test SOURCES threads_test.cc
                 DEPS rgbdcal::pipeline rgbdcal::sim rgbdcal_io_test_util)
