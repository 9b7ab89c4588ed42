find_package(PCL 1.13 REQUIRED COMPONENTS common sample_consensus segmentation)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

# Depth frames -> WP primitives (thesis §3.6.3, Algorithms 3, 5-7). PCL stays
# inside src/ (ransac.cpp): its headers are slow to compile.
add_library(wpca_perception src/cloud.cpp src/ransac.cpp src/organized.cpp src/primitives.cpp src/perceive.cpp
  src/gravity.cpp src/labels.cpp src/segmenters.cpp src/floor_scan.cpp)
add_library(wpca::perception ALIAS wpca_perception)
target_compile_features(wpca_perception PUBLIC cxx_std_20)
target_include_directories(wpca_perception PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_perception
  PUBLIC wpca::core wpca::robot_frames Eigen3::Eigen
  PRIVATE wpca::wplang ${PCL_LIBRARIES} fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
target_include_directories(wpca_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(wpca_perception PRIVATE ${PCL_DEFINITIONS})
