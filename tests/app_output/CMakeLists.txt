# What `wpca perceive` writes: JSON Lines (percept_json) and PNGs (draw_wp_set).
find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
include(GoogleTest)
add_executable(app_output_tests app_output_test.cpp)
target_link_libraries(app_output_tests PRIVATE wpca::app_output wpca::perception wpca::robot_sim wpca::robot_frames
  opencv_core opencv_imgcodecs GTest::gtest_main wpca::warnings)
target_compile_definitions(app_output_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(app_output_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `wpca perceive --json` end to end on a real TUM folder (../shared/data).
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_executable(perceive_json_tests perceive_json_test.cpp)
target_link_libraries(perceive_json_tests PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen GTest::gtest_main wpca::warnings)
target_compile_definitions(perceive_json_tests PRIVATE WPCA_BIN="$<TARGET_FILE:wpca>" WPCA_SHARED_DATA="${WPCA_SHARED_DATA_DIR}")
add_dependencies(perceive_json_tests wpca)
gtest_discover_tests(perceive_json_tests PROPERTIES LABELS integration DISCOVERY_TIMEOUT 60)
