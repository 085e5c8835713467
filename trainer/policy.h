// Copyright 2026 The Lunar Lander Service Authors.
//
// ActorCritic: the policy network (logits of a categorical, or means of a diagonal Gaussian
// with a state-independent log-std) and the value network of a PPO agent, described by a
// PolicySpec that checkpoints store, plus batched action selection for N envs at once.
//
// Thread-safety: none; an agent belongs to the training (or evaluating) thread.

#ifndef LANDER_TRAINER_POLICY_H_
#define LANDER_TRAINER_POLICY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "server/sim/status.h"
#include "trainer/nn/layers.h"
#include "trainer/nn/sequential.h"
#include "trainer/nn/types.h"

namespace lander::trainer {

using nn::Matrix;

enum class ActionKind { kDiscrete, kContinuous };

// How a continuous policy's Gaussian sample u becomes the action sent to the env (whose
// server clips finite actions to [-1, 1]).
enum class ActionSquash {
  // Send clamp(u, -1, 1); log-probabilities are those of u (Stable-Baselines3's way). The
  // clamp is then part of the env, exactly what the server would do to u itself.
  kClip,
  // Send tanh(u); log-probabilities are those of tanh(u), with the tanh's log-determinant.
  kTanh,
};

// How ActorCritic::Act chooses an action from the policy's distribution.
struct ActionChoice {
  // The distribution's mode: the most likely action, or the Gaussian's mean.
  bool deterministic = false;
  // Otherwise a sample from the distribution at this temperature: softmax(logits / t) for
  // discrete actions, the Gaussian with its std times t for continuous ones. 1 is the
  // network's own distribution, which is what training samples from; below 1 the samples
  // keep closer to the mode. REQUIRES: > 0.
  double temperature = 1;
};

// The temperatures lander-train accepts (flags and checkpoints).
inline constexpr double kMinTemperature = 0.01;
inline constexpr double kMaxTemperature = 10;

struct PolicySpec {
  ActionKind action_kind = ActionKind::kDiscrete;
  int observation_size = 8;
  int action_size = 4;                // discrete: number of actions; continuous: action dimensions
  std::vector<nn::LayerSpec> actor;   // observation_size -> action_size
  std::vector<nn::LayerSpec> critic;  // observation_size -> 1
  double initial_log_std = 0.0;       // continuous only
  ActionSquash squash = ActionSquash::kClip;  // continuous only
  // Feed the networks (obs - running mean) / running std, clipped to +-10 (VecNormalize's
  // norm_obs); the statistics travel with the checkpoint.
  bool normalize_observations = false;
};

// OK iff `spec` describes networks that can be built and run on the lander: observation size
// 8; action size 4 (discrete) or 2 (continuous); each network a chain of known layer kinds
// whose dense layers take the size the chain has reached (1..4096 features each) and that ends
// in action_size outputs (actor) or 1 (critic); dropout in [0, 1); finite PReLU slopes and
// initial log std. A description read from a checkpoint must pass before ActorCritic is built
// from it (INVALID_ARGUMENT naming the network and layer otherwise).
Status ValidatePolicySpec(const PolicySpec& spec);

// Running per-feature mean and variance of the observations, and the normalisation they give.
class ObservationFilter {
 public:
  explicit ObservationFilter(int size = 0)
      : mean_(Eigen::VectorXd::Zero(size)), variance_(Eigen::VectorXd::Ones(size)) {}
  // Folds in a batch of raw observations (size x N).
  void Update(const Matrix<float>& raw);
  // out = clip((raw - mean) / sqrt(var + 1e-8), -10, 10).
  void Apply(const Matrix<float>& raw, Matrix<float>* out) const;

  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& variance() const { return variance_; }
  double count() const { return count_; }
  void Set(const Eigen::VectorXd& mean, const Eigen::VectorXd& variance, double count) {
    mean_ = mean;
    variance_ = variance;
    count_ = count;
  }

 private:
  Eigen::VectorXd mean_;
  Eigen::VectorXd variance_;
  double count_ = 1e-4;
};

// Dense layers of the given widths with `activation` after each hidden one (and a dropout of
// probability `dropout` before it, if > 0), ending in a dense layer of `out` features.
std::vector<nn::LayerSpec> MlpSpec(int in, const std::vector<int>& hidden, int out,
                                   nn::LayerKind activation, double dropout = 0.0);

enum class InitScheme {
  kOrthogonal,    // hidden gain sqrt(2), policy output 0.01, value output 1, zero biases
  kXavierNormal,  // xavier_normal_ weights, zero biases (the article's init_weights)
};

// What Act computes for a batch of N observations.
struct ActionBatch {
  std::vector<int32_t> discrete;   // N actions
  Matrix<float> continuous;        // A x N raw Gaussian samples u (the mean if deterministic)
  std::vector<float> env_actions;  // N * A squashed samples in [-1, 1], env order, to send
  Matrix<float> log_prob;          // 1 x N: of the discrete action, or of u (kClip) / tanh(u)
  Matrix<float> value;             // 1 x N (empty unless values were asked for)
};

class ActorCritic {
 public:
  explicit ActorCritic(const PolicySpec& spec);

  const PolicySpec& spec() const { return spec_; }
  bool continuous() const { return spec_.action_kind == ActionKind::kContinuous; }

  void Initialize(InitScheme scheme, nn::Rng* rng);

  nn::Sequential<float>& actor() { return actor_; }
  nn::Sequential<float>& critic() { return critic_; }
  nn::Parameter<float>& log_std() { return log_std_; }
  ObservationFilter& observation_filter() { return filter_; }

  // What the networks see for raw observations (observation_size x N): normalised if the
  // spec asks for it, else a copy.
  void PrepareObservations(const Matrix<float>& raw, Matrix<float>* out) const;

  // The actor's parameters include log_std for continuous actions.
  std::vector<nn::Parameter<float>*> actor_parameters();
  std::vector<nn::Parameter<float>*> critic_parameters();
  // Named, for checkpoints: "actor/<layer>/<name>", "critic/<layer>/<name>", "log_std".
  std::vector<std::pair<std::string, nn::Parameter<float>*>> named_parameters();

  // Chooses actions for observations (observation_size x N) as `choice` says, sampling with
  // `rng`; log_prob is that of the distribution chosen from. `mode` selects dropout
  // behaviour. Values are computed only if `with_value`.
  void Act(const Matrix<float>& observations, nn::Mode mode, const ActionChoice& choice,
           bool with_value, nn::Rng* rng, ActionBatch* out);

  // log pi of Gaussian samples u (A x N) given the actor's means (A x N) into log_prob
  // (1 x N): log N(u) for kClip, log N(u) minus the tanh's log-determinant for kTanh. Its
  // gradient with respect to the mean and log_std is GaussianBackward's either way.
  void ContinuousLogProb(const Matrix<float>& mean, const Matrix<float>& samples,
                         Matrix<float>* log_prob);

  // V(s) for observations (observation_size x N) into `values` (1 x N).
  void Value(const Matrix<float>& observations, nn::Mode mode, nn::Rng* rng, Matrix<float>* values);

 private:
  // ContinuousLogProb under another log-std (A x 1) than the actor's.
  void ContinuousLogProb(const Matrix<float>& mean, const Matrix<float>& log_std,
                         const Matrix<float>& samples, Matrix<float>* log_prob);

  PolicySpec spec_;
  nn::Sequential<float> actor_;
  nn::Sequential<float> critic_;
  nn::Parameter<float> log_std_;
  ObservationFilter filter_;
  // Acting buffers, reused across calls.
  nn::Tape<float> act_actor_tape_;
  nn::Tape<float> act_critic_tape_;
  nn::Tape<float> value_tape_;
  Matrix<float> log_probs_;
  Matrix<float> log_det_;
  Matrix<float> tempered_logits_;
  Matrix<float> tempered_log_std_;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_POLICY_H_
