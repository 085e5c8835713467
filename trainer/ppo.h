// Copyright 2026 The Lunar Lander Service Authors.
//
// The `fast` preset: PPO with N envs stepped together, fixed-length rollouts, GAE(lambda),
// time-limit truncations bootstrapped from V(final observation) (SAME_STEP autoreset gives
// the final observation), shuffled minibatches over several epochs, the clipped surrogate,
// a value loss, an entropy bonus, per-minibatch advantage normalisation, one Adam over both
// networks with global gradient-norm clipping, and optional linear learning-rate annealing.
//
// Thread-safety: none; one training thread.

#ifndef LANDER_TRAINER_PPO_H_
#define LANDER_TRAINER_PPO_H_

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "trainer/algorithm.h"
#include "trainer/nn/losses.h"
#include "trainer/nn/optim.h"
#include "trainer/rollout.h"

namespace lander::trainer {

// Defaults chosen by measurement (see docs/trainer.md, "Choosing the defaults").
struct PpoConfig {
  int num_envs = 16;
  int rollout_steps = 64;  // per env and iteration
  // Per env and iteration during the selection phase (after the solve); 0 = rollout_steps.
  // The minibatch count stays, so minibatches grow with it.
  int selection_rollout_steps = 0;
  int epochs = 10;
  int minibatches = 8;  // num_envs * rollout_steps must be a multiple
  double learning_rate = 3e-4;
  bool anneal_learning_rate = true;  // linearly to 0 over the budget
  double gamma = 0.999;
  double gae_lambda = 0.98;
  double clip = 0.2;
  double value_coef = 0.5;
  double entropy_coef = 0.005;
  // Once solved, the entropy coefficient anneals linearly from entropy_coef at the solve to
  // this at the end of the selection phase, or of its first learning-rate cycle (the trainer
  // reports the progress through set_selection_progress); < 0 keeps entropy_coef throughout.
  double selection_entropy_coef = -1;
  double max_grad_norm = 0.5;
  double adam_eps = 1e-5;
  bool normalize_advantages = true;
  // Divide rewards by the running std of the discounted return (the value net then learns
  // returns of order one); episode returns in logs and metrics stay unscaled.
  bool normalize_rewards = true;
  // Normalise observations by their running mean and std (see PolicySpec).
  bool normalize_observations = true;
  std::vector<int> hidden = {64, 64};
  std::string activation = "relu";  // of the hidden layers: tanh or relu
  double initial_log_std = 0.0;     // continuous actions
  std::string squash = "clip";      // continuous actions: clip or tanh (see ActionSquash)
  // The temperature at which `lander-train eval` samples this run's policies (ActionChoice):
  // the kept policy as users play it. Training, validation and the final exam always sample
  // at 1, the network's own distribution.
  double eval_temperature = 1;
  // Once solved, anneal the learning rate (if annealed at all) from its value at the solve to
  // 0 at the end of the selection phase, instead of at the end of the budget. An extension of
  // the phase (TrainOptions::select_until_score) then trains its learning-rate schedule again.
  bool anneal_over_selection = false;
  // With anneal_over_selection: the learning rate falls from its value at the solve to 0 this
  // many times over the selection phase, back at its value at the solve at the start of each
  // 1/K of the phase (a warm restart); 1 = once, over the whole phase. The entropy schedule
  // (selection_entropy_coef) runs over the first cycle and then stays at its end value.
  int selection_lr_cycles = 1;  // in 1..kMaxSelectionLrCycles
};

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(
    PpoConfig, num_envs, rollout_steps, selection_rollout_steps, epochs, minibatches, learning_rate,
    anneal_learning_rate, gamma, gae_lambda, clip, value_coef, entropy_coef, selection_entropy_coef,
    max_grad_norm, adam_eps, normalize_advantages, normalize_rewards, normalize_observations,
    hidden, activation, initial_log_std, squash, eval_temperature, anneal_over_selection,
    selection_lr_cycles)

// The most learning-rate cycles a selection phase may have (PpoConfig::selection_lr_cycles),
// from the flag or from a checkpoint.
inline constexpr int kMaxSelectionLrCycles = 16;

// The fast preset's eval temperature (PpoConfig::eval_temperature), both variants.
inline constexpr double kEvalTemperature = 0.5;

// The fast preset's rollouts once solved (PpoConfig::selection_rollout_steps), per variant.
inline constexpr int kSelectionRolloutSteps = 128;
inline constexpr int kSelectionRolloutStepsContinuous = 256;

// The fast preset's learning-rate cycles over the selection phase (selection_lr_cycles), per
// variant; each cycle of the continuous lander's phase is as long as the discrete phase.
inline constexpr int kSelectionLrCycles = 1;
inline constexpr int kSelectionLrCyclesContinuous = 2;

// The fast preset's defaults: PpoConfig's initialisers but selection_entropy_coef 0 and
// selection_rollout_steps per variant, and for
// the continuous lander more changes where measurement said so (docs/trainer.md, "The
// continuous lander").
PpoConfig FastPpoDefaults(bool continuous);

// INVALID_ARGUMENT naming the first bad field.
Status ValidatePpoConfig(const PpoConfig& config);

PolicySpec FastPolicySpec(const PpoConfig& config, bool continuous);

class FastPpo final : public Algorithm {
 public:
  // REQUIRES: ValidatePpoConfig(config).ok().
  FastPpo(const PpoConfig& config, bool continuous, uint64_t seed);

  int num_envs() const override { return config_.num_envs; }
  ActorCritic& agent() override { return agent_; }
  void Begin(const VectorStep& first) override;
  Status Iterate(VectorEnv* env, IterationResult* out) override;
  void set_progress(double fraction) override { progress_ = fraction; }
  void set_selection_progress(double fraction) override { selection_progress_ = fraction; }
  // The entropy coefficient the next update uses (see PpoConfig::selection_entropy_coef).
  double EntropyCoef() const;
  // Steps per env the next rollout collects (see PpoConfig::selection_rollout_steps).
  int RolloutSteps() const;
  void Save(Checkpoint* checkpoint) override;
  Status Restore(const Checkpoint& checkpoint) override;

  const PpoConfig& config() const { return config_; }

  // The two halves of Iterate, public for tests and the learner benchmark: Collect fills
  // rollout() (GAE included); Update runs the epochs of minibatch steps on it.
  Status Collect(VectorEnv* env, IterationResult* out);
  UpdateStats Update();
  const Rollout& rollout() const { return rollout_; }
  Rollout* mutable_rollout() { return &rollout_; }

 private:
  // Sizes the rollout buffers (and the shuffle order) for `steps` steps per env.
  void SizeRollout(int steps);
  // One step of Collect: acts on raw_obs_ and records the samples at index base + env.
  void ActAndRecord(int base);
  // Records step_'s rewards and episode ends at base + env: scaled, and with the bootstrap
  // gamma * V(final observation) added where a time limit truncated an episode.
  Status RecordRewards(int base);
  // The steps of Update on one minibatch of m samples (rollout indices idx[0..m)): gather
  // them (advantages normalised), then the policy's gradients (clipped surrogate and
  // entropy bonus; *entropy its mean entropy) and the value's (0.5 * MSE against the GAE
  // returns, weighted by value_coef), accumulated for one Adam step.
  void SizeMinibatch(int m);
  void GatherMinibatch(const int* idx, int m);
  nn::SurrogateStats PolicyBackward(double* entropy);
  double ValueBackward();

  const PpoConfig config_;
  nn::Rng rng_;
  ActorCritic agent_;
  std::vector<nn::Parameter<float>*> params_;
  nn::Adam<float> adam_;
  double progress_ = 0;
  double selection_progress_ = -1;
  int64_t updates_ = 0;

  Rollout rollout_;
  RewardScaler reward_scaler_;

  // Acting state.
  Matrix<float> raw_obs_;      // 8 x num_envs, as the envs returned them
  Matrix<float> current_obs_;  // 8 x num_envs, as the networks see them
  VectorStep step_;
  ActionBatch act_;
  EpisodeTracker tracker_;
  Matrix<float> raw_final_obs_, final_obs_, final_values_, last_values_;
  std::vector<int> truncated_envs_;

  // Minibatch buffers.
  std::vector<int> order_;
  Matrix<float> mb_obs_, mb_cont_, mb_old_logp_, mb_adv_, mb_returns_;
  std::vector<int32_t> mb_discrete_;
  nn::Tape<float> actor_tape_, critic_tape_;
  Matrix<float> mb_log_probs_, mb_logp_, mb_entropy_, g_logp_, g_entropy_, d_head_, g_value_;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_PPO_H_
