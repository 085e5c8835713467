# The scripts' own logic: scripts/headline_table.py, which turns the benchmarks' outputs into
# the README's headline table (fixture outputs, plus the real output of lander-sim and the
# learner bench where they are built).
find_program(LANDER_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LANDER_PYTHON3 python3)
set(headline_env "LANDER_HEADLINE_TABLE=${PROJECT_SOURCE_DIR}/scripts/headline_table.py"
    "LANDER_SIM_BINARY=$<TARGET_FILE:lander-sim>")
if(TARGET learner_bench)
  list(APPEND headline_env "LANDER_LEARNER_BENCH=$<TARGET_FILE:learner_bench>")
endif()
add_test(NAME headline_table_test
  COMMAND ${LANDER_PYTHON3} -m unittest -v headline_table_test
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(headline_table_test PROPERTIES
  LABELS unit TIMEOUT 120 ENVIRONMENT "${headline_env}")
