find_package(GTest REQUIRED)
include(GoogleTest)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# ---- belief_db_tests: wpca::belief_db alone (persistence_test.cpp) ----------
# Includes a crash test (a forked child killed with SIGKILL mid-commit) and a
# 100k-belief store; it tampers with files through SQLite directly. Files go to a fresh folder under the system temp dir.
add_executable(belief_db_tests persistence_test.cpp)
# wpca::beliefs: the fixture of schema 3 (data/) is read back typed (belief_values.hpp).
target_link_libraries(belief_db_tests PRIVATE wpca::belief_db wpca::beliefs SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest_main wpca::warnings)
target_compile_definitions(belief_db_tests PRIVATE WPCA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(belief_db_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
# ---- end belief_db_tests ------------------------------------------------------
add_executable(beliefs_tests store_test.cpp query_test.cpp pipeline_test.cpp cylinder_test.cpp belief_values_test.cpp localize_test.cpp)
# belief_db: cylinder_test.cpp closes and reopens a store file.
target_link_libraries(beliefs_tests PRIVATE wpca::beliefs wpca::belief_db wpca::wplang wpca::perception wpca::robot_sim wpca::robot_frames
  GTest::gtest_main wpca::warnings)
target_compile_definitions(beliefs_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(beliefs_tests TEST_PREFIX "beliefs." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 120)
