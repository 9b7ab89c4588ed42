find_package(benchmark REQUIRED)
find_package(fmt REQUIRED)
add_executable(wplang_bench wplang_bench.cpp)
target_link_libraries(wplang_bench PRIVATE wpca::wplang benchmark::benchmark fmt::fmt wpca::warnings)
set_target_properties(wplang_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_executable(perception_bench perception_bench.cpp)
target_link_libraries(perception_bench PRIVATE wpca::perception wpca::robot_sim benchmark::benchmark fmt::fmt wpca::warnings)
target_include_directories(perception_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(perception_bench PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(perception_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_executable(belief_db_bench belief_db_bench.cpp)
target_link_libraries(belief_db_bench PRIVATE wpca::belief_db benchmark::benchmark fmt::fmt wpca::warnings)
set_target_properties(belief_db_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# CI smoke test: every case once, briefly (stores of 1k-100k beliefs, ~5 s).
add_test(NAME belief_db_bench_smoke COMMAND belief_db_bench --benchmark_min_time=0.01)
set_tests_properties(belief_db_bench_smoke PROPERTIES LABELS bench TIMEOUT 300)
