find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
add_executable(wpca main.cpp draw.cpp brain.cpp)
target_link_libraries(wpca PRIVATE wpca::robot_sim wpca::perception wpca::robot_frames wpca::sensor wpca::beliefs wpca::belief_db wpca::nodes
  wpca::wplang CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d wpca::warnings)
set_target_properties(wpca PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The example robot, its plans and the worlds beside the binaries:
# `wpca replay` reads share/wpca/examples/robots/symmbot.wp by default.
file(GLOB_RECURSE wpca_example_files CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/examples
  ${PROJECT_SOURCE_DIR}/examples/robots/*.wp ${PROJECT_SOURCE_DIR}/examples/plans/*.wp ${PROJECT_SOURCE_DIR}/examples/worlds/*.wp)
foreach(f IN LISTS wpca_example_files)
  configure_file(${PROJECT_SOURCE_DIR}/examples/${f} ${CMAKE_BINARY_DIR}/share/wpca/examples/${f} COPYONLY)
endforeach()
