# Cyclone DDS in C: idlc generates the C types from idl/wpca.idl at build time,
# into this folder of the build tree (never committed). Not idlc_generate():
# it hands the generated .c to every consumer, which would compile it with the
# project's -Werror; here it is a library of its own, without project warnings.
find_package(CycloneDDS REQUIRED)
find_program(IDLC idlc REQUIRED)

set(WPCA_IDL_C ${CMAKE_CURRENT_BINARY_DIR}/gen)
add_custom_command(
  OUTPUT ${WPCA_IDL_C}/wpca.c ${WPCA_IDL_C}/wpca.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${WPCA_IDL_C}
  COMMAND ${IDLC} -o ${WPCA_IDL_C} ${PROJECT_SOURCE_DIR}/idl/wpca.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/wpca.idl ${IDLC}
  COMMENT "idlc idl/wpca.idl"
  VERBATIM)
add_library(wpca_idl_cyclone STATIC ${WPCA_IDL_C}/wpca.c)
add_library(wpca::idl_cyclone ALIAS wpca_idl_cyclone)
target_include_directories(wpca_idl_cyclone SYSTEM PUBLIC $<BUILD_INTERFACE:${WPCA_IDL_C}>)
target_link_libraries(wpca_idl_cyclone PUBLIC CycloneDDS::ddsc)

add_executable(wpca_query_cyclone wpca_query_cyclone.c)
target_link_libraries(wpca_query_cyclone PRIVATE wpca::idl_cyclone wpca::warnings)
set_target_properties(wpca_query_cyclone PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
