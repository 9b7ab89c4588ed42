find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(dds_tests participant_test.cpp)
target_link_libraries(dds_tests PRIVATE wpca::dds GTest::gtest_main wpca::warnings)
gtest_discover_tests(dds_tests PROPERTIES LABELS dds DISCOVERY_TIMEOUT 60)

# DDS Security (issue 11): a fleet made by wpca::security, members in, outsiders out.
add_executable(dds_security_tests security_test.cpp)
# Issue 22 §5: a belief store and query clients refused by DDS Security (domains 195..198).
target_link_libraries(dds_security_tests PRIVATE wpca::dds wpca::security wpca::beliefs_node wpca::query_client wpca::beliefs wpca::belief_db GTest::gtest_main
                      wpca::warnings)
gtest_discover_tests(dds_security_tests PROPERTIES LABELS dds DISCOVERY_TIMEOUT 60)
