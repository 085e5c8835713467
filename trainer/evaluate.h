// Copyright 2026 The Lunar Lander Service Authors.
//
// `lander-train eval`: runs a checkpoint's actor in eval mode (dropout off) on one env for a
// number of episodes and prints "Test Episode i, Total Reward: x" for each, then a summary.
// Actions are sampled from the policy as the article does, or its mode with `deterministic`.
//
// Thread-safety: runs on the calling thread.

#ifndef LANDER_TRAINER_EVALUATE_H_
#define LANDER_TRAINER_EVALUATE_H_

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "server/sim/status.h"
#include "trainer/envs.h"

namespace lander::trainer {

struct EvalOptions {
  std::string checkpoint;
  int episodes = 10;
  bool deterministic = false;
  // The env's first reset uses this seed and later episodes carry on its stream; the
  // default keeps clear of the seeds training runs start from. Also seeds action sampling.
  uint64_t seed = 10000;
  // Non-empty: an animated GIF of the first episodes goes there (render::ReplayRecorder: an
  // in-process replay of the env's seed and actions, checked against every observation).
  std::string record;
  std::ostream* out = nullptr;  // null = std::cout
};

struct EvalResult {
  std::vector<double> returns;
  double mean = 0;
  double stddev = 0;
  double min = 0;
  double max = 0;
};

// Errors of ReadCheckpoint and of the env (not retried).
Status Evaluate(const EvalOptions& options, EnvFactory* envs, EvalResult* result);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_EVALUATE_H_
