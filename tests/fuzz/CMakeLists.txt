# libFuzzer targets (LANDER_BUILD_FUZZERS=ON, clang). Each fuzz_<name> reads its seed corpus
# from corpus/<name>/ and is registered as a ctest test (label fuzz) that runs it through
# scripts/fuzz.sh for LANDER_FUZZ_SECONDS (default 30) and fails on any crash or sanitizer
# report. The corpus files double as regression inputs: every run executes them first.
if(NOT LANDER_BUILD_FUZZERS)
  return()
endif()

set(LANDER_FUZZ_SECONDS_DEFAULT 30)
if(DEFINED ENV{LANDER_FUZZ_SECONDS})
  set(LANDER_FUZZ_SECONDS_DEFAULT $ENV{LANDER_FUZZ_SECONDS})
endif()

# lander_fuzz_target(<name> <sources> LIBS <libs>): fuzz_<name>, and its ctest test.
function(lander_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${name} ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${name}
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --no-build --build ${CMAKE_BINARY_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/work ${name})
  # The run time is read from the environment when the test runs; the timeout leaves room
  # for the configure-time value (or its default) plus sanitizer start-up.
  math(EXPR timeout "${LANDER_FUZZ_SECONDS_DEFAULT} * 2 + 300")
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endfunction()

lander_fuzz_target(request_runner SOURCES fuzz_request_runner.cc LIBS lander_service)
lander_fuzz_target(vector_env SOURCES fuzz_vector_env.cc LIBS lander_sim)
lander_fuzz_target(checkpoint SOURCES fuzz_checkpoint.cc LIBS lander_trainer)
lander_fuzz_target(replay SOURCES fuzz_replay.cc LIBS lander_sim_tools)
# The --auth-tokens parser arrives with the TLS/token work; its target follows it.
if(EXISTS ${PROJECT_SOURCE_DIR}/server/auth/token_file.h)
  lander_fuzz_target(token_file SOURCES fuzz_token_file.cc LIBS lander_service)
endif()
