find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(fmt REQUIRED)
add_executable(wpca main.cpp draw.cpp)
target_link_libraries(wpca PRIVATE wpca::sensor wpca::robot_sim wpca::perception wpca::robot_frames CLI11::CLI11 fmt::fmt
  opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d wpca::warnings)
set_target_properties(wpca PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
