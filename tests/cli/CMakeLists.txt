# Command-line refusals: each binary's every flag given an impossible value must be refused
# with a non-zero exit and a message naming the flag, without a hang or a crash
# (check_refusals.sh; one table of cases per binary).
set(refusal_binaries lander-server lander-client lander-train lander-sim lander-gif-frame
                     lander_resume_bench)
if(TARGET learner_bench)  # a benchmark program: only with LANDER_BUILD_BENCHMARKS
  list(APPEND refusal_binaries learner_bench)
endif()
foreach(binary ${refusal_binaries})
  add_test(NAME cli_refusals_${binary}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_refusals.sh $<TARGET_FILE:${binary}>
            ${CMAKE_CURRENT_SOURCE_DIR}/${binary}.refusals)
  set_tests_properties(cli_refusals_${binary} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()
