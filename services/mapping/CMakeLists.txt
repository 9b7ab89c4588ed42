find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

# The floor map (thesis §5.3): an occupancy grid built from each frame's
# FloorScan. OpenCV stays PRIVATE: floor_map.hpp includes none of it.
add_library(wpca_mapping src/floor_map.cpp src/floor_map_png.cpp)
add_library(wpca::mapping ALIAS wpca_mapping)
target_compile_features(wpca_mapping PUBLIC cxx_std_20)
target_include_directories(wpca_mapping PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(wpca_mapping SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(wpca_mapping
  PUBLIC wpca::core Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
