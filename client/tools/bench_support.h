// Copyright 2026 The Lunar Lander Service Authors.
//
// Pieces the benchmark subcommands of lander-client share (bench, fairness): a cheap
// deterministic action stream, one step of a VectorEnv with it, and latency percentiles.
//
// Thread-safety: none of these types is shared between threads; use one per thread.

#ifndef LANDER_CLIENT_TOOLS_BENCH_SUPPORT_H_
#define LANDER_CLIENT_TOOLS_BENCH_SUPPORT_H_

#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "server/sim/status.h"
#include "server/sim/vector_env.h"

namespace lander::bench {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start);
double MicrosSince(Clock::time_point start);

// A cheap deterministic action stream (xorshift64*), so remote and in-process runs step the
// same kind of episodes and action generation costs next to nothing.
class ActionSource {
 public:
  ActionSource(uint64_t seed, int num_envs, bool continuous);

  void Next();
  bool continuous() const { return continuous_; }
  std::span<const int32_t> discrete() const { return discrete_; }
  std::span<const float> floats() const { return floats_; }

 private:
  uint64_t Draw();

  uint64_t state_;
  bool continuous_;
  std::vector<int32_t> discrete_;
  std::vector<float> floats_;
};

// Draws the next actions and steps `env` with them.
Status StepOnce(VectorEnv* env, ActionSource* actions, VectorStep* out);

struct Percentiles {
  size_t n = 0;
  double p50 = 0, p90 = 0, p99 = 0, mean = 0;
};

// Nearest-rank percentiles of `micros` (any unit; the name says what the callers pass).
Percentiles Summarize(std::vector<double> micros);

}  // namespace lander::bench

#endif  // LANDER_CLIENT_TOOLS_BENCH_SUPPORT_H_
