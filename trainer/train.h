// Copyright 2026 The Lunar Lander Service Authors.
//
// The training loop behind `lander-train train`: builds (or restores) the preset's algorithm,
// makes the envs, iterates until the budget is spent, the task is solved or a stop is
// requested, and keeps the history, metrics, log lines and checkpoints.
//
// Faults: an env error that a restart can cure (see IsRetryable) drops the iteration in
// progress (its steps and episodes are not counted), logs one line, bumps
// lander_trainer_env_failures_total, and re-makes the envs with exponential backoff (0.1 s
// doubling to 5 s) for up to retry_timeout_seconds. A stop request (Ctrl-C) is honoured
// between iterations and during backoff: the loop then saves a checkpoint and returns OK with
// `interrupted` set.
//
// Thread-safety: Train runs on the calling thread; `stop` may be set from a signal handler.

#ifndef LANDER_TRAINER_TRAIN_H_
#define LANDER_TRAINER_TRAIN_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <string>

#include "server/sim/lunar_lander_spec.h"
#include "trainer/article.h"
#include "trainer/envs.h"
#include "trainer/history.h"
#include "trainer/metrics.h"
#include "trainer/ppo.h"

namespace lander::trainer {

inline constexpr char kPresetFast[] = "fast";
inline constexpr char kPresetArticle[] = "article";
inline constexpr char kCheckpointFileName[] = "checkpoint.bin";

struct TrainOptions {
  std::string preset = kPresetFast;
  PpoConfig fast;
  ArticleConfig article;
  EnvOptions env;
  uint64_t seed = 1;
  // Budgets; < 0 takes the preset's default (fast: 1,000,000 steps and no episode cap;
  // article: 3,000 episodes and no step cap), 0 means no cap.
  int64_t max_env_steps = -1;
  int64_t max_episodes = -1;
  // Stop once the mean of the last 100 returns reaches the threshold (fast: >=, article: >,
  // as the article wrote it); at least 100 episodes must have finished.
  bool stop_when_solved = true;
  double solved_threshold = kRewardThreshold;
  // Checkpoint, CSVs and plot go here; empty writes nothing.
  std::string output_dir;
  // Continue from this checkpoint: the preset, its settings, env options and seed come from
  // it; budgets count the whole run, resumed part included.
  std::string resume_from;
  int checkpoint_every = 25;  // iterations (updates) between checkpoints; 0 = only at the end
  int log_every = -1;         // episodes between "Epoch: ..." lines; < 0: 10 article, 100 fast
  double progress_every_seconds = 2.0;  // 0 = a progress line after every iteration
  bool plot = true;
  double retry_timeout_seconds = 300;
  std::ostream* out = nullptr;  // progress and epoch lines; null = std::cout
};

struct TrainResult {
  bool solved = false;
  bool interrupted = false;
  int64_t env_steps = 0;
  int64_t episodes = 0;
  int64_t updates = 0;
  int64_t env_failures = 0;
  int64_t solved_at_episode = 0;  // 0 unless solved
  int64_t solved_at_env_steps = 0;
  double wall_seconds = 0;  // this process's share of the run
  double mean100 = 0;
  std::string checkpoint_path;  // empty if nothing was written
  History history;
};

// INVALID_ARGUMENT for bad options. Env errors that cannot be retried, or that outlast the
// retry timeout, are returned after a checkpoint has been saved.
Status Train(const TrainOptions& options, EnvFactory* envs, TrainerMetrics* metrics,
             const std::atomic<bool>* stop, TrainResult* result);

// The settings a checkpoint was trained with (preset, preset settings, env options, seed),
// for `--resume` and `eval`. Errors as ReadCheckpoint, or DATA_LOSS for a bad header.
Status SettingsFromCheckpoint(const Checkpoint& checkpoint, TrainOptions* options);

nlohmann::json EnvOptionsToJson(const EnvOptions& options);
EnvOptions EnvOptionsFromJson(const nlohmann::json& j);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_TRAIN_H_
