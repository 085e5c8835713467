// Copyright 2026 The Lunar Lander Service Authors.
//
// In-process throughput of the simulator, for `lander-sim bench`:
//  (a) the bare Box2D world step of a lander world at the env's solver iterations (180, 60):
//      the time spent inside b2World::Step alone, measured over exactly the workload of (b) —
//      the physical floor of this design;
//  (b) the full env step (RNG draws, engines, observation, reward, time limit, resets) with
//      random discrete actions;
//  (c) (b) on `threads` threads at once, one env per thread.

#ifndef LANDER_SIM_TOOLS_SIM_BENCH_H_
#define LANDER_SIM_TOOLS_SIM_BENCH_H_

namespace lander {

struct SimBenchResult {
  double world_steps_per_second = 0;     // (a)
  double env_steps_per_second = 0;       // (b)
  double threaded_steps_per_second = 0;  // (c), all threads together
  int threads = 0;
};

SimBenchResult RunSimBench(double seconds_per_measurement, int threads);

}  // namespace lander

#endif  // LANDER_SIM_TOOLS_SIM_BENCH_H_
