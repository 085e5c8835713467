add_executable(sim_tests
  numpy_random_test.cc
  lunar_lander_test.cc
  vector_env_test.cc
  replay_test.cc
  worker_pool_test.cc
  fidelity_test.cc
)
target_link_libraries(sim_tests PRIVATE lander_sim lander_sim_tools nlohmann_json::nlohmann_json
                                        GTest::gtest_main)
target_compile_definitions(sim_tests PRIVATE LANDER_TEST_DATA_DIR="${LANDER_TEST_DATA_DIR}")
gtest_discover_tests(sim_tests TEST_FILTER "-HeuristicStats*" PROPERTIES LABELS unit)

# The heuristic's return statistics over 1000 seeds per variant: a few seconds, but statistical.
add_executable(sim_heuristic_tests heuristic_stats_test.cc)
target_link_libraries(sim_heuristic_tests PRIVATE lander_sim lander_sim_tools
                      nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(sim_heuristic_tests PRIVATE LANDER_TEST_DATA_DIR="${LANDER_TEST_DATA_DIR}")
gtest_discover_tests(sim_heuristic_tests PROPERTIES LABELS slow)
