// Copyright 2026 The Lunar Lander Service Authors.
//
// EnvRegistry holds the server's vectors (each an EnvBatch) under unguessable 64-bit handles,
// enforces the capacity limits, and reclaims leased vectors that sit idle.
//
// Ownership: a vector belongs to the client id that made it. A request from any other client
// gets NOT_FOUND, exactly as for a handle that never existed, so handles cannot be probed.
// Vectors made on a Session stream carry the session's id and are closed by CloseSession;
// vectors made by unary Make carry session id 0 and hold a lease: the reaper closes them once
// no request has touched them for ServerLimits::lease_timeout_seconds.
//
// Exclusive use: a request works on a vector only between Acquire and Release. Acquire of a
// vector another request holds is ABORTED (unary requests on one vector must not overlap);
// Close of a held vector is ABORTED too. The reaper never reclaims a held vector.
//
// Thread-safety: all methods may be called from any thread. A Vector's fields other than its
// atomics are used only by the request that holds it.

#ifndef LANDER_SERVER_ENV_REGISTRY_H_
#define LANDER_SERVER_ENV_REGISTRY_H_

#include <google/protobuf/message.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <vector>

#include "server/completion.h"
#include "server/periodic_task.h"
#include "server/server_config.h"
#include "server/server_metrics.h"
#include "server/sim/env_batch.h"
#include "server/sim/status.h"

namespace lander::server {

// One vector of envs and the buffers its requests reuse, so a step allocates nothing here.
struct Vector {
  uint64_t id = 0;
  std::string owner;
  uint64_t session_id = 0;  // 0: made by unary Make, leased
  std::unique_ptr<EnvBatch> batch;
  // Reset and Step replies carry EpisodeStart entries (MakeRequest.journal or resume).
  bool journal = false;
  uint64_t spec_fingerprint = 0;  // resume.h's SpecFingerprint, written into them

  // Used only by the request holding the vector.
  VectorStep result;
  std::vector<EpisodeEnd> ends;
  ResetArgs reset_args;
  // Set while a request runs on the pool: keeps the vector alive if it is closed meanwhile
  // (e.g. its session ended), and lets the pool's completion find its request.
  std::shared_ptr<Vector> self;
  Completion* completion = nullptr;
  google::protobuf::Message* response = nullptr;

  std::atomic<bool> busy{false};
  std::atomic<int64_t> last_used_ns{0};  // steady_clock, for the lease
};

class EnvRegistry {
 public:
  using Clock = std::chrono::steady_clock;

  // `metrics` may be null; otherwise it must outlive the registry.
  EnvRegistry(const ServerLimits& limits, ServerMetrics* metrics);
  ~EnvRegistry();  // stops the reaper

  EnvRegistry(const EnvRegistry&) = delete;
  EnvRegistry& operator=(const EnvRegistry&) = delete;

  // Starts the background thread that reclaims expired leases (no-op without a lease).
  void StartReaper();
  // Stops and joins it (idempotent). Call before destroying what the disposer uses.
  void StopReaper();

  // Where closed vectors go to be destroyed, outside the registry's lock. Destroying a vector
  // frees its Box2D worlds (milliseconds for a big batch), so the server hands them to its
  // worker pool rather than keep a gRPC thread busy. Default: destroyed on the calling thread.
  // REQUIRES: called before the registry is shared between threads.
  void SetDisposer(std::function<void(std::shared_ptr<Vector>)> disposer);

  // Makes a vector for `client`. INVALID_ARGUMENT for bad options or num_envs < 1;
  // RESOURCE_EXHAUSTED over the batch limit, the per-client quota or the total capacity.
  // `client_quota` > 0 replaces ServerLimits::max_envs_per_client for this call (a token's
  // max_envs).
  Status Create(std::string_view client, uint64_t session_id, const VectorEnvSpec& spec,
                std::shared_ptr<Vector>* out, int client_quota = 0);

  // Takes exclusive use of vector `id` for `client` and renews its lease. NOT_FOUND if it
  // does not exist or belongs to another client; ABORTED if another request holds it.
  Status Acquire(std::string_view client, uint64_t id, std::shared_ptr<Vector>* out);
  // Ends the use begun by Acquire (also renews the lease). Safe after the vector was closed.
  void Release(Vector* vector);

  // NOT_FOUND as Acquire; ABORTED if a request holds the vector.
  Status Close(std::string_view client, uint64_t id);
  // Closes every vector made on session `session_id` (held ones too: their request finishes
  // on its own copy). Returns the number of envs freed.
  int CloseSession(uint64_t session_id);

  // Closes leased vectors idle since before now - lease. Returns the envs reclaimed.
  int ReapExpired(Clock::time_point now);

  int envs_live() const;
  // Vectors made with a journal (their clients can rebuild them elsewhere).
  int journaled_vectors_live() const;

 private:
  static int64_t ToNanos(Clock::time_point t);
  using VectorMap = std::unordered_map<uint64_t, std::shared_ptr<Vector>>;
  // REQUIRES: mu_ held. Frees the vector's capacity and moves it from the map to `closed`.
  void EraseLocked(VectorMap::iterator it, std::vector<std::shared_ptr<Vector>>* closed);
  // Hands closed vectors to the disposer. REQUIRES: mu_ not held.
  void Dispose(std::vector<std::shared_ptr<Vector>>* closed);
  uint64_t NewHandleLocked();

  const ServerLimits limits_;
  ServerMetrics* const metrics_;

  std::function<void(std::shared_ptr<Vector>)> disposer_;
  mutable std::mutex mu_;
  VectorMap vectors_;                                     // guarded by mu_
  std::unordered_map<std::string, int> envs_per_client_;  // guarded by mu_
  int envs_total_ = 0;                                    // guarded by mu_

  PeriodicTask reaper_;  // declared last: stopped before the members its task uses go
};

}  // namespace lander::server

#endif  // LANDER_SERVER_ENV_REGISTRY_H_
