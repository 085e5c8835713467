// Copyright 2026 The Lunar Lander Service Authors.
//
// The trainer's Prometheus metrics (base units, `_total` on counters, no labels but the
// preset on lander_trainer_info), served over HTTP by prometheus-cpp's Exposer:
//
//   lander_trainer_info{preset}                 1, with the preset as a label
//   lander_trainer_episode_return               return of the last finished episode
//   lander_trainer_episode_return_mean100       mean return of the last 100 episodes
//   lander_trainer_episodes_total               finished episodes
//   lander_trainer_env_steps_total              env steps (all envs)
//   lander_trainer_updates_total                PPO updates
//   lander_trainer_steps_per_second             env steps per second, over the last iteration
//   lander_trainer_policy_loss                  clipped surrogate loss of the last update
//   lander_trainer_value_loss                   value loss of the last update
//   lander_trainer_entropy                      mean policy entropy (nats)
//   lander_trainer_approx_kl                    approximate KL(old || new) of the last update
//   lander_trainer_clip_fraction                share of samples with a clipped ratio
//   lander_trainer_explained_variance           of the value function on the last rollout
//   lander_trainer_learning_rate                current learning rate
//   lander_trainer_env_failures_total           env errors recovered by re-making the envs
//   lander_trainer_env_rebuilds_total           remote vectors rebuilt from their journal
//   lander_trainer_env_rebuild_moves_total      of those, moves off a draining server
//   lander_trainer_env_replayed_steps_total     actions those rebuilds replayed
//   lander_trainer_env_rebuild_failures_total   faults a rebuild could not cure
//   lander_trainer_env_rebuild_seconds_total    time from the faults to their rebuilt vectors
//   lander_trainer_checkpoints_total            checkpoints written
//   lander_trainer_solved                       1 once the solve rule has been met
//   lander_trainer_validation_return            mean deterministic return, last validation
//   lander_trainer_validation_return_best       the best of those (the policy in best.bin)
//   lander_trainer_validations_total            validations run
//
// Thread-safety: setters may be called from any thread (prometheus-cpp metrics are atomic);
// the exposer serves scrapes from its own threads.

#ifndef LANDER_TRAINER_METRICS_H_
#define LANDER_TRAINER_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/registry.h>

#include <memory>
#include <string>

#include "server/sim/status.h"
#include "trainer/algorithm.h"
#include "trainer/envs.h"

namespace lander::trainer {

class TrainerMetrics {
 public:
  // Metrics without an endpoint (for tests, or when no address is given).
  explicit TrainerMetrics(const std::string& preset);
  // Stops the endpoint promptly (see server/exposer_stop.h) before the registry goes.
  ~TrainerMetrics();
  // Also serves them on http://<address>/metrics ("host:port"; port 0 picks a free one).
  // UNAVAILABLE if the address cannot be bound.
  static Status Serve(const std::string& address, const std::string& preset,
                      std::unique_ptr<TrainerMetrics>* out);

  // "host:port" actually bound, empty without an endpoint.
  const std::string& address() const { return address_; }
  prometheus::Registry& registry() { return *registry_; }
  // For collectors that outlive a scope of their own (the Pushgateway pusher).
  std::shared_ptr<prometheus::Registry> shared_registry() const { return registry_; }

  // Counters start from the totals of a resumed run.
  void Restore(int64_t env_steps, int64_t episodes, int64_t updates);
  void OnEpisode(double episode_return, double mean100);
  void OnIteration(int64_t env_steps, double steps_per_second);
  void OnUpdate(const UpdateStats& stats);
  void OnEnvFailure() { env_failures_->Increment(); }
  // `total`: the env factory's totals so far; the counters advance by what is new. One
  // thread at a time.
  void OnRecovery(const EnvRecovery& total);
  void OnCheckpoint() { checkpoints_->Increment(); }
  void OnSolved() { solved_->Set(1); }
  void OnValidation(double mean, double best) {
    validations_->Increment();
    validation_return_->Set(mean);
    validation_best_->Set(best);
  }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::string address_;
  prometheus::Gauge* episode_return_;
  prometheus::Gauge* mean100_;
  prometheus::Counter* episodes_;
  prometheus::Counter* env_steps_;
  prometheus::Counter* updates_;
  prometheus::Gauge* steps_per_second_;
  prometheus::Gauge* policy_loss_;
  prometheus::Gauge* value_loss_;
  prometheus::Gauge* entropy_;
  prometheus::Gauge* approx_kl_;
  prometheus::Gauge* clip_fraction_;
  prometheus::Gauge* explained_variance_;
  prometheus::Gauge* learning_rate_;
  prometheus::Counter* env_failures_;
  prometheus::Counter* rebuilds_;
  prometheus::Counter* rebuild_moves_;
  prometheus::Counter* replayed_steps_;
  prometheus::Counter* rebuild_failures_;
  prometheus::Counter* rebuild_seconds_;
  EnvRecovery recovery_seen_;
  prometheus::Counter* checkpoints_;
  prometheus::Gauge* solved_;
  prometheus::Gauge* validation_return_;
  prometheus::Gauge* validation_best_;
  prometheus::Counter* validations_;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_METRICS_H_
