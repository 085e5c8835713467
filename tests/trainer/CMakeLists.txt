# Trainer tests: finite-difference gradient checks of every layer and loss, PPO pieces, the
# checkpoint format, metrics, and short training runs.
add_executable(trainer_nn_test nn_test.cc)
target_link_libraries(trainer_nn_test PRIVATE lander_nn GTest::gtest_main)
gtest_discover_tests(trainer_nn_test PROPERTIES LABELS unit)

# In-process: scripted envs and the real simulator, tiny budgets (seconds in all).
add_executable(trainer_unit_test
  checkpoint_test.cc
  ppo_flags_test.cc
  ppo_test.cc
  push_test.cc
  rollout_test.cc
  train_test.cc
)
target_link_libraries(trainer_unit_test PRIVATE lander_trainer lander_test_support GTest::gtest_main)
gtest_discover_tests(trainer_unit_test PROPERTIES LABELS unit)

# Against real lander-server processes on loopback (and the lander-train binary), and Debian's
# prometheus-pushgateway for --pushgateway.
add_executable(trainer_e2e_test e2e_test.cc)
target_link_libraries(trainer_e2e_test PRIVATE lander_trainer lander_test_support GTest::gtest_main)
target_compile_definitions(trainer_e2e_test
  PRIVATE LANDER_TRAIN_BINARY_PATH="$<TARGET_FILE:lander-train>"
          LANDER_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LANDER_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(trainer_e2e_test lander-train)
gtest_discover_tests(trainer_e2e_test PROPERTIES LABELS integration)

# The chaos run of docs/reliability.md, bounded for CI: replicas killed and drained under a
# short training run, which must match the undisturbed run byte for byte.
add_test(NAME trainer_chaos_test
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/chaos.sh --build-dir ${CMAKE_BINARY_DIR}
          --out ${CMAKE_CURRENT_BINARY_DIR}/chaos --seed 7 --min-faults 3 --min-interval 0.5
          --max-interval 1.5 --time-limit 240 -- --steps 200000)
set_tests_properties(trainer_chaos_test PROPERTIES LABELS integration TIMEOUT 600
                     RUN_SERIAL TRUE)
