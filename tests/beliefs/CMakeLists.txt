find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(beliefs_tests store_test.cpp query_test.cpp pipeline_test.cpp)
target_link_libraries(beliefs_tests PRIVATE wpca::beliefs wpca::wplang wpca::perception wpca::robot_sim wpca::robot_frames
  GTest::gtest_main wpca::warnings)
target_compile_definitions(beliefs_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(beliefs_tests TEST_PREFIX "beliefs." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 120)
