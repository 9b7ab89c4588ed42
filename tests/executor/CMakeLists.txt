find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(executor_tests executor_test.cpp plan_structure_test.cpp)
target_link_libraries(executor_tests PRIVATE wpca::executor wpca::embedded wpca::beliefs wpca::robot_sim wpca::motion GTest::gtest_main wpca::warnings)
target_compile_definitions(executor_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(executor_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(brain_e2e_tests brain_e2e_test.cpp)
target_link_libraries(brain_e2e_tests PRIVATE wpca::robot wpca::mapping wpca::executor wpca::embedded wpca::beliefs wpca::robot_sim wpca::motion wpca::sensor GTest::gtest_main wpca::warnings)
target_compile_definitions(brain_e2e_tests PRIVATE WPCA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(brain_e2e_tests PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 60)

# The standard skills over a hand-made SkillContext (services/executor/src/context.hpp).
add_executable(executor_skills_tests skills_test.cpp floor_mapping_test.cpp)
target_include_directories(executor_skills_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/executor/src)
target_link_libraries(executor_skills_tests PRIVATE wpca::executor wpca::beliefs GTest::gtest_main wpca::warnings)
gtest_discover_tests(executor_skills_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
