// Copyright 2026 The Lunar Lander Service Authors.
//
// RequestRunner carries out the service's requests against the env registry and the worker
// pool. Unary handlers and Session streams both go through it, so validation, errors,
// ownership and metrics are the same on both transports.
//
// Make, Close and GetSpec are cheap and answer inline, except a Make with resume entries,
// whose replays run on the pool in the caller's queue, one env per task. Reset, Step and Render run
// on the worker pool, in the queue of the caller's client id (the pool serves clients round robin,
// a batch split into tasks of at most Scheduling::max_envs_per_task envs): the caller's
// thread only validates (so a bad request changes nothing) and enqueues; the worker that
// finishes last fills the response and calls Completion::OnComplete. The request and response
// objects must stay valid until then. Reset and Step of at most Scheduling::inline_max_envs
// envs run on the caller's thread instead, and complete before the method returns.
//
// Thread-safety: all methods may be called from any thread.

#ifndef LANDER_SERVER_REQUEST_RUNNER_H_
#define LANDER_SERVER_REQUEST_RUNNER_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string_view>

#include "lander/v1/lander.pb.h"
#include "server/completion.h"
#include "server/env_registry.h"
#include "server/server_config.h"
#include "server/server_metrics.h"
#include "server/sim/worker_pool.h"

namespace lander::server {

// Who is asking: the client id owns vectors and counts against its quota; a non-zero session
// id ties the vectors it makes to that Session stream; max_envs > 0 replaces the server's
// per-client quota for this client (a token's max_envs).
struct Caller {
  std::string_view client_id;
  uint64_t session_id = 0;
  int max_envs = 0;
};

class RequestRunner {
 public:
  // All pointers must outlive the runner. `metrics` may be null.
  RequestRunner(const ServerLimits& limits, EnvRegistry* registry, WorkerPool* pool,
                ServerMetrics* metrics, const Scheduling& scheduling = {});

  void GetSpec(v1::Spec* spec) const;
  // A Make without resume entries completes before it returns. With them (a rebuild, see
  // lander.proto's MakeRequest.resume) the envs are replayed on the pool; any refusal or
  // divergence leaves nothing allocated. UNAVAILABLE once the server drains.
  void Make(const Caller& caller, const v1::MakeRequest& request, v1::MakeResponse* response,
            Completion* completion);
  Status Close(const Caller& caller, const v1::CloseRequest& request);

  void Reset(const Caller& caller, const v1::ResetRequest& request, v1::ResetResponse* response,
             Completion* completion);
  void Step(const Caller& caller, const v1::StepRequest& request, v1::StepResponse* response,
            Completion* completion);
  void Render(const Caller& caller, const v1::RenderRequest& request, v1::RenderResponse* response,
              Completion* completion);

  // Closes the vectors of a Session stream that has ended.
  void CloseSession(uint64_t session_id);

  // From now on Make is refused (UNAVAILABLE) and replies say the server is going away
  // (SessionResponse.draining, the x-lander-draining trailer). Irreversible.
  void StartDraining() { draining_.store(true, std::memory_order_relaxed); }
  bool draining() const { return draining_.load(std::memory_order_relaxed); }

 private:
  struct Rebuild;
  // A Make without resume entries. On success *made (if non-null) is the new vector, held.
  Status MakeNow(const Caller& caller, const v1::MakeRequest& request, v1::MakeResponse* response,
                 std::shared_ptr<Vector>* made);
  void StartRebuild(const Caller& caller, const v1::MakeRequest& request,
                    v1::MakeResponse* response, Completion* completion);
  void ReplayRange(Vector* vector, Rebuild* rebuild, int begin, int end);
  void FinishRebuild(Vector* vector, const Rebuild& rebuild);
  // Copies the EpisodeStart of every env whose episode began in the last range call.
  static void CopyEpisodeStarts(const Vector& vector,
                                google::protobuf::RepeatedPtrField<v1::EpisodeStart>* out);
  // Takes exclusive use of the vector for the caller; on failure completes the request with
  // the registry's status and returns null.
  std::shared_ptr<Vector> AcquireOrComplete(const Caller& caller, uint64_t vector_id,
                                            Completion* completion);
  // If `status` is an error, gives the vector back and completes the request with it (false);
  // otherwise binds the request's response and completion to the vector, which `self` keeps
  // alive until EndRequest (true).
  bool HoldOrRefuse(std::shared_ptr<Vector> held, const Status& status,
                    google::protobuf::Message* response, Completion* completion);
  // Hands the held vector to the pool's completion; ends the request.
  void FinishReset(Vector* vector);
  void FinishStep(Vector* vector);
  void EndRequest(Vector* vector, const Status& status);
  // Runs body over the held vector's envs, then finish: inline for a small batch, otherwise
  // on the pool in the caller's queue.
  template <typename Body, typename Finish>
  void RunBatch(const Caller& caller, Vector* vector, Body body, Finish finish);

  const ServerLimits limits_;
  const Scheduling scheduling_;
  EnvRegistry* const registry_;
  WorkerPool* const pool_;
  ServerMetrics* const metrics_;
  std::atomic<bool> draining_{false};
};

}  // namespace lander::server

#endif  // LANDER_SERVER_REQUEST_RUNNER_H_
