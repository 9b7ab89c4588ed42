find_package(GTest REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
include(GoogleTest)

# A foreign participant's WpSet with unbounded sequences (generated in the build tree).
set(FOREIGN_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen/foreign)
add_custom_command(
  OUTPUT ${FOREIGN_GEN}/foreign.cxx ${FOREIGN_GEN}/foreignPubSubTypes.cxx ${FOREIGN_GEN}/foreign.h ${FOREIGN_GEN}/foreignPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FOREIGN_GEN}
  COMMAND ${FASTDDSGEN} -replace -d ${FOREIGN_GEN} ${CMAKE_CURRENT_SOURCE_DIR}/foreign.idl > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/foreign.idl
  COMMENT "fastddsgen tests/nodes/foreign.idl"
  VERBATIM)

# one_cycle_test.cpp: the embedded run and the DDS run report the same cycle results (issue 20 §2; domain 145).
add_executable(nodes_tests nodes_test.cpp one_cycle_test.cpp ${FOREIGN_GEN}/foreign.cxx ${FOREIGN_GEN}/foreignPubSubTypes.cxx)
target_include_directories(nodes_tests SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_include_directories(nodes_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/nodes/src)  # convert.hpp: the wire conversions
target_link_libraries(nodes_tests PRIVATE wpca::robot wpca::nodes wpca::embedded wpca::executor wpca::beliefs wpca::belief_db wpca::dds wpca::wplang GTest::gtest_main)
target_compile_definitions(nodes_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(nodes_tests PROPERTIES LABELS dds DISCOVERY_TIMEOUT 60)

add_test(NAME nodes/processes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/processes_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 141)
set_tests_properties(nodes/processes PROPERTIES LABELS "dds;integration" TIMEOUT 300)

# Fleet sharing over DDS (issue 10): discovery, liveness, ownership, transfers;
# query replies bound to their writer's partition, with and without DDS Security
# (issue 22 §3, query_ownership_test.cpp: domains 188, 189).
add_executable(fleet_tests fleet_test.cpp query_ownership_test.cpp)
find_package(spdlog REQUIRED)  # the compiled library the nodes log with: the test reads their log lines
target_link_libraries(fleet_tests PRIVATE wpca::nodes wpca::dds wpca::belief_db wpca::security spdlog::spdlog GTest::gtest_main)
# A store a real `wpca run` wrote (tests/beliefs/data/README.md).
target_compile_definitions(fleet_tests PRIVATE WPCA_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/beliefs/data")
gtest_discover_tests(fleet_tests PROPERTIES LABELS dds DISCOVERY_TIMEOUT 60)
