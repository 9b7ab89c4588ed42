find_package(fmt REQUIRED)

# Depth frame sources for the sensor service: recordings (WPCA, TUM RGB-D)
# and the simulated Kinect at given poses, one frame at a time.
add_library(wpca_sensor src/source.cpp)
add_library(wpca::sensor ALIAS wpca_sensor)
target_compile_features(wpca_sensor PUBLIC cxx_std_20)
target_include_directories(wpca_sensor PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_sensor
  PUBLIC wpca::core wpca::robot_frames wpca::robot_sim
  PRIVATE wpca::robot_pose fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
