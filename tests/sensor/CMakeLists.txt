find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(sensor_tests source_test.cpp)
target_link_libraries(sensor_tests PRIVATE wpca::sensor wpca::robot_sim wpca::robot_frames GTest::gtest_main wpca::warnings)
target_compile_definitions(sensor_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WPCA_SHARED_DATA="${WPCA_SHARED_DATA_DIR}")
gtest_discover_tests(sensor_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
