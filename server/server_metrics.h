// Copyright 2026 The Lunar Lander Service Authors.
//
// ServerMetrics owns the server's Prometheus registry and every metric on it. All labelled
// children are created up front (or once, lazily, for error codes), so the hot path touches
// only cached references: a counter increment or a histogram observation, never Family::Add.
//
// Names (base units, `_total` on counters, no per-env or per-client labels):
//   lander_env_steps_total                    env steps (one per env per Step request)
//   lander_env_resets_total                   envs reset by Reset requests
//   lander_episodes_total{outcome}            finished episodes: landed, crashed,
//                                             out_of_bounds, truncated
//   lander_episode_return                     histogram of finished episodes' returns
//   lander_episode_length_steps               histogram of finished episodes' lengths
//   lander_envs_live, lander_vectors_live     gauges
//   lander_envs_capacity                      gauge: the server's --max-envs
//   lander_sessions_live                      gauge: open Session streams
//   lander_envs_reclaimed_total               envs closed because their lease expired
//   lander_step_batch_size                    histogram of envs per Step request
//   lander_rpc_duration_seconds{method,transport}      request latency, handler to finish
//   lander_rpc_errors_total{method,transport,code}     failed requests by status code
//   lander_server_info{version}               constant 1
//   lander_rebuilds_total{result}             Makes with resume entries: ok, diverged (a
//                                             replay missed its expected observation),
//                                             refused (invalid, over quota, draining)
//   lander_rebuild_replayed_steps_total       env steps replayed by rebuilds, ok or diverged
//   lander_rebuild_duration_seconds           histogram: server time of a rebuild (validation
//                                             to the last replay), ok or diverged
//   lander_draining                           gauge: 1 once SIGTERM began the drain
// With --auth-tokens, server/auth/authenticator.h adds lander_auth_failures_total{reason} to
// this registry.
// `transport` is "unary" for the unary RPCs and "session" for requests inside a Session
// stream; `method` is GetSpec, Make, Reset, Step, Close or Render.
//
// Thread-safety: all methods may be called from any thread.

#ifndef LANDER_SERVER_SERVER_METRICS_H_
#define LANDER_SERVER_SERVER_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <array>
#include <atomic>
#include <memory>
#include <mutex>

#include "server/sim/env_batch.h"
#include "server/sim/status.h"

namespace lander::server {

enum class Method : int { kGetSpec, kMake, kReset, kStep, kClose, kRender, kCount };
enum class Transport : int { kUnary, kSession, kCount };
enum class RebuildResult : int { kOk, kDiverged, kRefused, kCount };

const char* MethodName(Method method);
const char* TransportName(Transport transport);

class ServerMetrics {
 public:
  explicit ServerMetrics(int max_envs_total);

  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;

  // For prometheus::Exposer::RegisterCollectable.
  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }

  void RecordStepBatch(int num_envs);
  void RecordResets(int num_envs);
  void RecordEpisodeEnd(const EpisodeEnd& end);
  void RecordRequest(Method method, Transport transport, StatusCode code, double seconds);
  void SetLive(int envs, int vectors);
  void RecordReclaimed(int envs);
  void SessionOpened();
  void SessionClosed();
  // `seconds` and `replayed_steps` are ignored for kRefused.
  void RecordRebuild(RebuildResult result, int replayed_steps, double seconds);
  void SetDraining();

 private:
  static constexpr int kNumMethods = static_cast<int>(Method::kCount);
  static constexpr int kNumTransports = static_cast<int>(Transport::kCount);
  static constexpr int kNumCodes = 17;

  // The constructor's steps: env steps and episodes; capacity and occupancy; rebuilds of
  // journaled vectors; RPC durations, errors and the build.
  void RegisterEnvMetrics();
  void RegisterCapacityMetrics(int max_envs_total);
  void RegisterRebuildMetrics();
  void RegisterRpcMetrics();

  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Counter* steps_;
  prometheus::Counter* resets_;
  // Indexed by EpisodeOutcome (kNone unused).
  std::array<prometheus::Counter*, 5> episodes_{};
  prometheus::Histogram* episode_return_;
  prometheus::Histogram* episode_length_;
  prometheus::Gauge* envs_live_;
  prometheus::Gauge* vectors_live_;
  prometheus::Gauge* sessions_live_;
  prometheus::Counter* reclaimed_;
  prometheus::Histogram* batch_size_;
  std::array<prometheus::Counter*, static_cast<int>(RebuildResult::kCount)> rebuilds_{};
  prometheus::Counter* replayed_steps_;
  prometheus::Histogram* rebuild_duration_;
  prometheus::Gauge* draining_;
  std::array<std::array<prometheus::Histogram*, kNumTransports>, kNumMethods> rpc_duration_{};

  prometheus::Family<prometheus::Counter>* rpc_errors_family_;
  std::mutex errors_mu_;  // guards creation of the children below
  std::array<std::array<std::array<std::atomic<prometheus::Counter*>, kNumCodes>, kNumTransports>,
             kNumMethods>
      rpc_errors_{};
};

}  // namespace lander::server

#endif  // LANDER_SERVER_SERVER_METRICS_H_
