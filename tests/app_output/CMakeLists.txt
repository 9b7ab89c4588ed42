# What `wpca perceive` writes: JSON Lines (percept_json) and PNGs (draw_wp_set).
find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
include(GoogleTest)
add_executable(app_output_tests app_output_test.cpp)
target_link_libraries(app_output_tests PRIVATE wpca::app_output wpca::perception wpca::robot_sim wpca::robot_frames
  opencv_core opencv_imgcodecs GTest::gtest_main wpca::warnings)
target_compile_definitions(app_output_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(app_output_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
