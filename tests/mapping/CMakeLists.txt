find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
include(GoogleTest)
add_executable(mapping_tests floor_map_test.cpp reachable_floor_test.cpp)
target_link_libraries(mapping_tests PRIVATE wpca::mapping wpca::perception wpca::robot_sim opencv_core opencv_imgcodecs
  GTest::gtest_main wpca::warnings)
target_compile_definitions(mapping_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(mapping_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
