find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs calib3d)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)

# Depth+RGB frames, camera models and recordings: shared by the simulator,
# the real drivers and perception (which reads live, simulated and recorded
# frames the same way). The readers of data sets a user already has (TUM,
# plain folders, PCD, NYU, SUN; camera files) are here too (reader.hpp).
add_library(wpca_robot_frames src/frame.cpp src/recording.cpp
  src/camera_file.cpp src/decoders.cpp src/pcd.cpp src/reader.cpp)
add_library(wpca::robot_frames ALIAS wpca_robot_frames)
target_compile_features(wpca_robot_frames PUBLIC cxx_std_20)
target_include_directories(wpca_robot_frames PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The compiler stays PRIVATE: camera_file.cpp reads robot files (their
# mounts through wpca::robot_pose); no header here includes it. Errors come
# from wpca::core. PCL stays inside src/pcd.cpp.
target_link_libraries(wpca_robot_frames
  PUBLIC wpca::core Eigen3::Eigen
  PRIVATE wpca::wplang wpca::robot_pose opencv_core opencv_imgcodecs opencv_calib3d nlohmann_json::nlohmann_json fmt::fmt ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES}
    $<BUILD_INTERFACE:wpca::warnings>)
target_include_directories(wpca_robot_frames SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
