# FindRosbagStorage: Debian 12's ROS 1 bag storage library (librosbag-storage-dev) as one imported
# target, RosbagStorage::RosbagStorage.
#
# Debian ships a catkin-generated config for it, but that config pulls in ROS 2's pluginlib and
# ament_cmake (which run python helpers and need a system python3), and its library list lacks
# rostime, roscpp_serialization and cpp_common ("DSO missing from command line"). This module finds the
# headers and libraries directly instead. <rosbag/bag.h> includes pluginlib, which includes
# class_loader, rcpputils, rcutils and ament_index_cpp headers, so their folders are added too.

find_path(RosbagStorage_INCLUDE_DIR rosbag/bag.h)
find_path(RosbagStorage_PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(RosbagStorage_CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp
          PATH_SUFFIXES class_loader)
find_path(RosbagStorage_RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
find_path(RosbagStorage_RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils)
find_path(RosbagStorage_AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_resource.hpp
          PATH_SUFFIXES ament_index_cpp)
find_path(RosbagStorage_MSGS_INCLUDE_DIR sensor_msgs/Image.h)
# ROS camera drivers' bags carry their extrinsics as tf2_msgs/TFMessage (libtf2-msgs-dev).
find_path(RosbagStorage_TF2_MSGS_INCLUDE_DIR tf2_msgs/TFMessage.h)

set(_rosbag_libraries rosbag_storage roscpp_serialization rostime cpp_common console_bridge roslz4)
set(_rosbag_library_vars)
foreach(_lib IN LISTS _rosbag_libraries)
  find_library(RosbagStorage_${_lib}_LIBRARY ${_lib})
  list(APPEND _rosbag_library_vars RosbagStorage_${_lib}_LIBRARY)
endforeach()
find_package(Boost REQUIRED COMPONENTS filesystem)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(RosbagStorage
  REQUIRED_VARS RosbagStorage_INCLUDE_DIR RosbagStorage_PLUGINLIB_INCLUDE_DIR
                RosbagStorage_CLASS_LOADER_INCLUDE_DIR RosbagStorage_RCPPUTILS_INCLUDE_DIR
                RosbagStorage_RCUTILS_INCLUDE_DIR RosbagStorage_AMENT_INDEX_INCLUDE_DIR
                RosbagStorage_MSGS_INCLUDE_DIR RosbagStorage_TF2_MSGS_INCLUDE_DIR
                ${_rosbag_library_vars})

if(RosbagStorage_FOUND AND NOT TARGET RosbagStorage::RosbagStorage)
  add_library(RosbagStorage::RosbagStorage INTERFACE IMPORTED)
  # Imported targets' include folders are SYSTEM, so ROS and boost headers raise no warnings of ours.
  set_target_properties(RosbagStorage::RosbagStorage PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES
      "${RosbagStorage_INCLUDE_DIR};${RosbagStorage_PLUGINLIB_INCLUDE_DIR};${RosbagStorage_CLASS_LOADER_INCLUDE_DIR};${RosbagStorage_RCPPUTILS_INCLUDE_DIR};${RosbagStorage_RCUTILS_INCLUDE_DIR};${RosbagStorage_AMENT_INDEX_INCLUDE_DIR};${RosbagStorage_MSGS_INCLUDE_DIR};${RosbagStorage_TF2_MSGS_INCLUDE_DIR}")
  set(_rosbag_link)
  foreach(_lib IN LISTS _rosbag_libraries)
    list(APPEND _rosbag_link ${RosbagStorage_${_lib}_LIBRARY})
  endforeach()
  target_link_libraries(RosbagStorage::RosbagStorage INTERFACE ${_rosbag_link} Boost::filesystem)
endif()
mark_as_advanced(RosbagStorage_INCLUDE_DIR ${_rosbag_library_vars})
