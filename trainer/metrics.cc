// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/metrics.h"

#include <exception>

#include "server/exposer_stop.h"

namespace lander::trainer {
namespace {

prometheus::Gauge* MakeGauge(prometheus::Registry& r, const std::string& name,
                             const std::string& help) {
  return &prometheus::BuildGauge().Name(name).Help(help).Register(r).Add({});
}

prometheus::Counter* MakeCounter(prometheus::Registry& r, const std::string& name,
                                 const std::string& help) {
  return &prometheus::BuildCounter().Name(name).Help(help).Register(r).Add({});
}

}  // namespace

TrainerMetrics::TrainerMetrics(const std::string& preset)
    : registry_(std::make_shared<prometheus::Registry>()) {
  prometheus::Registry& r = *registry_;
  prometheus::BuildGauge()
      .Name("lander_trainer_info")
      .Help("Always 1; the training preset as a label")
      .Register(r)
      .Add({{"preset", preset}})
      .Set(1);
  episode_return_ =
      MakeGauge(r, "lander_trainer_episode_return", "Return of the last finished episode");
  mean100_ = MakeGauge(r, "lander_trainer_episode_return_mean100",
                       "Mean return of the last 100 finished episodes");
  episodes_ = MakeCounter(r, "lander_trainer_episodes_total", "Finished training episodes");
  env_steps_ = MakeCounter(r, "lander_trainer_env_steps_total", "Env steps taken, all envs");
  updates_ = MakeCounter(r, "lander_trainer_updates_total", "PPO updates done");
  steps_per_second_ = MakeGauge(r, "lander_trainer_steps_per_second",
                                "Env steps per second over the last iteration, updates included");
  policy_loss_ = MakeGauge(r, "lander_trainer_policy_loss",
                           "Clipped surrogate loss, mean over the last update's minibatches");
  value_loss_ = MakeGauge(r, "lander_trainer_value_loss",
                          "Value loss, mean over the last update's minibatches");
  entropy_ =
      MakeGauge(r, "lander_trainer_entropy", "Mean policy entropy in the last update (nats)");
  approx_kl_ = MakeGauge(r, "lander_trainer_approx_kl",
                         "Approximate KL divergence between the old and new policy");
  clip_fraction_ = MakeGauge(r, "lander_trainer_clip_fraction",
                             "Share of samples whose probability ratio was clipped");
  explained_variance_ = MakeGauge(r, "lander_trainer_explained_variance",
                                  "Explained variance of the value function on the last rollout");
  learning_rate_ = MakeGauge(r, "lander_trainer_learning_rate", "Current learning rate");
  env_failures_ = MakeCounter(r, "lander_trainer_env_failures_total",
                              "Env errors recovered from by re-making the envs");
  rebuilds_ = MakeCounter(r, "lander_trainer_env_rebuilds_total",
                          "Remote vectors rebuilt from their journal after a server fault");
  rebuild_moves_ = MakeCounter(r, "lander_trainer_env_rebuild_moves_total",
                               "Rebuilds that moved a vector off a draining server");
  replayed_steps_ = MakeCounter(r, "lander_trainer_env_replayed_steps_total",
                                "Actions the rebuilds replayed, all envs");
  rebuild_failures_ = MakeCounter(r, "lander_trainer_env_rebuild_failures_total",
                                  "Server faults a rebuild could not cure (envs re-made)");
  rebuild_seconds_ = MakeCounter(r, "lander_trainer_env_rebuild_seconds_total",
                                 "Time from the faults to their rebuilt vectors, summed");
  checkpoints_ = MakeCounter(r, "lander_trainer_checkpoints_total", "Checkpoints written");
  solved_ = MakeGauge(r, "lander_trainer_solved",
                      "1 once the mean of the last 100 returns "
                      "has reached the solve threshold");
  validation_return_ = MakeGauge(r, "lander_trainer_validation_return",
                                 "Score of the last validation (deterministic mean, "
                                 "averaged with the sampled mean when validation samples)");
  validation_best_ = MakeGauge(r, "lander_trainer_validation_return_best",
                               "Best validation score so far (the policy kept in best.bin)");
  validations_ = MakeCounter(r, "lander_trainer_validations_total",
                             "Validations of the policy run during the selection phase");
}

TrainerMetrics::~TrainerMetrics() { lander::server::StopExposer(std::move(exposer_), address_); }

Status TrainerMetrics::Serve(const std::string& address, const std::string& preset,
                             std::unique_ptr<TrainerMetrics>* out) {
  auto metrics = std::make_unique<TrainerMetrics>(preset);
  try {
    metrics->exposer_ = std::make_unique<prometheus::Exposer>(address, /*num_threads=*/1);
  } catch (const std::exception& e) {
    return Status::Unavailable("cannot serve trainer metrics on " + address + ": " + e.what());
  }
  metrics->exposer_->RegisterCollectable(metrics->registry_);
  const auto ports = metrics->exposer_->GetListeningPorts();
  const std::string host = address.substr(0, address.rfind(':'));
  metrics->address_ = host + ":" + (ports.empty() ? std::string("?") : std::to_string(ports[0]));
  *out = std::move(metrics);
  return Status::Ok();
}

void TrainerMetrics::Restore(int64_t env_steps, int64_t episodes, int64_t updates) {
  env_steps_->Increment(static_cast<double>(env_steps));
  episodes_->Increment(static_cast<double>(episodes));
  updates_->Increment(static_cast<double>(updates));
}

void TrainerMetrics::OnEpisode(double episode_return, double mean100) {
  episodes_->Increment();
  episode_return_->Set(episode_return);
  mean100_->Set(mean100);
}

void TrainerMetrics::OnIteration(int64_t env_steps, double steps_per_second) {
  env_steps_->Increment(static_cast<double>(env_steps));
  steps_per_second_->Set(steps_per_second);
}

void TrainerMetrics::OnRecovery(const EnvRecovery& total) {
  const EnvRecovery& seen = recovery_seen_;
  rebuilds_->Increment(static_cast<double>(total.rebuilds - seen.rebuilds));
  rebuild_moves_->Increment(static_cast<double>(total.moves - seen.moves));
  replayed_steps_->Increment(static_cast<double>(total.replayed_steps - seen.replayed_steps));
  rebuild_failures_->Increment(static_cast<double>(total.failures - seen.failures));
  rebuild_seconds_->Increment(total.rebuild_seconds - seen.rebuild_seconds);
  recovery_seen_ = total;
}

void TrainerMetrics::OnUpdate(const UpdateStats& s) {
  updates_->Increment();
  policy_loss_->Set(s.policy_loss);
  value_loss_->Set(s.value_loss);
  entropy_->Set(s.entropy);
  approx_kl_->Set(s.approx_kl);
  clip_fraction_->Set(s.clip_fraction);
  explained_variance_->Set(s.explained_variance);
  learning_rate_->Set(s.learning_rate);
}

}  // namespace lander::trainer
