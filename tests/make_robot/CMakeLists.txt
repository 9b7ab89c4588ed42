find_package(GTest REQUIRED)
include(GoogleTest)

# make_robot, the composition root (services/robot; DDS domain 193).
add_executable(make_robot_tests make_robot_test.cpp)
target_link_libraries(make_robot_tests PRIVATE wpca::robot wpca::wplang GTest::gtest_main wpca::warnings)
target_compile_definitions(make_robot_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(make_robot_tests PROPERTIES LABELS dds DISCOVERY_TIMEOUT 60)
