find_package(GTest REQUIRED)
include(GoogleTest)
# Eq. 5.6, corner patches and the decision (no simulator).
add_executable(sharing_tests matching_test.cpp)
target_link_libraries(sharing_tests PRIVATE wpca::sharing wpca::beliefs GTest::gtest_main wpca::warnings)
gtest_discover_tests(sharing_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Robot A's world frame image matched by robot B in the simulated fleet rooms,
# and B's Find World Frame run with A's reference (thesis §5.5.1).
add_executable(sharing_sim_tests fleet_sim_test.cpp)
target_link_libraries(sharing_sim_tests PRIVATE wpca::robot wpca::sharing wpca::executor wpca::embedded wpca::beliefs wpca::perception wpca::robot_sim
  wpca::robot_frames wpca::motion wpca::sensor GTest::gtest_main wpca::warnings)
target_compile_definitions(sharing_sim_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(sharing_sim_tests PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 60)

find_package(SQLite3 REQUIRED)

# Belief-set exchange (sharing/transfer.hpp) and adoption into a store and a
# BeliefDb (BeliefStore::adopt, BeliefDb::commit_adoption).
add_executable(sharing_transfer_tests transfer_tests.cpp)
target_link_libraries(sharing_transfer_tests PRIVATE wpca::sharing wpca::beliefs wpca::belief_db wpca::wplang SQLite::SQLite3
  GTest::gtest_main wpca::warnings)
target_compile_definitions(sharing_transfer_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(sharing_transfer_tests TEST_PREFIX "sharing." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `wpca beliefs --db FILE --source PEER` against a store written by the adoption code.
add_executable(sharing_make_adopted_db make_adopted_db.cpp)
target_link_libraries(sharing_make_adopted_db PRIVATE wpca::beliefs wpca::belief_db wpca::wplang wpca::warnings)
target_compile_definitions(sharing_make_adopted_db PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME sharing/beliefs_source_cli
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/beliefs_source_test.sh $<TARGET_FILE:wpca> $<TARGET_FILE:sharing_make_adopted_db>)
set_tests_properties(sharing/beliefs_source_cli PROPERTIES LABELS integration TIMEOUT 60)

# One robot's belief store of a fleet sharing one world frame, for the partition and restart test (tests/run/fleet_partition_test.sh).
add_executable(sharing_make_fleet_db make_fleet_db.cpp)
target_link_libraries(sharing_make_fleet_db PRIVATE wpca::beliefs wpca::belief_db wpca::wplang wpca::warnings)
target_compile_definitions(sharing_make_fleet_db PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
