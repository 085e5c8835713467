# The Python client package (python/lander_client): built into the build tree by its own
# setup.py (which generates lander_pb2.py from proto/ with protoc), then tested against real
# lander-server processes with Debian's /usr/bin/python3 (python3-grpcio lives there; the
# python3 on PATH may be another one).
find_program(LANDER_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LANDER_PYTHON3 python3)

set(py_lib ${CMAKE_CURRENT_BINARY_DIR}/lib)
file(GLOB py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lander_client/*.py)
list(FILTER py_sources EXCLUDE REGEX "lander_pb2\\.py$")
set(py_stamp ${CMAKE_CURRENT_BINARY_DIR}/lander_client.stamp)
add_custom_command(OUTPUT ${py_stamp}
  COMMAND ${CMAKE_COMMAND} -E env PROTOC=$<TARGET_FILE:protobuf::protoc>
          LANDER_PROTO_DIR=${PROJECT_SOURCE_DIR}/proto
          ${LANDER_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/setup.py -q build_py --build-lib ${py_lib}
  COMMAND ${CMAKE_COMMAND} -E touch ${py_stamp}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS ${py_sources} ${CMAKE_CURRENT_SOURCE_DIR}/setup.py ${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml
          ${PROJECT_SOURCE_DIR}/proto/lander/v1/lander.proto
  COMMENT "Building the lander_client Python package into the build tree"
  VERBATIM)
add_custom_target(lander_python_package ALL DEPENDS ${py_stamp})

# The in-process reference the bit-identity test compares the remote envs with.
add_executable(lander_local_trajectory tests/local_trajectory.cc)
target_link_libraries(lander_local_trajectory PRIVATE lander_sim)

set(py_env
  "PYTHONPATH=${py_lib}:${CMAKE_CURRENT_SOURCE_DIR}/tests"
  "LANDER_SERVER_BINARY=$<TARGET_FILE:lander-server>"
  "LANDER_SIM_BINARY=$<TARGET_FILE:lander-sim>"
  "LANDER_CLIENT_BINARY=$<TARGET_FILE:lander-client>"
  "LANDER_TRAJECTORY_BINARY=$<TARGET_FILE:lander_local_trajectory>"
  "LANDER_TEST_DATA=${PROJECT_SOURCE_DIR}/tests/data"
  "LANDER_PYTHON_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}"
  "PROTOC=$<TARGET_FILE:protobuf::protoc>")
file(GLOB py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
foreach(test_file ${py_tests})
  get_filename_component(module ${test_file} NAME_WE)
  add_test(NAME python_${module}
    COMMAND ${LANDER_PYTHON3} -m unittest -v ${module}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_${module} PROPERTIES
    LABELS integration TIMEOUT 300 ENVIRONMENT "${py_env}")
endforeach()
