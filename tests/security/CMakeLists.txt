find_package(GTest REQUIRED)
find_package(OpenSSL REQUIRED)
include(GoogleTest)

# The fleet PKI (security/fleet_pki.hpp) checked with OpenSSL's own verifier
# (X509_verify_cert, PKCS7_verify as Fast DDS calls it) and, independently,
# with the openssl command (`openssl verify`, `openssl smime -verify`).
add_executable(security_tests fleet_pki_test.cpp)
target_link_libraries(security_tests PRIVATE wpca::security OpenSSL::Crypto GTest::gtest_main wpca::warnings)
gtest_discover_tests(security_tests TEST_PREFIX "security." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# `wpca fleet list --verify` from the command line: exit status, the table, stderr's summary, --json (issue 22 §5; no DDS).
add_test(NAME security/fleet_list_verify
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_list_verify_test.sh $<TARGET_FILE:wpca>)
set_tests_properties(security/fleet_list_verify PROPERTIES LABELS integration TIMEOUT 60)
