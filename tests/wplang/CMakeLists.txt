find_package(GTest REQUIRED)
find_package(fmt REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
include(GoogleTest)

add_executable(wplang_tests
  frontend_test.cpp
  sema_test.cpp
  tree_test.cpp
  points_test.cpp
  bayes_test.cpp
  plan_ir_test.cpp
  limits_test.cpp
  import_test.cpp
  roundtrip_test.cpp
  skill_registry_test.cpp
  skill_manifest_test.cpp)
target_link_libraries(wplang_tests PRIVATE wpca::wplang GTest::gtest_main fmt::fmt wpca::warnings)
target_compile_definitions(wplang_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(wplang_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The committed manifest equals the one generated from the skill registry.
add_dependencies(wplang_tests wpca_skills_manifest)
add_test(NAME skills/manifest_up_to_date
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_skills_manifest.py
          $<TARGET_FILE:wpca_skills_manifest> ${CMAKE_CURRENT_BINARY_DIR}/generated_skills.json
          ${PROJECT_SOURCE_DIR}/wplang/skills.json)
set_tests_properties(skills/manifest_up_to_date PROPERTIES LABELS unit)

# Binding a function whose signature does not match the declaration does not
# compile; the same file with a matching function does (so the failure is the
# static_assert, not something else).
set(bind_check ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR}/wplang/include
    -I${PROJECT_SOURCE_DIR}/core/include
    ${CMAKE_CURRENT_SOURCE_DIR}/bind_mismatch.cpp)
add_test(NAME skills/bind_mismatch_does_not_compile COMMAND ${bind_check})
set_tests_properties(skills/bind_mismatch_does_not_compile PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "does not match the skill's declared signature")
add_test(NAME skills/bind_match_compiles COMMAND ${bind_check} -DWPCA_BIND_MATCHING)
set_tests_properties(skills/bind_match_compiles PROPERTIES LABELS unit)

# Golden files: each case is golden/<category>/<case>.wp beside <case>.expected.
# Re-record after an intended change: WPCA_UPDATE_GOLDEN=1 ctest -L golden
function(wp_golden_test case)
  add_test(NAME golden/${case}
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/golden/run_golden.py
            $<TARGET_FILE:wpc> ${CMAKE_CURRENT_SOURCE_DIR}/golden/${case}.wp)
  set_tests_properties(golden/${case} PROPERTIES LABELS golden)
endfunction()
include(golden/cases.cmake)

# Every example plan file compiles without diagnostics.
foreach(example
    shapes/table_2_1 shapes/pan_tilt_and_arm plans/straight_line plans/drive_square
    plans/straight_line_watching plans/find_world_frame plans/approach_wall robots/symmbot worlds/lab worlds/atrium)
  add_test(NAME examples/${example}
    COMMAND wpc --check ${PROJECT_SOURCE_DIR}/examples/${example}.wp)
  set_tests_properties(examples/${example} PROPERTIES LABELS golden FAIL_REGULAR_EXPRESSION "error|warning")
endforeach()
