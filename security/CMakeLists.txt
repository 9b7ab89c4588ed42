find_package(OpenSSL REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The fleet's PKI for DDS Security (issue 11), no DDS (the Fast DDS adapter
# turns member_files() into file:// properties): the fleet CA, its CRL, the
# signed governance and each member's certificate, key and signed permissions.
# OpenSSL and nlohmann-json stay PRIVATE: fleet_pki.hpp includes neither.
# The DDS-Security XML lives in templates/*.xml; it is compiled in through a
# source generated in the build tree (CMake re-runs when a template changes).
set(WPCA_SECURITY_TEMPLATES governance permissions robot_publish client_publish subscribe)
foreach(name IN LISTS WPCA_SECURITY_TEMPLATES)
  string(TOUPPER "WPCA_${name}_XML" var)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/templates/${name}.xml" ${var})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/templates/${name}.xml")
endforeach()
configure_file(src/xml_templates.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/generated/xml_templates.cpp" @ONLY)

add_library(wpca_security
  src/fleet_pki.cpp src/crypto.cpp src/documents.cpp src/fleet_folder.cpp src/registry.cpp src/issuing.cpp
  src/utc_time.cpp src/verifying.cpp "${CMAKE_CURRENT_BINARY_DIR}/generated/xml_templates.cpp")
add_library(wpca::security ALIAS wpca_security)
target_compile_features(wpca_security PUBLIC cxx_std_20)
target_include_directories(wpca_security
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(wpca_security
  PUBLIC wpca::core
  PRIVATE OpenSSL::Crypto fmt::fmt nlohmann_json::nlohmann_json $<BUILD_INTERFACE:wpca::warnings>)
