rgbdcal_add_library(calib
  SOURCES
    bundle.cc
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
rgbdcal_add_test(calib bundle_test SOURCES bundle_test.cc DEPS rgbdcal::calib)
rgbdcal_add_test(calib pose_methods_test SOURCES pose_methods_test.cc DEPS rgbdcal::calib)

# Pipeline-level hand-eye of a dataset or a pairs file (reads through io/, detects through
# target/); to move to pipeline/.
rgbdcal_add_library(calib_dataset
  SOURCES
    hand_eye_dataset.cc
  DEPS
    rgbdcal::calib
    rgbdcal::target
    rgbdcal::io
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    rgbdcal_yaml
)
rgbdcal_add_test(calib hand_eye_dataset_test SOURCES hand_eye_dataset_test.cc
                 DEPS rgbdcal::calib_dataset rgbdcal::sim)
