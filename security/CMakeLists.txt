find_package(OpenSSL REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The fleet's PKI for DDS Security (issue 11), no DDS (the Fast DDS adapter
# turns member_files() into file:// properties): the fleet CA, its CRL, the
# signed governance and each member's certificate, key and signed permissions.
# OpenSSL and nlohmann-json stay PRIVATE: fleet_pki.hpp includes neither.
add_library(wpca_security src/fleet_pki.cpp)
add_library(wpca::security ALIAS wpca_security)
target_compile_features(wpca_security PUBLIC cxx_std_20)
target_include_directories(wpca_security PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_security
  PUBLIC wpca::core
  PRIVATE OpenSSL::Crypto fmt::fmt nlohmann_json::nlohmann_json $<BUILD_INTERFACE:wpca::warnings>)
