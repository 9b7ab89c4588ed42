find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

# Poses written in the WP language (pose_value.hpp): the mount of belief 6,
# `rot_x(..) then translate(..)`. Its own target so that only the code that
# evaluates such values sees the compiler: wplang is PUBLIC here because the
# header takes lang::Value and lang::Program.
add_library(wpca_robot_pose src/pose_value.cpp)
add_library(wpca::robot_pose ALIAS wpca_robot_pose)
target_compile_features(wpca_robot_pose PUBLIC cxx_std_20)
target_include_directories(wpca_robot_pose PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_robot_pose
  PUBLIC wpca::core wpca::wplang Eigen3::Eigen
  PRIVATE fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
