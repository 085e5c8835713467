// Copyright 2026 The Lunar Lander Service Authors.
//
// The `article` preset: the PyTorch PPO of the article this project starts from, faithfully.
// One env; one update per finished episode; actor 8 -> 128 (dropout 0.15, PReLU) -> 4 softmax
// and critic 8 -> 128 (dropout 0.15, PReLU) -> 1, both in train mode (dropout on) while
// collecting and updating; xavier-normal weights, zero biases; one Adam (lr 1e-3) per network;
// discounted returns (gamma 0.99, no bootstrap) normalised per episode; advantages = returns -
// values, normalised; 7 full-batch PPO steps per episode with clip 0.25, policy loss
// -sum(min(r A, clip(r) A)), critic loss smooth-L1 (mean). Discrete actions only.
//
// Thread-safety: none; one training thread.

#ifndef LANDER_TRAINER_ARTICLE_H_
#define LANDER_TRAINER_ARTICLE_H_

#include <nlohmann/json.hpp>
#include <vector>

#include "trainer/algorithm.h"
#include "trainer/nn/optim.h"

namespace lander::trainer {

struct ArticleConfig {
  int hidden = 128;
  double dropout = 0.15;
  double learning_rate = 1e-3;
  double gamma = 0.99;
  int ppo_steps = 7;
  double clip = 0.25;
};

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(ArticleConfig, hidden, dropout, learning_rate,
                                                gamma, ppo_steps, clip)

PolicySpec ArticlePolicySpec(const ArticleConfig& config);

class ArticlePpo final : public Algorithm {
 public:
  ArticlePpo(const ArticleConfig& config, uint64_t seed);

  int num_envs() const override { return 1; }
  ActorCritic& agent() override { return agent_; }
  void Begin(const VectorStep& first) override;
  // Runs one whole episode, then updates.
  Status Iterate(VectorEnv* env, IterationResult* out) override;
  void set_progress(double) override {}
  void set_selection_progress(double) override {}
  void Save(Checkpoint* checkpoint) override;
  Status Restore(const Checkpoint& checkpoint) override;

 private:
  UpdateStats Update();

  const ArticleConfig config_;
  nn::Rng rng_;
  ActorCritic agent_;
  nn::Adam<float> actor_adam_;
  nn::Adam<float> critic_adam_;

  Matrix<float> current_obs_;  // 8 x 1
  VectorStep step_;
  ActionBatch act_;
  // The episode being collected.
  std::vector<float> states_, log_probs_, values_, rewards_;
  std::vector<int32_t> actions_;
  // Update buffers.
  Matrix<float> obs_, old_logp_, advantages_, returns_, log_softmax_, logp_, entropy_, g_logp_,
      g_entropy_, d_logits_, g_value_;
  nn::Tape<float> actor_tape_, critic_tape_;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_ARTICLE_H_
