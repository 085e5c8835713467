// Copyright 2026 The Lunar Lander Service Authors.
//
// Algorithm is what the training loop drives: a PPO variant that collects experience from a
// VectorEnv and updates its ActorCritic, one iteration at a time (a fixed-length rollout for
// the `fast` preset, one episode for the `article` preset). The loop owns the envs, budgets,
// logging, metrics, checkpoint files and fault recovery; the algorithm owns the networks,
// optimisers, RNG and the partial data of the iteration in progress.
//
// Thread-safety: none; one training thread.

#ifndef LANDER_TRAINER_ALGORITHM_H_
#define LANDER_TRAINER_ALGORITHM_H_

#include <cstdint>
#include <vector>

#include "server/sim/status.h"
#include "server/sim/vector_env.h"
#include "trainer/checkpoint.h"
#include "trainer/policy.h"

namespace lander::trainer {

struct FinishedEpisode {
  double episode_return = 0;
  int length = 0;
  int64_t iteration_steps = 0;  // env steps into the iteration (all envs) when it ended
};

// Means over the minibatch steps of one update.
struct UpdateStats {
  double policy_loss = 0;
  double value_loss = 0;
  double entropy = 0;
  double approx_kl = 0;
  double clip_fraction = 0;
  double explained_variance = 0;
  double learning_rate = 0;
  double grad_norm = 0;  // before clipping
  // The entropy coefficient of the update (in memory only: not in updates.csv or checkpoints).
  double entropy_coef = 0;

  // Turns the per-step sums of the losses, entropy, KL, clip fraction and gradient norm into
  // means over `steps` optimiser steps (explained variance and learning rate are per update).
  void AverageOver(double steps) {
    policy_loss /= steps;
    value_loss /= steps;
    entropy /= steps;
    approx_kl /= steps;
    clip_fraction /= steps;
    grad_norm /= steps;
  }
};

struct IterationResult {
  int64_t env_steps = 0;                  // env steps taken in this iteration (all envs)
  std::vector<FinishedEpisode> episodes;  // in the order they finished
  bool updated = false;
  UpdateStats update;
};

// Sums rewards per env and reports the episodes that end.
class EpisodeTracker {
 public:
  void Reset(int num_envs) {
    returns_.assign(num_envs, 0.0);
    lengths_.assign(num_envs, 0);
  }
  // `iteration_steps`: env steps into the iteration, this step included.
  void Observe(const VectorStep& step, int64_t iteration_steps,
               std::vector<FinishedEpisode>* finished) {
    for (int e = 0; e < step.num_envs(); ++e) {
      returns_[e] += step.rewards[e];
      ++lengths_[e];
      if (step.terminated[e] || step.truncated[e]) {
        finished->push_back({returns_[e], lengths_[e], iteration_steps});
        returns_[e] = 0;
        lengths_[e] = 0;
      }
    }
  }

 private:
  std::vector<double> returns_;
  std::vector<int> lengths_;
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  virtual int num_envs() const = 0;
  virtual ActorCritic& agent() = 0;

  // Starts collecting from `first` (the observations of freshly made and reset envs), dropping
  // whatever the iteration in progress had collected.
  virtual void Begin(const VectorStep& first) = 0;

  // One iteration: collect, then update. An env error is returned as is; the iteration's data
  // is then incomplete and the caller must make new envs and call Begin before going on.
  virtual Status Iterate(VectorEnv* env, IterationResult* out) = 0;

  // Share of the training budget used so far, in [0, 1] (drives learning-rate annealing).
  virtual void set_progress(double fraction) = 0;
  // Share of the selection phase (after the solve) done so far, in [0, 1]; < 0 outside the
  // phase: before the solve, or in a run without one (drives the fast preset's entropy
  // schedule and rollout length, PpoConfig::selection_entropy_coef and
  // selection_rollout_steps).
  virtual void set_selection_progress(double fraction) = 0;

  // Networks, optimiser moments, RNG and counters into / out of a checkpoint.
  virtual void Save(Checkpoint* checkpoint) = 0;
  virtual Status Restore(const Checkpoint& checkpoint) = 0;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_ALGORITHM_H_
