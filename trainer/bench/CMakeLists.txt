# Benchmark programs and scripts of the trainer (they print figures; see docs/trainer.md,
# "Benchmarks").
add_executable(learner_bench learner_bench.cc)
target_link_libraries(learner_bench PRIVATE lander_trainer CLI11::CLI11)
