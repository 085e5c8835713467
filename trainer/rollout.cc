// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/rollout.h"

#include <cmath>

namespace lander::trainer {

void Rollout::Resize(int new_steps, int new_envs, int continuous_dims) {
  steps = new_steps;
  envs = new_envs;
  const int n = steps * envs;
  observations.resize(8, n);
  if (continuous_dims > 0) {
    continuous.resize(continuous_dims, n);
    discrete.clear();
  } else {
    discrete.resize(n);
    continuous.resize(0, 0);
  }
  log_probs.resize(n);
  values.resize(n);
  rewards.resize(n);
  episode_end.resize(n);
  advantages.resize(n);
  returns.resize(n);
}

void RunningMeanStd::Update(std::span<const double> batch) {
  if (batch.empty()) return;
  const double n = static_cast<double>(batch.size());
  double batch_mean = 0;
  for (double x : batch) batch_mean += x;
  batch_mean /= n;
  double batch_var = 0;
  for (double x : batch) batch_var += (x - batch_mean) * (x - batch_mean);
  batch_var /= n;
  const double delta = batch_mean - mean_;
  const double total = count_ + n;
  mean_ += delta * n / total;
  variance_ = (variance_ * count_ + batch_var * n + delta * delta * count_ * n / total) / total;
  count_ = total;
}

void RewardScaler::Scale(std::span<float> rewards, std::span<const uint8_t> episode_end) {
  for (size_t e = 0; e < rewards.size(); ++e) returns_[e] = returns_[e] * gamma_ + rewards[e];
  stats_.Update(returns_);
  const double divisor = scale();
  for (size_t e = 0; e < rewards.size(); ++e) {
    rewards[e] = static_cast<float>(std::clamp(rewards[e] / divisor, -clip_, clip_));
    if (episode_end[e]) returns_[e] = 0;
  }
}

double RewardScaler::scale() const { return std::sqrt(stats_.variance() + 1e-8); }

void ComputeGae(int steps, int envs, double gamma, double lambda, std::span<const float> rewards,
                std::span<const float> values, std::span<const uint8_t> episode_end,
                std::span<const float> last_values, std::span<float> advantages,
                std::span<float> returns) {
  for (int e = 0; e < envs; ++e) {
    double gae = 0;
    double next_value = last_values[e];
    for (int t = steps - 1; t >= 0; --t) {
      const int i = t * envs + e;
      const double continues = episode_end[i] ? 0.0 : 1.0;
      const double delta = rewards[i] + gamma * next_value * continues - values[i];
      gae = delta + gamma * lambda * continues * gae;
      advantages[i] = static_cast<float>(gae);
      returns[i] = static_cast<float>(gae + values[i]);
      next_value = values[i];
    }
  }
}

void DiscountedReturns(double gamma, std::span<const float> rewards, std::span<float> returns) {
  double g = 0;
  for (size_t t = rewards.size(); t-- > 0;) {
    g = rewards[t] + gamma * g;
    returns[t] = static_cast<float>(g);
  }
}

void Normalize(std::span<float> x, double eps) {
  const size_t n = x.size();
  if (n == 0) return;
  double mean = 0;
  for (float v : x) mean += v;
  mean /= static_cast<double>(n);
  double var = 0;
  for (float v : x) var += (v - mean) * (v - mean);
  const double std = n > 1 ? std::sqrt(var / static_cast<double>(n - 1)) : 0.0;
  for (float& v : x) v = static_cast<float>((v - mean) / (std + eps));
}

double ExplainedVariance(std::span<const float> values, std::span<const float> returns) {
  const size_t n = returns.size();
  if (n < 2) return 0;
  double mean_r = 0, mean_d = 0;
  for (size_t i = 0; i < n; ++i) {
    mean_r += returns[i];
    mean_d += returns[i] - values[i];
  }
  mean_r /= static_cast<double>(n);
  mean_d /= static_cast<double>(n);
  double var_r = 0, var_d = 0;
  for (size_t i = 0; i < n; ++i) {
    var_r += (returns[i] - mean_r) * (returns[i] - mean_r);
    const double d = returns[i] - values[i] - mean_d;
    var_d += d * d;
  }
  if (var_r <= 0) return 0;
  return 1.0 - var_d / var_r;
}

}  // namespace lander::trainer
