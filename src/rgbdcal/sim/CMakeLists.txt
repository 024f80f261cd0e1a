rgbdcal_add_library(sim
  SOURCES
    camera_model.cc
    dataset_writer.cc
    fast_random.cc
    renderer.cc
    robot.cc
    scenario.cc
    scene.cc
  DEPS
    rgbdcal::depth
    rgbdcal::io
    rgbdcal::target
    rgbdcal::sensor
    rgbdcal::geometry
    rgbdcal::util
    rgbdcal_opencv_core
)

rgbdcal_add_test(sim renderer_test SOURCES renderer_test.cc DEPS rgbdcal::sim)
rgbdcal_add_test(sim robot_test SOURCES robot_test.cc DEPS rgbdcal::sim)
rgbdcal_add_test(sim camera_model_test SOURCES camera_model_test.cc DEPS rgbdcal::sim)
rgbdcal_add_test(sim scenario_test SOURCES scenario_test.cc DEPS rgbdcal::sim)
rgbdcal_add_test(sim dataset_writer_test SOURCES dataset_writer_test.cc
                 DEPS rgbdcal::sim rgbdcal_io_test_util)
rgbdcal_add_test(sim fast_random_test SOURCES fast_random_test.cc DEPS rgbdcal::sim)
