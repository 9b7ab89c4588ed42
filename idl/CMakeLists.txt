# The DDS contract (DESIGN.md §3): wpca.idl -> C++ by fastddsgen at build
# time, into the build tree only. Fast DDS headers stay behind this target and
# the adapters in services/*/node; the plain libraries never see them.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(WPCA_IDL ${CMAKE_CURRENT_SOURCE_DIR}/wpca.idl)
set(WPCA_IDL_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen/wpca/msg)
set(WPCA_IDL_SOURCES ${WPCA_IDL_GEN}/wpca.cxx ${WPCA_IDL_GEN}/wpcaPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${WPCA_IDL_SOURCES} ${WPCA_IDL_GEN}/wpca.h ${WPCA_IDL_GEN}/wpcaPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${WPCA_IDL_GEN}
  COMMAND ${FASTDDSGEN} -replace -d ${WPCA_IDL_GEN} ${WPCA_IDL} > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log
  DEPENDS ${WPCA_IDL}
  COMMENT "fastddsgen idl/wpca.idl"
  VERBATIM)

# Generated code: no project warnings (it is not ours to fix).
add_library(wpca_idl ${WPCA_IDL_SOURCES})
add_library(wpca::idl ALIAS wpca_idl)
target_include_directories(wpca_idl SYSTEM PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen>)
# wpca/dds/topics.hpp: topic names, type names and QoS profiles (plain constants).
target_include_directories(wpca_idl PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_idl PUBLIC fastrtps fastcdr)
set_target_properties(wpca_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The participant with WPCA's QoS profiles, and the topic table. The profile
# file is copied beside the binaries: load_qos_profiles() finds it there.
find_package(fmt REQUIRED)
add_library(wpca_dds src/participant.cpp)
add_library(wpca::dds ALIAS wpca_dds)
target_include_directories(wpca_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_dds PUBLIC wpca::idl wpca::core PRIVATE fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
configure_file(${PROJECT_SOURCE_DIR}/config/wpca_qos.xml ${CMAKE_BINARY_DIR}/share/wpca/wpca_qos.xml COPYONLY)
