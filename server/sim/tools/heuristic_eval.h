// Copyright 2026 The Lunar Lander Service Authors.
//
// Runs Gymnasium's heuristic controller over a range of seeds (one reset(seed) per episode, as
// the reference statistics were recorded) and summarises the returns the way NumPy would
// (population std, linear-interpolation percentiles). Shared by `lander-sim heuristic` and
// the statistical tests.

#ifndef LANDER_SIM_TOOLS_HEURISTIC_EVAL_H_
#define LANDER_SIM_TOOLS_HEURISTIC_EVAL_H_

#include <cstdint>
#include <vector>

#include "server/sim/lunar_lander_spec.h"
#include "server/sim/worker_pool.h"

namespace lander {

struct EpisodeRecord {
  double episode_return = 0.0;
  int length = 0;
};

struct ReturnStats {
  int n = 0;
  double mean = 0, std = 0, median = 0, p10 = 0, frac_ge_200 = 0, mean_length = 0;
};

// One episode per seed in [seed_begin, seed_end), in seed order. `pool` may be null.
// REQUIRES: ValidateOptions(options).ok().
std::vector<EpisodeRecord> RunHeuristicEpisodes(const EnvOptions& options, uint64_t seed_begin,
                                                uint64_t seed_end, WorkerPool* pool);

ReturnStats Summarize(const std::vector<EpisodeRecord>& episodes);

}  // namespace lander

#endif  // LANDER_SIM_TOOLS_HEURISTIC_EVAL_H_
