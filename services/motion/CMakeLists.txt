find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

# The robot's two motions, compensated for the measured bias (thesis
# §3.6.8.1), and their odometry (Algorithm 9, §5.4.1), on a Base: the
# simulated drive or, later, the Create.
add_library(wpca_motion src/motion.cpp)
add_library(wpca::motion ALIAS wpca_motion)
target_compile_features(wpca_motion PUBLIC cxx_std_20)
target_include_directories(wpca_motion PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_motion
  PUBLIC wpca::core wpca::robot_sim Eigen3::Eigen
  PRIVATE fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
