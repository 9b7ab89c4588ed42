find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# What a run leaves behind: TUM trajectories and the bird's-eye PNG (report.hpp).
add_library(wpca_report report.cpp)
add_library(wpca::report ALIAS wpca_report)
target_compile_features(wpca_report PUBLIC cxx_std_20)
target_include_directories(wpca_report PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(wpca_report
  PUBLIC wpca::core wpca::beliefs wpca::robot_sim Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)

# What `wpca perceive` writes besides text: PNGs (draw.hpp) and JSON Lines
# (percept_json.hpp); a library so that tests/app_output can test them.
add_library(wpca_app_output STATIC draw.cpp percept_json.cpp)
add_library(wpca::app_output ALIAS wpca_app_output)
target_compile_features(wpca_app_output PUBLIC cxx_std_20)
target_include_directories(wpca_app_output PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(wpca_app_output
  PUBLIC wpca::perception wpca::robot_frames nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d $<BUILD_INTERFACE:wpca::warnings>)

# The `wpca` command: one command object per subcommand in commands/, listed
# in commands/registry.cpp; main.cpp parses and runs the one given.
add_executable(wpca main.cpp signals.cpp
  commands/registry.cpp commands/brain_common.cpp commands/run_common.cpp
  commands/sim.cpp commands/perceive.cpp commands/replay.cpp commands/service.cpp
  commands/service_sensor.cpp commands/service_perception.cpp commands/service_beliefs.cpp
  commands/service_executor.cpp commands/service_motion.cpp
  commands/beliefs.cpp commands/query.cpp commands/run.cpp commands/fleet.cpp)
target_include_directories(wpca PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/commands)
target_link_libraries(wpca PRIVATE wpca::app_output wpca::sharing wpca::report wpca::robot_sim wpca::perception wpca::robot_frames wpca::robot_pose wpca::sensor wpca::beliefs wpca::mapping wpca::belief_db wpca::nodes wpca::executor wpca::motion
  wpca::robot wpca::wplang wpca::security CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d wpca::warnings)
set_target_properties(wpca PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The example robot, its plans and the worlds beside the binaries:
# `wpca replay` reads share/wpca/examples/robots/symmbot.wp by default.
file(GLOB_RECURSE wpca_example_files CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/examples
  ${PROJECT_SOURCE_DIR}/examples/robots/*.wp ${PROJECT_SOURCE_DIR}/examples/plans/*.wp ${PROJECT_SOURCE_DIR}/examples/worlds/*.wp)
foreach(f IN LISTS wpca_example_files)
  configure_file(${PROJECT_SOURCE_DIR}/examples/${f} ${CMAKE_BINARY_DIR}/share/wpca/examples/${f} COPYONLY)
endforeach()
