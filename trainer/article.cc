// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/article.h"

#include "trainer/nn/distributions.h"
#include "trainer/nn/losses.h"
#include "trainer/rollout.h"
#include "trainer/state_io.h"

namespace lander::trainer {

using nn::Mode;

PolicySpec ArticlePolicySpec(const ArticleConfig& config) {
  PolicySpec spec;
  spec.action_kind = ActionKind::kDiscrete;
  spec.observation_size = kObservationSize;
  spec.action_size = kNumDiscreteActions;
  spec.actor = MlpSpec(kObservationSize, {config.hidden}, kNumDiscreteActions,
                       nn::LayerKind::kPrelu, config.dropout);
  spec.critic =
      MlpSpec(kObservationSize, {config.hidden}, 1, nn::LayerKind::kPrelu, config.dropout);
  return spec;
}

namespace {

// Seeds the RNG and initialises the networks before the optimisers take their parameters.
ActorCritic MakeArticleAgent(const ArticleConfig& config, nn::Rng* rng) {
  ActorCritic agent(ArticlePolicySpec(config));
  agent.Initialize(InitScheme::kXavierNormal, rng);
  return agent;
}

}  // namespace

ArticlePpo::ArticlePpo(const ArticleConfig& config, uint64_t seed)
    : config_(config),
      rng_(seed),
      agent_(MakeArticleAgent(config, &rng_)),
      actor_adam_(agent_.actor_parameters(), {.learning_rate = config.learning_rate}),
      critic_adam_(agent_.critic_parameters(), {.learning_rate = config.learning_rate}) {}

void ArticlePpo::Begin(const VectorStep& first) {
  current_obs_ = Eigen::Map<const Matrix<float>>(first.observations.data(), kObservationSize, 1);
  states_.clear();
  log_probs_.clear();
  values_.clear();
  rewards_.clear();
  actions_.clear();
}

Status ArticlePpo::Iterate(VectorEnv* env, IterationResult* out) {
  *out = IterationResult();
  if (env->num_envs() != 1) {
    return Status::FailedPrecondition("article preset runs exactly one env, got " +
                                      std::to_string(env->num_envs()));
  }
  states_.clear();
  log_probs_.clear();
  values_.clear();
  rewards_.clear();
  actions_.clear();
  double episode_return = 0;
  while (true) {
    // As the PyTorch code: the networks stay in train mode (dropout on) while acting.
    agent_.Act(current_obs_, Mode::kTrain, ActionChoice{}, /*with_value=*/true, &rng_, &act_);
    states_.insert(states_.end(), current_obs_.data(), current_obs_.data() + kObservationSize);
    actions_.push_back(act_.discrete[0]);
    log_probs_.push_back(act_.log_prob(0, 0));
    values_.push_back(act_.value(0, 0));
    LANDER_RETURN_IF_ERROR(env->StepDiscrete(act_.discrete, &step_));
    ++out->env_steps;
    rewards_.push_back(static_cast<float>(step_.rewards[0]));
    episode_return += step_.rewards[0];
    current_obs_ = Eigen::Map<const Matrix<float>>(step_.observations.data(), kObservationSize, 1);
    if (step_.terminated[0] || step_.truncated[0]) break;
  }
  out->episodes.push_back({episode_return, static_cast<int>(rewards_.size()), out->env_steps});
  out->update = Update();
  out->updated = true;
  return Status::Ok();
}

UpdateStats ArticlePpo::Update() {
  const int n = static_cast<int>(rewards_.size());
  obs_ = Eigen::Map<const Matrix<float>>(states_.data(), kObservationSize, n);
  old_logp_ = Eigen::Map<const Matrix<float>>(log_probs_.data(), 1, n);
  returns_.resize(1, n);
  DiscountedReturns(config_.gamma, rewards_, std::span<float>(returns_.data(), n));
  Normalize(std::span<float>(returns_.data(), n));
  advantages_.resize(1, n);
  for (int t = 0; t < n; ++t) advantages_(0, t) = returns_(0, t) - values_[t];
  Normalize(std::span<float>(advantages_.data(), n));

  UpdateStats stats;
  stats.explained_variance = ExplainedVariance(values_, std::span<const float>(returns_.data(), n));
  stats.learning_rate = config_.learning_rate;
  g_entropy_.setZero(1, n);  // the article has no entropy bonus
  for (int k = 0; k < config_.ppo_steps; ++k) {
    actor_adam_.ZeroGrad();
    critic_adam_.ZeroGrad();
    const Matrix<float>& logits = agent_.actor().Forward(obs_, Mode::kTrain, &rng_, &actor_tape_);
    nn::LogSoftmax(logits, &log_softmax_);
    nn::CategoricalEvaluate(log_softmax_, actions_, &logp_, &entropy_);
    const nn::SurrogateStats surrogate = nn::ClippedSurrogateLoss(
        logp_, old_logp_, advantages_, config_.clip, nn::Reduction::kSum, &g_logp_);
    nn::CategoricalBackward(log_softmax_, actions_, g_logp_, g_entropy_, &d_logits_);
    agent_.actor().Backward(&actor_tape_, d_logits_, nullptr);

    const Matrix<float>& v = agent_.critic().Forward(obs_, Mode::kTrain, &rng_, &critic_tape_);
    const double value_loss = nn::SmoothL1Loss(v, returns_, &g_value_);
    agent_.critic().Backward(&critic_tape_, g_value_, nullptr);

    actor_adam_.Step();
    critic_adam_.Step();

    stats.policy_loss += surrogate.loss;
    stats.value_loss += value_loss;
    stats.entropy += entropy_.mean();
    stats.approx_kl += surrogate.approx_kl;
    stats.clip_fraction += surrogate.clip_fraction;
  }
  stats.AverageOver(config_.ppo_steps);  // grad_norm stays 0: the article does not clip
  return stats;
}

void ArticlePpo::Save(Checkpoint* checkpoint) {
  SaveAgent(agent_, checkpoint);
  SaveAdam("actor_adam", actor_adam_, checkpoint);
  SaveAdam("critic_adam", critic_adam_, checkpoint);
  checkpoint->header["algorithm"] = {{"rng", RngState(rng_)}};
}

Status ArticlePpo::Restore(const Checkpoint& checkpoint) {
  LANDER_RETURN_IF_ERROR(RestoreAgent(checkpoint, &agent_));
  LANDER_RETURN_IF_ERROR(RestoreAdam("actor_adam", checkpoint, &actor_adam_));
  LANDER_RETURN_IF_ERROR(RestoreAdam("critic_adam", checkpoint, &critic_adam_));
  if (!checkpoint.header.contains("algorithm")) {
    return Status::DataLoss("checkpoint has no algorithm state");
  }
  return RestoreRng(checkpoint.header["algorithm"].value("rng", std::string()), &rng_);
}

}  // namespace lander::trainer
