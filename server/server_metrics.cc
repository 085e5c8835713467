// Copyright 2026 The Lunar Lander Service Authors.

#include "server/server_metrics.h"

#include <prometheus/gauge.h>

#include <string>

#include "server/server_config.h"

namespace lander::server {
namespace {

using prometheus::BuildCounter;
using prometheus::BuildGauge;
using prometheus::BuildHistogram;
using prometheus::Histogram;

// Requests take tens of microseconds on loopback; a batch of 1024 envs a few milliseconds.
const Histogram::BucketBoundaries kLatencyBuckets = {
    1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 0.25, 1.0};
// LunarLander returns run from about -600 (fast crash) to about +320 (clean landing); 200 solves.
const Histogram::BucketBoundaries kReturnBuckets = {-500, -300, -200, -100, -50, 0,
                                                    50,   100,  150,  200,  250, 300};
const Histogram::BucketBoundaries kLengthBuckets = {50,  100, 200, 300, 400, 500,
                                                    600, 700, 800, 900, 1000};
// A rebuild replays up to an episode (1,000 steps) per env: milliseconds to a second.
const Histogram::BucketBoundaries kRebuildBuckets = {1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2,
                                                     0.1,  0.25,   0.5,  1.0,  2.5,    5.0};
const Histogram::BucketBoundaries kBatchBuckets = {1,  2,   4,   8,   16,   32,
                                                   64, 128, 256, 512, 1024, 4096};

}  // namespace

const char* MethodName(Method method) {
  switch (method) {
    case Method::kGetSpec:
      return "GetSpec";
    case Method::kMake:
      return "Make";
    case Method::kReset:
      return "Reset";
    case Method::kStep:
      return "Step";
    case Method::kClose:
      return "Close";
    case Method::kRender:
      return "Render";
    case Method::kCount:
      break;
  }
  return "Unknown";
}

const char* TransportName(Transport transport) {
  return transport == Transport::kUnary ? "unary" : "session";
}

ServerMetrics::ServerMetrics(int max_envs_total)
    : registry_(std::make_shared<prometheus::Registry>()) {
  // In this order, the order of the scrape.
  RegisterEnvMetrics();
  RegisterCapacityMetrics(max_envs_total);
  RegisterRebuildMetrics();
  RegisterRpcMetrics();
}

void ServerMetrics::RegisterEnvMetrics() {
  steps_ = &BuildCounter()
                .Name("lander_env_steps_total")
                .Help("Env steps taken (one per env per Step request).")
                .Register(*registry_)
                .Add({});
  resets_ = &BuildCounter()
                 .Name("lander_env_resets_total")
                 .Help("Envs reset by Reset requests (autoresets count as episodes).")
                 .Register(*registry_)
                 .Add({});
  auto& episodes = BuildCounter()
                       .Name("lander_episodes_total")
                       .Help("Finished episodes by outcome.")
                       .Register(*registry_);
  episodes_[static_cast<int>(EpisodeOutcome::kLanded)] = &episodes.Add({{"outcome", "landed"}});
  episodes_[static_cast<int>(EpisodeOutcome::kCrashed)] = &episodes.Add({{"outcome", "crashed"}});
  episodes_[static_cast<int>(EpisodeOutcome::kOutOfBounds)] =
      &episodes.Add({{"outcome", "out_of_bounds"}});
  episodes_[static_cast<int>(EpisodeOutcome::kTruncated)] =
      &episodes.Add({{"outcome", "truncated"}});
  episode_return_ = &BuildHistogram()
                         .Name("lander_episode_return")
                         .Help("Undiscounted return of finished episodes.")
                         .Register(*registry_)
                         .Add({}, kReturnBuckets);
  episode_length_ = &BuildHistogram()
                         .Name("lander_episode_length_steps")
                         .Help("Length of finished episodes in env steps.")
                         .Register(*registry_)
                         .Add({}, kLengthBuckets);
}

void ServerMetrics::RegisterCapacityMetrics(int max_envs_total) {
  envs_live_ = &BuildGauge()
                    .Name("lander_envs_live")
                    .Help("Envs currently allocated on this server.")
                    .Register(*registry_)
                    .Add({});
  vectors_live_ = &BuildGauge()
                       .Name("lander_vectors_live")
                       .Help("Vectors currently allocated on this server.")
                       .Register(*registry_)
                       .Add({});
  BuildGauge()
      .Name("lander_envs_capacity")
      .Help("Most envs this server hosts at once (--max-envs).")
      .Register(*registry_)
      .Add({})
      .Set(max_envs_total);
  sessions_live_ = &BuildGauge()
                        .Name("lander_sessions_live")
                        .Help("Open Session streams.")
                        .Register(*registry_)
                        .Add({});
  reclaimed_ = &BuildCounter()
                    .Name("lander_envs_reclaimed_total")
                    .Help("Envs closed by the server because their vector's lease expired.")
                    .Register(*registry_)
                    .Add({});
  batch_size_ = &BuildHistogram()
                     .Name("lander_step_batch_size")
                     .Help("Envs stepped per Step request.")
                     .Register(*registry_)
                     .Add({}, kBatchBuckets);
}

void ServerMetrics::RegisterRpcMetrics() {
  auto& duration = BuildHistogram()
                       .Name("lander_rpc_duration_seconds")
                       .Help("Time from receiving a request to finishing its reply.")
                       .Register(*registry_);
  for (int m = 0; m < kNumMethods; ++m) {
    for (int t = 0; t < kNumTransports; ++t) {
      rpc_duration_[m][t] = &duration.Add({{"method", MethodName(static_cast<Method>(m))},
                                           {"transport", TransportName(static_cast<Transport>(t))}},
                                          kLatencyBuckets);
    }
  }
  rpc_errors_family_ = &BuildCounter()
                            .Name("lander_rpc_errors_total")
                            .Help("Requests that failed, by method, transport and status code.")
                            .Register(*registry_);
  BuildGauge()
      .Name("lander_server_info")
      .Help("Build information; the value is always 1.")
      .Register(*registry_)
      .Add({{"version", std::string(kServerVersion)}})
      .Set(1);
}

void ServerMetrics::RecordStepBatch(int num_envs) {
  steps_->Increment(num_envs);
  batch_size_->Observe(num_envs);
}

void ServerMetrics::RecordResets(int num_envs) { resets_->Increment(num_envs); }

void ServerMetrics::RecordEpisodeEnd(const EpisodeEnd& end) {
  const int outcome = static_cast<int>(end.outcome);
  if (outcome <= 0 || outcome >= static_cast<int>(episodes_.size())) return;
  episodes_[outcome]->Increment();
  episode_return_->Observe(end.episode_return);
  episode_length_->Observe(end.episode_length);
}

void ServerMetrics::RecordRequest(Method method, Transport transport, StatusCode code,
                                  double seconds) {
  const int m = static_cast<int>(method);
  const int t = static_cast<int>(transport);
  rpc_duration_[m][t]->Observe(seconds);
  if (code == StatusCode::kOk) return;
  int c = static_cast<int>(code);
  if (c < 0 || c >= kNumCodes) c = static_cast<int>(StatusCode::kUnknown);
  prometheus::Counter* counter = rpc_errors_[m][t][c].load(std::memory_order_acquire);
  if (counter == nullptr) {
    std::lock_guard<std::mutex> lock(errors_mu_);
    counter = rpc_errors_[m][t][c].load(std::memory_order_relaxed);
    if (counter == nullptr) {
      counter = &rpc_errors_family_->Add(
          {{"method", MethodName(method)},
           {"transport", TransportName(transport)},
           {"code", std::string(StatusCodeName(static_cast<StatusCode>(c)))}});
      rpc_errors_[m][t][c].store(counter, std::memory_order_release);
    }
  }
  counter->Increment();
}

void ServerMetrics::SetLive(int envs, int vectors) {
  envs_live_->Set(envs);
  vectors_live_->Set(vectors);
}

void ServerMetrics::RecordReclaimed(int envs) { reclaimed_->Increment(envs); }
void ServerMetrics::SessionOpened() { sessions_live_->Increment(); }
void ServerMetrics::SessionClosed() { sessions_live_->Decrement(); }

void ServerMetrics::RegisterRebuildMetrics() {
  auto& rebuilds = BuildCounter()
                       .Name("lander_rebuilds_total")
                       .Help("Makes with resume entries (rebuilt vectors) by result.")
                       .Register(*registry_);
  rebuilds_[static_cast<int>(RebuildResult::kOk)] = &rebuilds.Add({{"result", "ok"}});
  rebuilds_[static_cast<int>(RebuildResult::kDiverged)] = &rebuilds.Add({{"result", "diverged"}});
  rebuilds_[static_cast<int>(RebuildResult::kRefused)] = &rebuilds.Add({{"result", "refused"}});
  replayed_steps_ = &BuildCounter()
                         .Name("lander_rebuild_replayed_steps_total")
                         .Help("Env steps replayed to rebuild vectors.")
                         .Register(*registry_)
                         .Add({});
  rebuild_duration_ = &BuildHistogram()
                           .Name("lander_rebuild_duration_seconds")
                           .Help("Server time of a rebuild, validation to the last replay.")
                           .Register(*registry_)
                           .Add({}, kRebuildBuckets);
  draining_ = &BuildGauge()
                   .Name("lander_draining")
                   .Help("1 once the server drains (SIGTERM): Make is refused.")
                   .Register(*registry_)
                   .Add({});
}

void ServerMetrics::RecordRebuild(RebuildResult result, int replayed_steps, double seconds) {
  rebuilds_[static_cast<int>(result)]->Increment();
  if (result == RebuildResult::kRefused) return;
  replayed_steps_->Increment(replayed_steps);
  rebuild_duration_->Observe(seconds);
}

void ServerMetrics::SetDraining() { draining_->Set(1); }

}  // namespace lander::server
