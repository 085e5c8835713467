// Copyright 2026 The Lunar Lander Service Authors.
//
// SessionReactor serves one Session stream. Requests are executed one at a time in arrival
// order (so a pipelining client gets its replies in order); while one runs on the worker pool
// the reactor has no read outstanding, and up to kMaxQueuedReplies finished replies may wait
// for the client to read them before the reactor stops reading (back-pressure instead of
// unbounded memory). A failed request is answered in-band (SessionResponse.error) and the
// stream goes on. When the stream ends, however it ends, the session's vectors are closed.
//
// Lifetime: created by LanderServiceImpl::Session, deleted in OnDone, which gRPC calls only
// after Finish and after every started read and write has completed; Finish is called only
// when no request is running, so the worker pool never sees a deleted reactor.
//
// Thread-safety: reactions and the worker-pool completion may run concurrently; mu_ guards
// the stream state. Start* and Finish are called with mu_ held: in gRPC 1.51 they never run
// a reaction inline, and holding it keeps "nothing after Finish" simple to guarantee.

#ifndef LANDER_SERVER_SESSION_REACTOR_H_
#define LANDER_SERVER_SESSION_REACTOR_H_

#include <grpcpp/support/server_callback.h>

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/active_calls.h"
#include "server/completion.h"
#include "server/request_runner.h"
#include "server/server_metrics.h"

namespace lander::server {

// What the stream's token allows; default-constructed: everything, the server's quota.
struct SessionAuth {
  int max_envs = 0;  // the caller's quota (Caller::max_envs)
  // Non-OK for a request the token may not make: answered in-band, not run.
  std::function<Status(Method)> authorize;
  // Run once in OnDone, before the reactor is deleted (e.g. to stop tracking the stream).
  std::function<void()> on_done;
};

class SessionReactor final
    : public grpc::ServerBidiReactor<v1::SessionRequest, v1::SessionResponse>,
      public Completion {
 public:
  static constexpr size_t kMaxQueuedReplies = 16;

  // Counts itself in `active_calls` until the end of OnDone.
  SessionReactor(RequestRunner* runner, ServerMetrics* metrics, ActiveCalls* active_calls,
                 std::string client_id, uint64_t session_id, SessionAuth auth = {});

  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;
  void OnComplete(const Status& status) override;

 private:
  ~SessionReactor() override = default;

  // Runs request_ into current_. Called without mu_ held.
  void Dispatch();
  // REQUIRES: mu_ held.
  void StartReadLocked();
  void MaybeFinishLocked();
  v1::SessionResponse* TakeReplyLocked();

  RequestRunner* const runner_;
  ServerMetrics* const metrics_;
  ActiveCalls* const active_calls_;
  const std::string client_id_;
  const uint64_t session_id_;
  const SessionAuth auth_;

  v1::SessionRequest request_;  // the request being read or run
  Method method_ = Method::kGetSpec;
  std::chrono::steady_clock::time_point start_;

  std::mutex mu_;
  v1::SessionResponse* current_ = nullptr;                     // reply of the running request
  std::deque<v1::SessionResponse*> queued_;                    // finished replies not yet written
  std::vector<std::unique_ptr<v1::SessionResponse>> replies_;  // owns every reply object
  std::vector<v1::SessionResponse*> free_;
  v1::SessionResponse* writing_ = nullptr;  // the write in flight
  bool reading_ = false;
  bool running_ = false;
  bool reads_done_ = false;
  bool broken_ = false;  // cancelled, or a write failed
  bool finished_ = false;
};

}  // namespace lander::server

#endif  // LANDER_SERVER_SESSION_REACTOR_H_
