# Security (docs/security.md). unit: the token-file parser, --listen classification, client
# security options. integration: real lander-server processes with TLS (certificates made by
# scripts/make-test-pki.sh with the openssl CLI), tokens, SIGHUP reloads and the loopback rule,
# and lander-train over TLS with a token.
find_package(OpenSSL REQUIRED)

add_executable(security_unit_tests security_unit_test.cc)
target_link_libraries(security_unit_tests PRIVATE lander_token_file lander_service lander_client
                                                  GTest::gtest_main)
gtest_discover_tests(security_unit_tests PROPERTIES LABELS unit)

if(NOT TARGET lander-server OR NOT TARGET lander-train)
  return()
endif()
add_executable(security_integration_tests security_test.cc)
target_link_libraries(security_integration_tests PRIVATE lander_client lander_token_file
  lander_test_support OpenSSL::Crypto GTest::gtest_main)
target_compile_definitions(security_integration_tests PRIVATE
  LANDER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LANDER_TRAIN_BINARY_PATH="$<TARGET_FILE:lander-train>"
  LANDER_CLIENT_BINARY_PATH="$<TARGET_FILE:lander-client>")
add_dependencies(security_integration_tests lander-server lander-train lander-client)
gtest_discover_tests(security_integration_tests PROPERTIES LABELS integration TIMEOUT 120)
