rgbdcal_add_library(io
  SOURCES
    bag_container.cc
    bag_library.cc
    dataset.cc
    image_folder.cc
    k4a_recording.cc
    mcap.cc
    ply.cc
    realsense_bag.cc
    rgbd_source.cc
    robtarget.cc
    ros_camera_bag.cc
    ros_compressed_image.cc
    ros2_cdr.cc
    rosbag2.cc
    rosbag2_sqlite.cc
  DEPS
    nlohmann_json::nlohmann_json
    rgbdcal::target
    rgbdcal::sensor
    rgbdcal::geometry
    rgbdcal::util
  PRIVATE_DEPS
    RosbagStorage::RosbagStorage
    BZip2::BZip2
    zstd::libzstd_shared
    PkgConfig::LZ4
    ZLIB::ZLIB
    SQLite::SQLite3
    rgbdcal_yaml
    rgbdcal_opencv_core
)

if(RGBDCAL_BUILD_TESTS OR RGBDCAL_FUZZ)
  # Writers of valid and deliberately broken recordings, shared by the io tests and the fuzz seeds.
  add_library(rgbdcal_io_test_util STATIC bag_test_util.cc)
  target_link_libraries(rgbdcal_io_test_util PUBLIC rgbdcal::io RosbagStorage::RosbagStorage
                        rgbdcal_opencv_core PRIVATE rgbdcal_build_flags)
endif()
rgbdcal_add_test(io robtarget_test SOURCES robtarget_test.cc DEPS rgbdcal::io)
rgbdcal_add_test(io image_folder_test SOURCES image_folder_test.cc DEPS rgbdcal_io_test_util)
rgbdcal_add_test(io realsense_bag_test SOURCES realsense_bag_test.cc
                 DEPS rgbdcal_io_test_util RosbagStorage::RosbagStorage)
rgbdcal_add_test(io ply_test SOURCES ply_test.cc DEPS rgbdcal::io)
rgbdcal_add_test(io dataset_test SOURCES dataset_test.cc DEPS rgbdcal_io_test_util)
rgbdcal_add_test(io ros_camera_bag_test SOURCES ros_camera_bag_test.cc
                 DEPS rgbdcal_io_test_util RosbagStorage::RosbagStorage)
rgbdcal_add_test(io mcap_test SOURCES mcap_test.cc DEPS rgbdcal_io_test_util)
rgbdcal_add_test(io k4a_recording_test SOURCES k4a_recording_test.cc DEPS rgbdcal_io_test_util)
rgbdcal_add_test(io rosbag2_sqlite_test SOURCES rosbag2_sqlite_test.cc DEPS rgbdcal_io_test_util)
rgbdcal_add_test(io ros2_cdr_test SOURCES ros2_cdr_test.cc
                 DEPS rgbdcal_io_test_util RosbagStorage::RosbagStorage)
rgbdcal_add_test(io rosbag2_test SOURCES rosbag2_test.cc DEPS rgbdcal_io_test_util)
rgbdcal_add_test(io ros_compressed_image_test SOURCES ros_compressed_image_test.cc
                 DEPS rgbdcal_io_test_util RosbagStorage::RosbagStorage)
