find_package(GTest REQUIRED)
find_package(fmt REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
include(GoogleTest)
add_executable(perception_tests perception_test.cpp real_data_test.cpp corner_test.cpp segment_real_test.cpp outputs_test.cpp
  floor_scan_test.cpp)
target_link_libraries(perception_tests PRIVATE wpca::perception wpca::robot_sim wpca::robot_frames ${PCL_LIBRARIES}
  opencv_core opencv_imgcodecs fmt::fmt GTest::gtest_main wpca::warnings)
target_include_directories(perception_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_include_directories(perception_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(perception_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WPCA_SHARED_DATA="${WPCA_SHARED_DATA_DIR}")
gtest_discover_tests(perception_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 120)
