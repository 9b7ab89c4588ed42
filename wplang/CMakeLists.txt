find_package(BISON 3.8 REQUIRED)
find_package(FLEX 2.6 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Generated scanner and parser live in the build tree only.
set(gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${gen})
bison_target(wp_parser src/parser.yy ${gen}/parser.cpp
  DEFINES_FILE ${gen}/parser.hpp
  COMPILE_FLAGS "-Wall -Wno-yacc")
flex_target(wp_lexer src/lexer.ll ${gen}/lexer.cpp)
add_flex_bison_dependency(wp_lexer wp_parser)
set_source_files_properties(${BISON_wp_parser_OUTPUTS} ${FLEX_wp_lexer_OUTPUTS}
  PROPERTIES COMPILE_OPTIONS "-Wno-unused-parameter;-Wno-unused-function;-Wno-sign-compare")

add_library(wpca_wplang
  src/source.cpp
  src/frontend.cpp
  src/ast.cpp
  src/printer.cpp
  src/canonical.cpp
  src/schema.cpp
  src/sema.cpp
  src/sema_wps.cpp
  src/sema_values.cpp
  src/sema_schemas.cpp
  src/sema_plans.cpp
  src/wpcs.cpp
  src/skills.cpp
  src/skill_registry.cpp
  src/tree.cpp
  src/points.cpp
  src/plan_ir.cpp
  src/bayes.cpp
  src/dump.cpp
  src/loader.cpp
  src/compiler.cpp
  ${BISON_wp_parser_OUTPUTS}
  ${FLEX_wp_lexer_OUTPUTS})
add_library(wpca::wplang ALIAS wpca_wplang)
target_compile_features(wpca_wplang PUBLIC cxx_std_20)
target_include_directories(wpca_wplang
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${gen})
target_link_libraries(wpca_wplang
  PUBLIC wpca::core nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt Eigen3::Eigen $<BUILD_INTERFACE:wpca::warnings>)

# The skill manifest the compiler reads by default: wplang/skills.json (kept
# equal to the registry's, see below) beside the binaries, where
# SkillManifest::default_path() looks for it: <bin>/../share/wpca/skills.json.
include(GNUInstallDirs)
configure_file(skills.json ${CMAKE_BINARY_DIR}/share/wpca/skills.json COPYONLY)
install(FILES skills.json DESTINATION ${CMAKE_INSTALL_DATADIR}/wpca)

if(NOT WPCA_FUZZ)
  find_package(CLI11 REQUIRED)
  add_executable(wpc tools/wpc.cpp)
  target_link_libraries(wpc PRIVATE wpca::wplang CLI11::CLI11 fmt::fmt wpca::warnings)
  set_target_properties(wpc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS wpc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

  # The manifest generated from the skill registry (standard_skills.hpp), in
  # the build tree; tests/wplang checks that wplang/skills.json equals it.
  add_executable(wpca_skills_manifest tools/skills_manifest.cpp)
  target_link_libraries(wpca_skills_manifest PRIVATE wpca::wplang wpca::warnings)
  set_target_properties(wpca_skills_manifest PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_custom_command(OUTPUT ${gen}/skills.json
    COMMAND wpca_skills_manifest -o ${gen}/skills.json
    DEPENDS wpca_skills_manifest
    COMMENT "Generating the skill manifest from the skill registry"
    VERBATIM)
  add_custom_target(wpca_skills_json ALL DEPENDS ${gen}/skills.json)
  # After changing standard_skills.hpp: cmake --build build --target update_skills_json
  add_custom_target(update_skills_json
    COMMAND ${CMAKE_COMMAND} -E copy ${gen}/skills.json ${CMAKE_CURRENT_SOURCE_DIR}/skills.json
    DEPENDS ${gen}/skills.json
    COMMENT "Writing wplang/skills.json from the skill registry"
    VERBATIM)
endif()
