# `wpca run` and the brain split over processes (DDS domains 151-154).
add_test(NAME run/brain_processes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/brain_processes_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 151)
set_tests_properties(run/brain_processes PROPERTIES LABELS "dds;integration;e2e" TIMEOUT 300)

# `wpca run` never destroys output, resumes exactly, checks its numbers and exits by how it ended (issue 19; domains 201-203).
add_test(NAME run/run_cli
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 201)
set_tests_properties(run/run_cli PROPERTIES LABELS "dds;integration;e2e" TIMEOUT 400)

# Fleet sharing across processes: the two-robot example, look-alike corners and the Discovery Server (domains 156, 158, 159).
add_test(NAME run/fleet_processes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_processes_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 158)
set_tests_properties(run/fleet_processes PROPERTIES LABELS "dds;integration;e2e" TIMEOUT 400)

# Fleets that survive partitions (issue 11 §3): two robots in network namespaces, the link cut and
# restored mid-exchange, then a restart with beliefs.db (domain 157; needs root, as CI runs).
add_test(NAME run/fleet_partition
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_partition_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR})
set_tests_properties(run/fleet_partition PROPERTIES LABELS "dds;integration" TIMEOUT 400 RUN_SERIAL TRUE)

# DDS Security on the wire (issue 11 §2): a loopback capture with tcpdump finds the beliefs'
# plaintext without --security and none of it with (domains 183, 184; needs root for tcpdump).
add_test(NAME run/fleet_wire
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_wire_test.sh $<TARGET_FILE:wpca> $<TARGET_FILE:sharing_make_fleet_db>)
set_tests_properties(run/fleet_wire PROPERTIES LABELS "dds;integration" TIMEOUT 300 RUN_SERIAL TRUE)

# The two-robot example with DDS Security on (issue 11; domain 185).
add_test(NAME run/fleet_secure_example
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_secure_example_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 185)
set_tests_properties(run/fleet_secure_example PROPERTIES LABELS "dds;integration;e2e" TIMEOUT 400)
