# The server's tests. unit: in-process (registry, conversions, metrics); integration: a real
# lander-server process on loopback, driven through the generated stubs.
add_library(server_test_util STATIC server_test_util.cc)
target_link_libraries(server_test_util PUBLIC lander_test_support lander_proto lander_sim
  gRPC::grpc++ GTest::gtest)

add_executable(server_unit_tests registry_test.cc proto_convert_test.cc request_runner_test.cc
                                 resume_test.cc
                                 memory_trimmer_test.cc)
target_link_libraries(server_unit_tests PRIVATE lander_service GTest::gtest_main)
gtest_discover_tests(server_unit_tests PROPERTIES LABELS unit)

add_executable(server_integration_tests wire_contract_test.cc lifecycle_test.cc
                                        resume_wire_test.cc)
target_link_libraries(server_integration_tests PRIVATE server_test_util GTest::gtest_main)
gtest_discover_tests(server_integration_tests PROPERTIES LABELS integration TIMEOUT 120)
