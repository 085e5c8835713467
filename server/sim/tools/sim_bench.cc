// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/tools/sim_bench.h"

#include <chrono>
#include <thread>
#include <vector>

#include "server/sim/lunar_lander.h"
#include "server/sim/numpy_random.h"

namespace lander {
namespace {

using Clock = std::chrono::steady_clock;

// Random actions are drawn up front so that the loop does not pay for the policy.
std::vector<int> ActionTable(uint64_t seed) {
  NumpyGenerator rng(seed);
  std::vector<int> table(4096);
  for (int& a : table) a = static_cast<int>(rng.Integers(0, kNumDiscreteActions));
  return table;
}

// Runs `steps` env steps with random actions from a fixed seed (so every run is the same
// workload) and returns the wall time. With `physics` set, it also receives the time spent in
// b2World::Step.
double RunEnvSteps(int64_t steps, uint64_t seed, std::chrono::nanoseconds* physics) {
  const std::vector<int> actions = ActionTable(seed + 1000);
  LunarLander env(EnvOptions{});
  env.set_physics_timer(physics);
  const Clock::time_point start = Clock::now();
  env.Reset(seed);
  StepResult r;
  for (int64_t k = 0; k < steps; ++k) {
    (void)env.StepDiscrete(actions[k & 4095], &r);
    if (r.terminated || r.truncated) env.Reset();
  }
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Steps that take about `seconds` on one thread.
int64_t CalibrateSteps(double seconds) {
  int64_t steps = 2000;
  const double t = RunEnvSteps(steps, 1, nullptr);
  return std::max<int64_t>(steps, static_cast<int64_t>(steps * seconds / t));
}

}  // namespace

SimBenchResult RunSimBench(double seconds, int threads) {
  SimBenchResult result;
  result.threads = threads;
  const int64_t steps = CalibrateSteps(seconds);

  std::chrono::nanoseconds physics{0};
  (void)RunEnvSteps(steps, 1, &physics);
  result.world_steps_per_second =
      static_cast<double>(steps) / std::chrono::duration<double>(physics).count();
  result.env_steps_per_second = static_cast<double>(steps) / RunEnvSteps(steps, 1, nullptr);

  std::vector<std::thread> workers;
  std::vector<double> rates(threads);
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back(
        [&, t] { rates[t] = static_cast<double>(steps) / RunEnvSteps(steps, 1, nullptr); });
  }
  for (std::thread& t : workers) t.join();
  for (double r : rates) result.threaded_steps_per_second += r;
  return result;
}

}  // namespace lander
