# The query clients (examples/clients) against the live belief store:
# `wpca replay` of simulated lab frames, answering queries until SIGINT.
# Domain 91 is this test's own (DESIGN.md §3: parallel tests never share one).
set(lab_poses --pose 1,1,-45 --pose 1,1,-20 --pose 1,1,-70 --pose 4,3,135)
list(JOIN lab_poses " " lab_poses_text)
add_test(NAME clients/query_fastdds_and_cyclone
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/clients_test.sh
    $<TARGET_FILE:wpca_query_fastdds> $<TARGET_FILE:wpca_query_cyclone>)
set_tests_properties(clients/query_fastdds_and_cyclone PROPERTIES LABELS "integration;dds" TIMEOUT 180
  ENVIRONMENT "WPCA_TEST_DOMAIN=91;STORE_READY=frames replayed;STORE_CMD=$<TARGET_FILE:wpca> replay --world ${PROJECT_SOURCE_DIR}/examples/worlds/lab.wp --seed 3 ${lab_poses_text} --store :memory: --domain {domain}")

# The Fast DDS client in a secure fleet (issue 11): answered with --security, not without (domain 187).
add_test(NAME clients/query_fastdds_secure
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/secure_client_test.sh $<TARGET_FILE:wpca> $<TARGET_FILE:wpca_query_fastdds> ${PROJECT_SOURCE_DIR} 187)
set_tests_properties(clients/query_fastdds_secure PROPERTIES LABELS "integration;dds" TIMEOUT 180)
