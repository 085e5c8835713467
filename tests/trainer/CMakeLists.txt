# Trainer tests: finite-difference gradient checks of every layer and loss, PPO pieces, the
# checkpoint format, metrics, and short training runs.
add_executable(trainer_nn_test nn_test.cc)
target_link_libraries(trainer_nn_test PRIVATE lander_nn GTest::gtest_main)
gtest_discover_tests(trainer_nn_test PROPERTIES LABELS unit)
