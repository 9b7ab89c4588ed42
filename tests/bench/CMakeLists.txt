find_package(GTest REQUIRED)
find_package(fmt REQUIRED)
include(GoogleTest)
# The localization benchmark's arithmetic (bench/map_metrics.hpp, issue 23 §3),
# compiled in: bench/ is optional (WPCA_BENCH), its arithmetic is tested always.
add_executable(map_metrics_tests map_metrics_test.cpp ${PROJECT_SOURCE_DIR}/bench/map_metrics.cpp)
target_include_directories(map_metrics_tests PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_link_libraries(map_metrics_tests PRIVATE wpca::report fmt::fmt GTest::gtest_main wpca::warnings)
gtest_discover_tests(map_metrics_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
target_compile_definitions(map_metrics_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
