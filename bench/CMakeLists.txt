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

# Shape-query round trips over Fast DDS between two processes (README): the
# real belief store (wpca service beliefs on a store wpca replay filled) beside
# the raw floor (dds_echo carrying the store's own reply), in one run.
add_executable(dds_echo dds_echo.cpp)
add_executable(dds_roundtrip_bench dds_roundtrip_bench.cpp)
foreach(target dds_echo dds_roundtrip_bench)
  target_link_libraries(${target} PRIVATE wpca::idl wpca::warnings)
  target_compile_definitions(${target} PRIVATE WPCA_QOS_FILE="${PROJECT_SOURCE_DIR}/config/wpca_qos.xml"
                                                WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
add_dependencies(dds_roundtrip_bench dds_echo wpca)  # it starts both from beside itself
# A smoke run: 100 round trips per row on this test's own domains (raw 93, store 94).
add_test(NAME bench/dds_roundtrip_smoke COMMAND dds_roundtrip_bench --quick --domain 93)
set_tests_properties(bench/dds_roundtrip_smoke PROPERTIES LABELS bench TIMEOUT 120)

add_executable(belief_db_bench belief_db_bench.cpp)
target_link_libraries(belief_db_bench PRIVATE wpca::belief_db benchmark::benchmark fmt::fmt wpca::warnings)
set_target_properties(belief_db_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# CI smoke test: every case once, briefly (stores of 1k-100k beliefs, ~5 s).
add_test(NAME belief_db_bench_smoke COMMAND belief_db_bench --benchmark_min_time=0.01)
set_tests_properties(belief_db_bench_smoke PROPERTIES LABELS bench TIMEOUT 300)

add_executable(beliefs_bench beliefs_bench.cpp)
target_link_libraries(beliefs_bench PRIVATE wpca::beliefs benchmark::benchmark fmt::fmt wpca::warnings)
set_target_properties(beliefs_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# CI smoke test: every case briefly (the stores are grown by revise() first).
add_test(NAME bench/beliefs_smoke COMMAND beliefs_bench --benchmark_min_time=0.001)
set_tests_properties(bench/beliefs_smoke PROPERTIES LABELS bench TIMEOUT 120)

# The BDI brain's embedded cycle per stage (render, perceive, revise, decide,
# act) against the Kinect's 33.3 ms frame period (README, issue 8).
add_executable(brain_bench brain_bench.cpp)
target_link_libraries(brain_bench PRIVATE wpca::robot wpca::embedded wpca::executor wpca::sensor fmt::fmt wpca::warnings)
target_compile_definitions(brain_bench PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(brain_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# A smoke run: Find World Frame from 2 start poses in each world.
add_test(NAME bench/brain_smoke COMMAND brain_bench --quick)
set_tests_properties(bench/brain_smoke PROPERTIES LABELS bench TIMEOUT 120)

# Fleet sharing (issue 10): belief-set transfers between two processes beside
# raw Fast DDS, and discovery of 2-8 robots with multicast and the Discovery Server.
add_executable(fleet_bench fleet_bench.cpp)
find_package(spdlog REQUIRED)
target_link_libraries(fleet_bench PRIVATE wpca::nodes wpca::dds wpca::beliefs wpca::wplang fmt::fmt spdlog::spdlog wpca::warnings)
target_compile_definitions(fleet_bench PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(fleet_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_test(NAME bench/fleet_smoke COMMAND fleet_bench --quick --domain 75)
set_tests_properties(bench/fleet_smoke PROPERTIES LABELS bench TIMEOUT 180)

# DDS Security overhead (issue 11 §4): belief-set transfer and query round trip, without and with Security.
add_executable(security_bench security_bench.cpp)
target_link_libraries(security_bench PRIVATE wpca::nodes wpca::dds wpca::security wpca::beliefs wpca::belief_db wpca::wplang fmt::fmt spdlog::spdlog wpca::warnings)
target_compile_definitions(security_bench PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(security_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_test(NAME bench/security_smoke COMMAND security_bench --quick --domain 186)
set_tests_properties(bench/security_smoke PROPERTIES LABELS bench TIMEOUT 180)

# Segmentation on real VGA frames (../shared/data) and the 100 simulated
# frames: organized vs PCL RANSAC (1/9, 1/3) vs PCL's
# OrganizedMultiPlaneSegmentation, one core (issue 9). A smoke run: one frame
# of each real set, 4 simulated, one iteration.
find_package(PCL 1.13 REQUIRED COMPONENTS common io features segmentation)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(segment_bench segment_bench.cpp)
target_link_libraries(segment_bench PRIVATE wpca::perception wpca::robot_sim benchmark::benchmark fmt::fmt opencv_core opencv_imgcodecs
  ${PCL_LIBRARIES} wpca::warnings)
target_include_directories(segment_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(segment_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(segment_bench PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" WPCA_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
set_target_properties(segment_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_test(NAME bench/segment_smoke COMMAND segment_bench --quick)
set_tests_properties(bench/segment_smoke PROPERTIES LABELS bench TIMEOUT 300)

# Localization at the stops of the floor-mapping run (issue 23 §3; thesis
# §5.1-5.2, Tables 5.1-5.4): `wpca run examples/plans/map_floor.wp` over
# worlds x segmenters x seeds; tables, ATE/RPE as evo prints them, TUM and PNG
# per run (README). The arithmetic (map_metrics) is tested in tests/bench.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(map_bench map_bench.cpp map_metrics.cpp)
target_link_libraries(map_bench PRIVATE CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs
  wpca::warnings)
target_compile_definitions(map_bench PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(map_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(map_bench wpca)  # it runs wpca from beside itself
# A smoke run (CI): one seed, the lab, the organized segmenter, 80 cycles, on
# this test's own DDS domain; it checks the program runs and writes its
# tables (exit 1 only when a run leaves no record), not the accuracy.
add_test(NAME bench/map_smoke COMMAND map_bench --smoke --domain 222 --out ${CMAKE_BINARY_DIR}/bench-map-smoke)
set_tests_properties(bench/map_smoke PROPERTIES LABELS bench TIMEOUT 300)
