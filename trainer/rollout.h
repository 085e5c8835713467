// Copyright 2026 The Lunar Lander Service Authors.
//
// The arithmetic of a PPO rollout, kept free of networks and envs so it can be checked by
// hand: generalised advantage estimation over T steps of N envs, discounted returns of one
// episode, normalisation, and explained variance.
//
// Thread-safety: plain functions.

#ifndef LANDER_TRAINER_ROLLOUT_H_
#define LANDER_TRAINER_ROLLOUT_H_

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "trainer/nn/types.h"

namespace lander::trainer {

// One rollout of `steps` x `envs` samples; sample t * envs + e is env e at step t.
struct Rollout {
  int steps = 0;
  int envs = 0;
  nn::Matrix<float> observations;  // 8 x samples
  std::vector<int32_t> discrete;   // discrete actions, or empty
  nn::Matrix<float> continuous;    // A x samples raw Gaussian samples, or empty
  std::vector<float> log_probs;    // of the actions under the acting policy
  std::vector<float> values;       // V(s_t) under the acting critic
  std::vector<float> rewards;      // r_t, plus gamma * V(final observation) on truncation
  std::vector<uint8_t> episode_end;
  std::vector<float> advantages;
  std::vector<float> returns;

  int size() const { return steps * envs; }
  void Resize(int steps, int envs, int continuous_dims);  // continuous_dims 0: discrete
};

// Running mean and variance of a stream of numbers, merged batch by batch (Chan et al.), as
// Stable-Baselines3's VecNormalize keeps them.
class RunningMeanStd {
 public:
  void Update(std::span<const double> batch);
  double mean() const { return mean_; }
  double variance() const { return variance_; }
  double count() const { return count_; }
  void Set(double mean, double variance, double count) {
    mean_ = mean;
    variance_ = variance;
    count_ = count;
  }

 private:
  double mean_ = 0;
  double variance_ = 1;
  double count_ = 1e-4;
};

// Scales rewards by the running standard deviation of the discounted return, so that the
// value function learns numbers of order one whatever the reward scale (VecNormalize's
// norm_reward). Per env it tracks the discounted return, reset at episode ends.
class RewardScaler {
 public:
  RewardScaler(int envs, double gamma, double clip = 10.0)
      : gamma_(gamma), clip_(clip), returns_(envs, 0.0) {}
  // Scales rewards[e] in place (env e's reward this step); episode_end[e] resets env e.
  void Scale(std::span<float> rewards, std::span<const uint8_t> episode_end);
  double scale() const;  // the current divisor
  RunningMeanStd& stats() { return stats_; }
  void ResetReturns() { std::fill(returns_.begin(), returns_.end(), 0.0); }

 private:
  double gamma_;
  double clip_;
  std::vector<double> returns_;
  RunningMeanStd stats_;
};

// GAE(lambda) over `steps` x `envs` samples stored at index t * envs + e.
//   rewards:     r_t, already including gamma * V(final observation) where an episode was
//                truncated at t (the bootstrap a time limit needs, unlike a real termination)
//   values:      V(s_t)
//   episode_end: 1 where the episode ended at t (terminated or truncated): nothing after t
//                belongs to it
//   last_values: V(s_T) per env, the observation after the last step
// Writes advantages A_t and returns A_t + V(s_t).
void ComputeGae(int steps, int envs, double gamma, double lambda, std::span<const float> rewards,
                std::span<const float> values, std::span<const uint8_t> episode_end,
                std::span<const float> last_values, std::span<float> advantages,
                std::span<float> returns);

// G_t = r_t + gamma * G_{t+1} over one finished episode (no bootstrap).
void DiscountedReturns(double gamma, std::span<const float> rewards, std::span<float> returns);

// x <- (x - mean) / (std + eps), std with Bessel's correction as torch.std; a single value
// becomes 0.
void Normalize(std::span<float> x, double eps = 1e-8);

// 1 - Var[returns - values] / Var[returns]: 1 is a perfect value function, 0 no better than a
// constant, negative worse. NaN-free: 0 when the returns have no variance.
double ExplainedVariance(std::span<const float> values, std::span<const float> returns);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_ROLLOUT_H_
