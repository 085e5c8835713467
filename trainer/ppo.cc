// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/ppo.h"

#include <algorithm>
#include <cstdint>
#include <numeric>

#include "server/sim/quoted.h"
#include "trainer/nn/distributions.h"
#include "trainer/nn/losses.h"
#include "trainer/rollout.h"
#include "trainer/state_io.h"

namespace lander::trainer {

using nn::Mode;

PpoConfig FastPpoDefaults(bool continuous) {
  PpoConfig c;
  // The sampled policy sharpens as the bonus anneals to 0 after the solve. Discrete: the kept
  // policy's sampled mean rose on 9 of 12 tuning seeds, though the held-out seeds 101-110
  // show no gain; continuous: the fewest landings of 100 sampled episodes on tuning seeds 1-6
  // rose from 90 to 96 (docs/trainer.md, "Towards an agent that lands every time"). Not the
  // initialiser, so checkpoints written before the setting existed keep the constant bonus
  // they trained with.
  c.selection_entropy_coef = 0;
  // Once solved, updates of 2x (discrete) or 4x (continuous) the samples, each minibatch as
  // many times larger: the kept policy lands more often and its weakest seeds improve most
  // (discrete tuning seeds 1-20: 14 -> 18 of 20 at >= 95 of 100 sampled landings, the lowest
  // sampled mean 247.0 -> 262.9; docs/trainer.md, "Towards an agent that lands every time").
  // Not the initialiser, for the same reason as above.
  c.selection_rollout_steps =
      continuous ? kSelectionRolloutStepsContinuous : kSelectionRolloutSteps;
  // Most sampled episodes the kept policy fails are landers resting on the ground that never
  // fall asleep (the +100 that ends a landing): Box2D wants 0.5 s without a push, and a sample
  // at temperature 1 fires an engine every few steps where the network is unsure. Sampling at
  // 0.5 fails about half as many on the same policies (tuning seeds 1-20: discrete 46 -> 17
  // of 2,000 episodes, continuous 42 -> 20), and the deterministic policy is the same;
  // docs/trainer.md, "The kept policy's temperature". Not the initialiser, for the same
  // reason as above.
  c.eval_temperature = kEvalTemperature;
  // Discrete: with the learning rate annealed to 0 over the selection phase, the kept policy
  // fails a quarter fewer sampled landings at that temperature and its weakest seed fails
  // 1.2 % instead of 3.8 % (tuning seeds 1-20, 500 episodes each), for a point or two of
  // mean return; docs/trainer.md, "The learning rate over the selection phase". Continuous:
  // annealed once it failed twice as many, but annealed twice, the rate back at its value at
  // the solve halfway through a phase twice as long (kFastSelectStepsContinuous), every mean
  // rises and fewer landings fail in both modes; docs/trainer.md, "A second cycle for the
  // continuous lander". (The discrete lander gains as much from a second cycle, but on every
  // run it would take the discrete lander past its wall-clock target; it trains one only
  // where the first falls short, TrainOptions::select_until_score.) Not the initialiser, for
  // the same reason as above.
  c.anneal_over_selection = true;
  c.selection_lr_cycles = continuous ? kSelectionLrCyclesContinuous : kSelectionLrCycles;
  if (!continuous) return c;
  // A unit-std Gaussian over actions the server clips to [-1, 1] is mostly noise: training
  // returns then lag far behind the mean action's and never reach the solve rule. The
  // entropy bonus stays (without it a run can collapse its noise while hovering).
  c.initial_log_std = -1.0;
  return c;
}

namespace {

// What is wrong with rollouts of `steps` steps per env (the setting `what`, allowed to be
// `allowed`, e.g. "in 1..100000") for c's envs and minibatches, or "".
std::string RolloutProblem(const PpoConfig& c, int steps, const std::string& what,
                           const std::string& allowed) {
  if (steps < 1 || steps > 100000) return what + " must be " + allowed;
  if (int64_t{c.num_envs} * steps > 10000000) {
    return "envs x " + what + " must be at most 10000000";
  }
  if (c.minibatches < 1 || (c.num_envs * steps) % c.minibatches != 0) {
    return "envs x " + what + " (" + std::to_string(c.num_envs * steps) +
           ") must be a multiple of the number of minibatches (" + std::to_string(c.minibatches) +
           ")";
  }
  return "";
}

}  // namespace

Status ValidatePpoConfig(const PpoConfig& c) {
  auto bad = [](const std::string& what) {
    return Status::InvalidArgument("fast preset: " + what);
  };
  // The upper bounds keep settings read from a checkpoint (which anyone can hand us) from
  // overflowing the rollout's size or allocating without bound; lander-train's flags have the
  // same ranges.
  if (c.num_envs < 1 || c.num_envs > 100000) return bad("envs must be in 1..100000");
  if (c.epochs < 1 || c.epochs > 1000) return bad("epochs must be in 1..1000");
  if (const std::string problem =
          RolloutProblem(c, c.rollout_steps, "rollout steps", "in 1..100000");
      !problem.empty()) {
    return bad(problem);
  }
  if (c.selection_rollout_steps != 0) {
    const std::string problem =
        RolloutProblem(c, c.selection_rollout_steps, "selection rollout steps",
                       "0 (= rollout steps) or in 1..100000");
    if (!problem.empty()) return bad(problem);
  }
  if (!(c.learning_rate > 0)) return bad("learning rate must be > 0");
  if (!(c.gamma > 0 && c.gamma <= 1)) return bad("gamma must be in (0, 1]");
  if (!(c.gae_lambda >= 0 && c.gae_lambda <= 1)) return bad("GAE lambda must be in [0, 1]");
  if (!(c.clip > 0)) return bad("clip must be > 0");
  if (!(c.entropy_coef >= 0 && c.entropy_coef <= 10)) {
    return bad("entropy coefficient must be in [0, 10]");
  }
  if (!(c.eval_temperature >= kMinTemperature && c.eval_temperature <= kMaxTemperature)) {
    return bad("eval temperature must be in [0.01, 10]");
  }
  if (!(c.selection_entropy_coef <= 10)) {
    return bad("selection entropy coefficient must be at most 10 (< 0: off)");
  }
  if (c.selection_lr_cycles < 1 || c.selection_lr_cycles > kMaxSelectionLrCycles) {
    return bad("selection learning-rate cycles must be in 1.." +
               std::to_string(kMaxSelectionLrCycles));
  }
  if (!(c.max_grad_norm > 0)) return bad("max grad norm must be > 0");
  if (!(c.adam_eps > 0)) return bad("Adam eps must be > 0");
  if (c.hidden.empty()) return bad("at least one hidden layer is needed");
  if (c.squash != "clip" && c.squash != "tanh") {
    return bad("squash must be clip or tanh, not " + Quoted(c.squash));
  }
  if (c.activation != "tanh" && c.activation != "relu") {
    return bad("activation must be tanh or relu, not " + Quoted(c.activation));
  }
  if (c.hidden.size() > 16) return bad("at most 16 hidden layers");
  for (int h : c.hidden) {
    if (h < 1 || h > 4096) return bad("hidden widths must be in 1..4096");
  }
  return Status::Ok();
}

PolicySpec FastPolicySpec(const PpoConfig& config, bool continuous) {
  PolicySpec spec;
  spec.action_kind = continuous ? ActionKind::kContinuous : ActionKind::kDiscrete;
  spec.observation_size = kObservationSize;
  spec.action_size = continuous ? kContinuousActionSize : kNumDiscreteActions;
  const nn::LayerKind activation =
      config.activation == "relu" ? nn::LayerKind::kRelu : nn::LayerKind::kTanh;
  spec.actor = MlpSpec(kObservationSize, config.hidden, spec.action_size, activation);
  spec.critic = MlpSpec(kObservationSize, config.hidden, 1, activation);
  spec.initial_log_std = config.initial_log_std;
  spec.squash = config.squash == "tanh" ? ActionSquash::kTanh : ActionSquash::kClip;
  spec.normalize_observations = config.normalize_observations;
  return spec;
}

namespace {

std::vector<nn::Parameter<float>*> AllParameters(ActorCritic* agent) {
  std::vector<nn::Parameter<float>*> params = agent->actor_parameters();
  for (nn::Parameter<float>* p : agent->critic_parameters()) params.push_back(p);
  return params;
}

}  // namespace

FastPpo::FastPpo(const PpoConfig& config, bool continuous, uint64_t seed)
    : config_(config),
      rng_(seed),
      agent_(FastPolicySpec(config, continuous)),
      params_(AllParameters(&agent_)),
      adam_(params_, {.learning_rate = config.learning_rate, .eps = config.adam_eps}),
      reward_scaler_(config.num_envs, config.gamma) {
  agent_.Initialize(InitScheme::kOrthogonal, &rng_);
  SizeRollout(config_.rollout_steps);
  tracker_.Reset(config_.num_envs);
}

void FastPpo::Begin(const VectorStep& first) {
  raw_obs_ = Eigen::Map<const Matrix<float>>(first.observations.data(), kObservationSize,
                                             config_.num_envs);
  tracker_.Reset(config_.num_envs);
  reward_scaler_.ResetReturns();
}

Status FastPpo::Iterate(VectorEnv* env, IterationResult* out) {
  *out = IterationResult();
  LANDER_RETURN_IF_ERROR(Collect(env, out));
  out->update = Update();
  out->updated = true;
  ++updates_;
  return Status::Ok();
}

Status FastPpo::Collect(VectorEnv* env, IterationResult* out) {
  if (env->num_envs() != config_.num_envs) {
    return Status::FailedPrecondition("fast preset expects " + std::to_string(config_.num_envs) +
                                      " envs, got " + std::to_string(env->num_envs()));
  }
  if (env->spec().autoreset != AutoresetMode::kSameStep) {
    return Status::FailedPrecondition(
        "fast preset needs SAME_STEP autoreset (final observations bootstrap truncations)");
  }
  const int n = config_.num_envs;
  const int steps = RolloutSteps();
  if (rollout_.steps != steps) SizeRollout(steps);  // once, at the solve
  for (int t = 0; t < steps; ++t) {
    const int base = t * n;
    ActAndRecord(base);
    LANDER_RETURN_IF_ERROR(agent_.continuous() ? env->StepContinuous(act_.env_actions, &step_)
                                               : env->StepDiscrete(act_.discrete, &step_));
    out->env_steps += n;
    LANDER_RETURN_IF_ERROR(RecordRewards(base));
    tracker_.Observe(step_, out->env_steps, &out->episodes);
    raw_obs_ = Eigen::Map<const Matrix<float>>(step_.observations.data(), kObservationSize, n);
  }
  agent_.PrepareObservations(raw_obs_, &current_obs_);
  agent_.Value(current_obs_, Mode::kEval, &rng_, &last_values_);
  Rollout& ro = rollout_;
  ComputeGae(steps, n, config_.gamma, config_.gae_lambda, ro.rewards, ro.values, ro.episode_end,
             std::span<const float>(last_values_.data(), n), ro.advantages, ro.returns);
  return Status::Ok();
}

void FastPpo::ActAndRecord(int base) {
  const int n = config_.num_envs;
  if (agent_.spec().normalize_observations) agent_.observation_filter().Update(raw_obs_);
  agent_.PrepareObservations(raw_obs_, &current_obs_);
  agent_.Act(current_obs_, Mode::kEval, ActionChoice{}, /*with_value=*/true, &rng_, &act_);
  Rollout& ro = rollout_;
  ro.observations.middleCols(base, n) = current_obs_;
  if (agent_.continuous()) {
    ro.continuous.middleCols(base, n) = act_.continuous;
  } else {
    std::copy(act_.discrete.begin(), act_.discrete.end(), ro.discrete.begin() + base);
  }
  for (int e = 0; e < n; ++e) {
    ro.log_probs[base + e] = act_.log_prob(0, e);
    ro.values[base + e] = act_.value(0, e);
  }
}

Status FastPpo::RecordRewards(int base) {
  const int n = config_.num_envs;
  Rollout& ro = rollout_;
  truncated_envs_.clear();
  for (int e = 0; e < n; ++e) {
    ro.rewards[base + e] = static_cast<float>(step_.rewards[e]);
    ro.episode_end[base + e] = step_.terminated[e] || step_.truncated[e];
    if (step_.truncated[e] && !step_.terminated[e]) {
      if (step_.has_final.empty() || !step_.has_final[e]) {
        return Status::Internal("env " + std::to_string(e) +
                                " was truncated without a final observation");
      }
      truncated_envs_.push_back(e);
    }
  }
  if (config_.normalize_rewards) {
    reward_scaler_.Scale(std::span<float>(ro.rewards.data() + base, n),
                         std::span<const uint8_t>(ro.episode_end.data() + base, n));
  }
  if (truncated_envs_.empty()) return Status::Ok();
  const int k = static_cast<int>(truncated_envs_.size());
  raw_final_obs_.resize(kObservationSize, k);
  for (int i = 0; i < k; ++i) {
    raw_final_obs_.col(i) = Eigen::Map<const Eigen::VectorXf>(
        step_.final_observations.data() + truncated_envs_[i] * kObservationSize, kObservationSize);
  }
  agent_.PrepareObservations(raw_final_obs_, &final_obs_);
  agent_.Value(final_obs_, Mode::kEval, &rng_, &final_values_);
  for (int i = 0; i < k; ++i) {
    ro.rewards[base + truncated_envs_[i]] +=
        static_cast<float>(config_.gamma) * final_values_(0, i);
  }
  return Status::Ok();
}

void FastPpo::SizeRollout(int steps) {
  rollout_.Resize(steps, config_.num_envs, agent_.continuous() ? agent_.spec().action_size : 0);
  order_.resize(rollout_.size());
}

int FastPpo::RolloutSteps() const {
  const bool selecting = selection_progress_ >= 0 && config_.selection_rollout_steps > 0;
  return selecting ? config_.selection_rollout_steps : config_.rollout_steps;
}

double FastPpo::EntropyCoef() const {
  if (config_.selection_entropy_coef < 0) return config_.entropy_coef;
  const double done = std::clamp(selection_progress_, 0.0, 1.0);
  return config_.entropy_coef + (config_.selection_entropy_coef - config_.entropy_coef) * done;
}

UpdateStats FastPpo::Update() {
  UpdateStats stats;
  const Rollout& ro = rollout_;
  stats.explained_variance = ExplainedVariance(ro.values, ro.returns);
  const double lr =
      config_.learning_rate *
      (config_.anneal_learning_rate ? std::max(0.0, 1.0 - std::clamp(progress_, 0.0, 1.0)) : 1.0);
  adam_.set_learning_rate(lr);
  stats.learning_rate = lr;
  const int m = ro.size() / config_.minibatches;
  SizeMinibatch(m);
  stats.entropy_coef = EntropyCoef();
  g_entropy_.setConstant(1, m, static_cast<float>(-stats.entropy_coef / m));
  std::iota(order_.begin(), order_.end(), 0);

  int count = 0;
  for (int epoch = 0; epoch < config_.epochs; ++epoch) {
    std::shuffle(order_.begin(), order_.end(), rng_);
    for (int k = 0; k < config_.minibatches; ++k) {
      GatherMinibatch(order_.data() + k * m, m);
      adam_.ZeroGrad();
      double entropy = 0;
      const nn::SurrogateStats surrogate = PolicyBackward(&entropy);
      const double value_loss = ValueBackward();
      stats.grad_norm += nn::ClipGradNorm(params_, config_.max_grad_norm);
      adam_.Step();

      stats.policy_loss += surrogate.loss;
      stats.value_loss += value_loss;
      stats.entropy += entropy;
      stats.approx_kl += surrogate.approx_kl;
      stats.clip_fraction += surrogate.clip_fraction;
      ++count;
    }
  }
  stats.AverageOver(count);
  return stats;
}

void FastPpo::SizeMinibatch(int m) {
  mb_obs_.resize(kObservationSize, m);
  mb_old_logp_.resize(1, m);
  mb_adv_.resize(1, m);
  mb_returns_.resize(1, m);
  if (agent_.continuous()) {
    mb_cont_.resize(agent_.spec().action_size, m);
  } else {
    mb_discrete_.resize(m);
  }
}

void FastPpo::GatherMinibatch(const int* idx, int m) {
  const Rollout& ro = rollout_;
  const bool continuous = agent_.continuous();
  for (int i = 0; i < m; ++i) {
    const int s = idx[i];
    mb_obs_.col(i) = ro.observations.col(s);
    if (continuous) {
      mb_cont_.col(i) = ro.continuous.col(s);
    } else {
      mb_discrete_[i] = ro.discrete[s];
    }
    mb_old_logp_(0, i) = ro.log_probs[s];
    mb_adv_(0, i) = ro.advantages[s];
    mb_returns_(0, i) = ro.returns[s];
  }
  if (config_.normalize_advantages) Normalize(std::span<float>(mb_adv_.data(), m));
}

nn::SurrogateStats FastPpo::PolicyBackward(double* entropy) {
  const bool continuous = agent_.continuous();
  const Matrix<float>& head = agent_.actor().Forward(mb_obs_, Mode::kTrain, &rng_, &actor_tape_);
  if (continuous) {
    agent_.ContinuousLogProb(head, mb_cont_, &mb_logp_);
    *entropy = nn::GaussianEntropy(agent_.log_std().value);
  } else {
    nn::LogSoftmax(head, &mb_log_probs_);
    nn::CategoricalEvaluate(mb_log_probs_, mb_discrete_, &mb_logp_, &mb_entropy_);
    *entropy = mb_entropy_.mean();
  }
  const nn::SurrogateStats surrogate = nn::ClippedSurrogateLoss(
      mb_logp_, mb_old_logp_, mb_adv_, config_.clip, nn::Reduction::kMean, &g_logp_);
  if (continuous) {
    nn::GaussianBackward(head, agent_.log_std().value, mb_cont_, g_logp_, g_entropy_, &d_head_,
                         &agent_.log_std().grad);
  } else {
    nn::CategoricalBackward(mb_log_probs_, mb_discrete_, g_logp_, g_entropy_, &d_head_);
  }
  agent_.actor().Backward(&actor_tape_, d_head_, nullptr);
  return surrogate;
}

double FastPpo::ValueBackward() {
  const Matrix<float>& v = agent_.critic().Forward(mb_obs_, Mode::kTrain, &rng_, &critic_tape_);
  const double value_loss = nn::HalfMeanSquaredError(v, mb_returns_, &g_value_);
  g_value_ *= static_cast<float>(config_.value_coef);
  agent_.critic().Backward(&critic_tape_, g_value_, nullptr);
  return value_loss;
}

void FastPpo::Save(Checkpoint* checkpoint) {
  SaveAgent(agent_, checkpoint);
  SaveAdam("adam", adam_, checkpoint);
  RunningMeanStd& r = reward_scaler_.stats();
  checkpoint->header["algorithm"] = {{"updates", updates_},
                                     {"rng", RngState(rng_)},
                                     {"reward_stats", {r.mean(), r.variance(), r.count()}}};
}

Status FastPpo::Restore(const Checkpoint& checkpoint) {
  LANDER_RETURN_IF_ERROR(RestoreAgent(checkpoint, &agent_));
  LANDER_RETURN_IF_ERROR(RestoreAdam("adam", checkpoint, &adam_));
  if (!checkpoint.header.contains("algorithm")) {
    return Status::DataLoss("checkpoint has no algorithm state");
  }
  const auto& algorithm = checkpoint.header["algorithm"];
  updates_ = algorithm.value("updates", int64_t{0});
  if (algorithm.contains("reward_stats") && algorithm["reward_stats"].size() == 3) {
    const auto& r = algorithm["reward_stats"];
    reward_scaler_.stats().Set(r[0].get<double>(), r[1].get<double>(), r[2].get<double>());
  }
  return RestoreRng(algorithm.value("rng", std::string()), &rng_);
}

}  // namespace lander::trainer
