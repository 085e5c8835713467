# The client's journal, against hand-made replies (no server).
add_executable(client_unit_tests journal_test.cc)
target_link_libraries(client_unit_tests PRIVATE lander_client GTest::gtest_main)
gtest_discover_tests(client_unit_tests PROPERTIES LABELS unit)

# Client integration tests: RemoteVectorEnv, LanderClient and lander-client against real
# lander-server processes on loopback (tests/support), plus an independent Python client.
if(NOT TARGET lander-server OR NOT EXISTS ${PROJECT_SOURCE_DIR}/tests/support/CMakeLists.txt)
  message(WARNING "tests/client: lander-server or tests/support missing; client tests not built")
  return()
endif()

add_executable(client_tests remote_vector_env_test.cc resume_test.cc cli_test.cc channel_test.cc)
target_link_libraries(client_tests PRIVATE lander_client lander_test_support
                                           nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(client_tests
  PRIVATE LANDER_CLIENT_BINARY="$<TARGET_FILE:lander-client>"
          LANDER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(client_tests lander-client lander-server)
gtest_discover_tests(client_tests PROPERTIES LABELS integration TIMEOUT 120)

# The Python client: stubs generated into the build tree by protoc and grpc_python_plugin.
# Debian's python3-grpcio lives in /usr/bin/python3, which may not be the python3 on PATH.
find_program(LANDER_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LANDER_PYTHON3 python3)
set(py_out ${CMAKE_CURRENT_BINARY_DIR}/python_stubs)
set(lander_proto_dir ${PROJECT_SOURCE_DIR}/proto)
set(health_proto_dir ${PROJECT_SOURCE_DIR}/client/proto/grpc/health/v1)
set(py_stubs
  ${py_out}/lander/v1/lander_pb2.py ${py_out}/lander/v1/lander_pb2_grpc.py
  ${py_out}/health_pb2.py ${py_out}/health_pb2_grpc.py)
add_custom_command(OUTPUT ${py_stubs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${py_out}
  COMMAND protobuf::protoc -I ${lander_proto_dir} --python_out=${py_out} --grpc_out=${py_out}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_python_plugin>
          ${lander_proto_dir}/lander/v1/lander.proto
  # Top-level module: a grpc/ folder on sys.path would hide the grpc package.
  COMMAND protobuf::protoc -I ${health_proto_dir} --python_out=${py_out} --grpc_out=${py_out}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_python_plugin>
          ${health_proto_dir}/health.proto
  DEPENDS ${lander_proto_dir}/lander/v1/lander.proto ${health_proto_dir}/health.proto
  COMMENT "Generating Python stubs for the independent client test"
  VERBATIM)
add_custom_target(lander_python_stubs ALL DEPENDS ${py_stubs})
add_test(NAME client_python_test
  COMMAND ${LANDER_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py)
set_tests_properties(client_python_test PROPERTIES
  LABELS integration
  TIMEOUT 120
  ENVIRONMENT "PYTHONPATH=${py_out};LANDER_SERVER_BINARY=$<TARGET_FILE:lander-server>")
