# The query clients (examples/clients) against a store: fake_store until the
# real belief store lands, then STORE_CMD names it (clients_test.sh).
add_executable(fake_store fake_store.cpp)
target_link_libraries(fake_store PRIVATE wpca::idl wpca::warnings)
target_compile_definitions(fake_store PRIVATE WPCA_QOS_FILE="${PROJECT_SOURCE_DIR}/config/wpca_qos.xml")
set_target_properties(fake_store PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Domain 91 is this test's own (DESIGN.md §3: parallel tests never share one).
add_test(NAME clients/query_fastdds_and_cyclone
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/clients_test.sh
    $<TARGET_FILE:wpca_query_fastdds> $<TARGET_FILE:wpca_query_cyclone>)
set_tests_properties(clients/query_fastdds_and_cyclone PROPERTIES LABELS integration TIMEOUT 120
  ENVIRONMENT "WPCA_TEST_DOMAIN=91;FAKE_STORE=$<TARGET_FILE:fake_store>;WPCA_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
