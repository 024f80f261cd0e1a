rgbdcal_add_library(calib
  SOURCES
    bundle.cc
    hand_eye.cc
    hand_eye_refine.cc
    model_fit.cc
    pose_methods.cc
    pose_uncertainty.cc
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
rgbdcal_add_test(calib model_fit_test SOURCES model_fit_test.cc DEPS rgbdcal::calib)
rgbdcal_add_test(calib bundle_study_test SOURCES bundle_study_test.cc DEPS rgbdcal::calib
                 LABELS study)

# The ICP baselines: the one translation unit that includes Open3D (slow to compile), in a target
# of its own so the rest of calib/ does not see Open3D's flags.
rgbdcal_add_library(calib_icp
  SOURCES
    icp.cc
  DEPS
    rgbdcal::geometry
    Eigen3::Eigen
  PRIVATE_DEPS
    rgbdcal_open3d
)
rgbdcal_add_test(calib icp_test SOURCES icp_test.cc DEPS rgbdcal::calib_icp)
rgbdcal_add_test(calib pose_methods_test SOURCES pose_methods_test.cc DEPS rgbdcal::calib)
rgbdcal_add_test(calib pose_uncertainty_test SOURCES pose_uncertainty_test.cc DEPS rgbdcal::calib
                 rgbdcal_opencv_calib3d)
