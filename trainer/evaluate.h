// Copyright 2026 The Lunar Lander Service Authors.
//
// Running a policy without learning from it. Evaluate is `lander-train eval`: a checkpoint's
// actor in eval mode (dropout off) on one env for a number of episodes, printing "Test Episode
// i, Total Reward: x" for each, then a summary; actions are sampled from the policy as the
// article does, or its mode with `deterministic`. Validate is what training uses to pick the
// policy it keeps: one episode on each env of a vector (deterministic or sampled), always on
// the same seeds and, when sampled, with the same sampling stream.
//
// Thread-safety: both run on the calling thread.

#ifndef LANDER_TRAINER_EVALUATE_H_
#define LANDER_TRAINER_EVALUATE_H_

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "server/sim/status.h"
#include "trainer/checkpoint.h"
#include "trainer/envs.h"
#include "trainer/policy.h"

namespace lander::trainer {

struct TrainOptions;

struct EvalOptions {
  std::string checkpoint;
  int episodes = 10;
  bool deterministic = false;
  // Samples at this temperature (ActionChoice); < 0 takes the checkpoint's: the fast preset's
  // eval_temperature, 1 for the article preset and for checkpoints older than the setting.
  double temperature = -1;
  // The env's first reset uses this seed and later episodes carry on its stream; the
  // default keeps clear of the seeds training runs start from. Also seeds action sampling.
  uint64_t seed = 10000;
  // Non-empty: an animated GIF of the first episodes goes there (render::ReplayRecorder: an
  // in-process replay of the env's seed and actions, checked against every observation).
  // The initialiser lets designated initialisers omit it (GCC's -Wmissing-field-initializers).
  std::string record{};
  // Print only the summary line, not one "Test Episode" line per episode.
  bool summary_only = false;
  std::ostream* out = nullptr;  // null = std::cout
};

struct ReturnStats {
  double mean = 0;
  double stddev = 0;  // population
  double min = 0;
  double max = 0;
};

// REQUIRES: !returns.empty().
ReturnStats SummarizeReturns(const std::vector<double>& returns);

struct EvalResult : ReturnStats {
  std::vector<double> returns;
};

// Errors of ReadCheckpoint and of the env (not retried).
Status Evaluate(const EvalOptions& options, EnvFactory* envs, EvalResult* result);

// The summary line of `eval`, e.g. "Mean reward over 100 stochastic episodes: 262.10 +- 20.31
// (min 150.20, max 300.12, 97 of 100 >= 200)": the mode, the stats, and how many episodes
// reached the solve threshold. Sampled at another temperature than 1, the mode says so:
// "100 stochastic episodes (temperature 0.5): ...". REQUIRES: !returns.empty().
std::string EvalSummaryLine(const std::vector<double>& returns, const ActionChoice& choice);

// The temperature `eval` samples a checkpoint with these settings at, unless told otherwise.
double CheckpointEvalTemperature(const TrainOptions& settings);

struct ValidationResult : ReturnStats {
  int64_t env_steps = 0;  // all envs, including those stepped after their episode had ended
  int landed = 0;         // episodes with a return >= kRewardThreshold
};

// Resets `env` (env i with seed + i) and runs `agent`'s policy, its most likely action if
// `deterministic`, else a sample at temperature 1 from a generator seeded with `seed`, until every
// env has finished its share of `episodes` (env i plays episodes / n, one more if i < episodes % n,
// for n = num_envs(); later episodes carry on the env's stream); the result is over those
// episodes. Reusing the seeds makes successive policies meet the same landers (and the same
// sampling noise), so their scores differ by the policy rather than by the draw. `env` must be
// in SAME_STEP autoreset mode. Errors are the env's. Touches no state of the agent but its
// networks' activations. REQUIRES: episodes >= num_envs().
Status Validate(ActorCritic& agent, uint64_t seed, bool deterministic, int episodes, VectorEnv* env,
                ValidationResult* result);

// The networks of checkpoint `checkpoint` (read from `path`, which only names it in errors):
// DATA_LOSS if it has no buildable network description or its tensors do not read back.
Status LoadAgent(const Checkpoint& checkpoint, const std::string& path,
                 std::unique_ptr<ActorCritic>* agent);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_EVALUATE_H_
