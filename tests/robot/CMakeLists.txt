find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
include(GoogleTest)
add_executable(robot_sim_tests sim_test.cpp readers_test.cpp schema_test.cpp)
target_link_libraries(robot_sim_tests PRIVATE wpca::robot_sim wpca::robot_frames wpca::robot_pose GTest::gtest_main
  opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json fmt::fmt wpca::warnings)
target_compile_definitions(robot_sim_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(robot_sim_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The `wpca` command on bad input: one line, exit 1 (or 2 for usage), never a crash.
add_test(NAME wpca_cli/bad_input
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/wpca_cli_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR})
set_tests_properties(wpca_cli/bad_input PROPERTIES LABELS integration TIMEOUT 120)

# Cameras and recordings a user already has (issue 9 §1), on ../shared/data.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_executable(robot_inputs_tests inputs_test.cpp)
target_link_libraries(robot_inputs_tests PRIVATE wpca::robot_frames GTest::gtest_main opencv_core opencv_imgcodecs fmt::fmt Eigen3::Eigen wpca::warnings)
target_compile_definitions(robot_inputs_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" WPCA_SHARED_DATA="${WPCA_SHARED_DATA_DIR}")
gtest_discover_tests(robot_inputs_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `wpca perceive` on data a user already has: frame selection, bad camera files.
add_test(NAME wpca_cli/perceive_inputs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/perceive_inputs_test.sh $<TARGET_FILE:wpca> ${WPCA_SHARED_DATA_DIR})
set_tests_properties(wpca_cli/perceive_inputs PROPERTIES LABELS integration TIMEOUT 300)
