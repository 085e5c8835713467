// Copyright 2026 The Lunar Lander Service Authors.

#include "server/env_registry.h"

#include <spdlog/spdlog.h>
#include <sys/random.h>

#include <algorithm>
#include <cerrno>
#include <random>
#include <string>

namespace lander::server {
namespace {

Status NotFound(uint64_t id) {
  return Status::NotFound("no vector " + std::to_string(id) +
                          " for this client: it was closed, its lease expired, its session "
                          "ended, or it never existed (vectors are private to the client id "
                          "that made them); make a new one");
}

}  // namespace

EnvRegistry::EnvRegistry(const ServerLimits& limits, ServerMetrics* metrics)
    : limits_(limits), metrics_(metrics) {}

EnvRegistry::~EnvRegistry() { StopReaper(); }

void EnvRegistry::StopReaper() { reaper_.Stop(); }

void EnvRegistry::SetDisposer(std::function<void(std::shared_ptr<Vector>)> disposer) {
  disposer_ = std::move(disposer);
}

void EnvRegistry::Dispose(std::vector<std::shared_ptr<Vector>>* closed) {
  if (disposer_) {
    for (auto& vector : *closed) disposer_(std::move(vector));
  }
  closed->clear();
}

int64_t EnvRegistry::ToNanos(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

void EnvRegistry::StartReaper() {
  if (limits_.lease_timeout_seconds <= 0) return;
  // Checking a few times per lease keeps the overshoot small without busy polling.
  const auto period =
      std::clamp(std::chrono::duration<double>(limits_.lease_timeout_seconds / 4.0),
                 std::chrono::duration<double>(0.01), std::chrono::duration<double>(1.0));
  reaper_.Start(period, [this] { ReapExpired(Clock::now()); });
}

uint64_t EnvRegistry::NewHandleLocked() {
  while (true) {
    uint64_t id = 0;
    if (getrandom(&id, sizeof id, 0) != static_cast<ssize_t>(sizeof id)) {
      // getrandom cannot fail for 8 bytes once the pool is initialised; keep a fallback.
      static thread_local std::mt19937_64 fallback(std::random_device{}());
      id = fallback();
    }
    if (id != 0 && !vectors_.contains(id)) return id;
  }
}

Status EnvRegistry::Create(std::string_view client, uint64_t session_id, const VectorEnvSpec& spec,
                           std::shared_ptr<Vector>* out, int client_quota) {
  const int n = spec.num_envs;
  const int quota = client_quota > 0 ? client_quota : limits_.max_envs_per_client;
  if (n < 1) {
    return Status::InvalidArgument("num_envs = " + std::to_string(n) + " must be at least 1");
  }
  if (n > limits_.max_envs_per_vector) {
    return Status::ResourceExhausted(
        "num_envs = " + std::to_string(n) + " exceeds this server's maximum of " +
        std::to_string(limits_.max_envs_per_vector) +
        " envs per vector (--max-batch); make several smaller vectors");
  }
  auto check_capacity = [&]() -> Status {
    if (envs_total_ + n > limits_.max_envs_total) {
      return Status::ResourceExhausted(
          "server is at capacity: " + std::to_string(envs_total_) + " of " +
          std::to_string(limits_.max_envs_total) + " envs in use, cannot make " +
          std::to_string(n) +
          " more; close vectors you no longer need, ask for fewer envs, "
          "or use another server");
    }
    if (quota > 0) {
      auto it = envs_per_client_.find(std::string(client));
      const int used = it == envs_per_client_.end() ? 0 : it->second;
      if (used + n > quota) {
        return Status::ResourceExhausted(
            "client quota exceeded: this client holds " + std::to_string(used) + " of its " +
            std::to_string(quota) + " envs, cannot make " + std::to_string(n) +
            " more; close vectors you no longer need or ask for fewer envs");
      }
    }
    return Status::Ok();
  };
  {
    std::lock_guard<std::mutex> lock(mu_);
    LANDER_RETURN_IF_ERROR(check_capacity());
  }
  // Building the envs is cheap (no Box2D world before the first reset), but done unlocked.
  auto vector = std::make_shared<Vector>();
  LANDER_RETURN_IF_ERROR(EnvBatch::Create(spec, &vector->batch));
  vector->owner = std::string(client);
  vector->session_id = session_id;
  vector->result.Resize(n);
  vector->ends.resize(n);
  vector->last_used_ns.store(ToNanos(Clock::now()), std::memory_order_relaxed);

  std::lock_guard<std::mutex> lock(mu_);
  LANDER_RETURN_IF_ERROR(check_capacity());  // others may have made vectors meanwhile
  vector->id = NewHandleLocked();
  vectors_.emplace(vector->id, vector);
  envs_total_ += n;
  envs_per_client_[vector->owner] += n;
  if (metrics_ != nullptr) metrics_->SetLive(envs_total_, static_cast<int>(vectors_.size()));
  *out = std::move(vector);
  return Status::Ok();
}

Status EnvRegistry::Acquire(std::string_view client, uint64_t id, std::shared_ptr<Vector>* out) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = vectors_.find(id);
  if (it == vectors_.end() || it->second->owner != client) return NotFound(id);
  Vector& vector = *it->second;
  if (vector.busy.exchange(true, std::memory_order_acquire)) {
    return Status::Aborted("vector " + std::to_string(id) +
                           " is busy with another request; requests on one vector must not "
                           "overlap: wait for the reply before sending the next (or use a "
                           "Session stream, which orders them)");
  }
  vector.last_used_ns.store(ToNanos(Clock::now()), std::memory_order_relaxed);
  *out = it->second;
  return Status::Ok();
}

void EnvRegistry::Release(Vector* vector) {
  vector->last_used_ns.store(ToNanos(Clock::now()), std::memory_order_relaxed);
  vector->busy.store(false, std::memory_order_release);
}

Status EnvRegistry::Close(std::string_view client, uint64_t id) {
  std::vector<std::shared_ptr<Vector>> closed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = vectors_.find(id);
    if (it == vectors_.end() || it->second->owner != client) return NotFound(id);
    if (it->second->busy.load(std::memory_order_acquire)) {
      return Status::Aborted("vector " + std::to_string(id) +
                             " is busy with another request; close it after that reply");
    }
    EraseLocked(it, &closed);
  }
  Dispose(&closed);
  return Status::Ok();
}

int EnvRegistry::CloseSession(uint64_t session_id) {
  if (session_id == 0) return 0;
  std::vector<std::shared_ptr<Vector>> closed;
  int freed = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = vectors_.begin(); it != vectors_.end();) {
      auto next = std::next(it);
      if (it->second->session_id == session_id) {
        freed += it->second->batch->num_envs();
        EraseLocked(it, &closed);
      }
      it = next;
    }
  }
  Dispose(&closed);
  return freed;
}

int EnvRegistry::ReapExpired(Clock::time_point now) {
  if (limits_.lease_timeout_seconds <= 0) return 0;
  const int64_t cutoff = ToNanos(now) - static_cast<int64_t>(limits_.lease_timeout_seconds * 1e9);
  int reclaimed = 0;
  int vectors = 0;
  std::vector<std::shared_ptr<Vector>> closed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = vectors_.begin(); it != vectors_.end();) {
      auto next = std::next(it);
      Vector& v = *it->second;
      if (v.session_id == 0 && !v.busy.load(std::memory_order_acquire) &&
          v.last_used_ns.load(std::memory_order_relaxed) < cutoff) {
        reclaimed += v.batch->num_envs();
        ++vectors;
        EraseLocked(it, &closed);
      }
      it = next;
    }
  }
  Dispose(&closed);
  if (reclaimed > 0) {
    if (metrics_ != nullptr) metrics_->RecordReclaimed(reclaimed);
    spdlog::info("lease expired: reclaimed {} vector(s), {} env(s)", vectors, reclaimed);
  }
  return reclaimed;
}

void EnvRegistry::EraseLocked(VectorMap::iterator it,
                              std::vector<std::shared_ptr<Vector>>* closed) {
  const int n = it->second->batch->num_envs();
  envs_total_ -= n;
  auto client = envs_per_client_.find(it->second->owner);
  if (client != envs_per_client_.end() && (client->second -= n) <= 0) {
    envs_per_client_.erase(client);
  }
  closed->push_back(std::move(it->second));
  vectors_.erase(it);
  if (metrics_ != nullptr) metrics_->SetLive(envs_total_, static_cast<int>(vectors_.size()));
}

int EnvRegistry::envs_live() const {
  std::lock_guard<std::mutex> lock(mu_);
  return envs_total_;
}

int EnvRegistry::journaled_vectors_live() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(std::count_if(vectors_.begin(), vectors_.end(),
                                        [](const auto& entry) { return entry.second->journal; }));
}

}  // namespace lander::server
