# `wpca run` and the brain split over processes (DDS domains 151-154).
add_test(NAME run/brain_processes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/brain_processes_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 151)
set_tests_properties(run/brain_processes PROPERTIES LABELS "dds;integration;e2e" TIMEOUT 300)

# Fleet sharing across processes: the two-robot example, look-alike corners and the Discovery Server (domains 156, 158, 159).
add_test(NAME run/fleet_processes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_processes_test.sh $<TARGET_FILE:wpca> ${PROJECT_SOURCE_DIR} 158)
set_tests_properties(run/fleet_processes PROPERTIES LABELS "dds;integration;e2e" TIMEOUT 400)
