// Copyright 2026 The Lunar Lander Service Authors.
//
// RemoteVectorEnv is the VectorEnv interface over one Session stream to lander-server: Create
// opens the stream and makes the vector on it, Reset/Step are session requests, and the
// destructor closes the vector and ends the stream. A trainer written against VectorEnv runs
// unchanged on a RemoteVectorEnv or a LocalVectorEnv; the same seeds and actions give
// bit-identical results on both.
//
// Errors are the server's statuses (INVALID_ARGUMENT for a wrong action count, and so on; see
// lander.proto). A refused request changes nothing and the env stays usable.
//
// Resume (ResumeOptions, on by default): the vector is made with a journal (client/journal.h)
// and when its stream breaks, the server restarts, or a request is UNAVAILABLE, the env opens
// a new session (on ResumeOptions::reconnect's channel, else the same channel), makes the
// vector again with MakeRequest.resume, re-sends the unanswered requests in order, and
// finishes the call: the caller sees latency, not an error. A reply marked draining moves the
// vector the same way at the next idle moment. Retries back off from 50 ms to 1 s within
// ResumeOptions::timeout; a fault that outlasts it, a rebuild the server refuses (another
// build: FAILED_PRECONDITION), or a vector that cannot be described (a server without
// journals, an env never reset) gives today's behaviour. Without resume, or then, a broken
// stream is UNAVAILABLE for this call and every later one: the envs died with the stream, so
// make a new RemoteVectorEnv. Render is not re-sent: it fails once, the next call rebuilds.
//
// Pipelining: SendStep*/SendReset queue a request without waiting and Receive returns the
// results in request order, so the next batch can be on the wire or in the server's physics
// while the previous reply is being used. The blocking Reset/Step are Send + Receive and need
// no request pending.
//
// Thread-safety: as VectorEnv, one thread at a time. Distinct RemoteVectorEnvs (even on one
// channel) may be used from different threads.

#ifndef LANDER_CLIENT_REMOTE_VECTOR_ENV_H_
#define LANDER_CLIENT_REMOTE_VECTOR_ENV_H_

#include <grpcpp/channel.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "client/journal.h"
#include "client/session.h"
#include "lander/v1/lander.pb.h"
#include "server/sim/vector_env.h"

namespace lander {

// Totals over the RemoteVectorEnvs that share one (thread-safe).
struct RecoveryCounters {
  std::atomic<int64_t> rebuilds{0};        // vectors rebuilt on a new session
  std::atomic<int64_t> moves{0};           // of those, the ones that left a draining server
  std::atomic<int64_t> replayed_steps{0};  // actions the rebuilds replayed, all envs
  std::atomic<int64_t> failures{0};        // faults a rebuild could not cure (caller saw them)
  std::atomic<int64_t> rebuild_micros{0};  // from each fault to its rebuilt vector
};

struct ResumeOptions {
  bool enabled = true;
  // Bound on one recovery, retries and backoff included.
  std::chrono::milliseconds timeout = std::chrono::seconds(30);
  // The channel of attempt n = 0, 1, ... of a rebuild (a move off a draining server starts
  // at 1). Empty: the channel given to Create. A list of replicas rotated by n lets a
  // rebuild skip a dead one at once. With it, Create retries UNAVAILABLE as a rebuild does.
  std::function<std::shared_ptr<grpc::Channel>(int attempt)> reconnect;
  std::shared_ptr<RecoveryCounters> counters;  // may be null
  // Bound on each reply (Session::Open), with resume on or off: a server that goes silent
  // without closing the connection breaks the stream after it, so with resume the vector is
  // rebuilt elsewhere and without it the call fails UNAVAILABLE instead of waiting for ever.
  // Zero: no bound (only keepalive, if on, notices a silent peer).
  std::chrono::milliseconds reply_timeout = std::chrono::seconds(60);
};

class RemoteVectorEnv final : public VectorEnv {
 public:
  // Opens a session on `channel` and makes `spec` on it. On error *out is untouched; the
  // status is the server's (e.g. RESOURCE_EXHAUSTED over quota) or UNAVAILABLE.
  static Status Create(const std::shared_ptr<grpc::Channel>& channel, const VectorEnvSpec& spec,
                       std::unique_ptr<RemoteVectorEnv>* out);
  static Status Create(const std::shared_ptr<grpc::Channel>& channel, const VectorEnvSpec& spec,
                       const ResumeOptions& resume, std::unique_ptr<RemoteVectorEnv>* out);

  // Use Create.
  RemoteVectorEnv(std::shared_ptr<grpc::Channel> channel, const VectorEnvSpec& spec,
                  const ResumeOptions& resume);
  // Drains pending replies, closes the vector and ends the stream.
  ~RemoteVectorEnv() override;

  const VectorEnvSpec& spec() const override { return spec_; }
  Status Reset(const ResetArgs& args, VectorStep* out) override;
  Status StepDiscrete(std::span<const int32_t> actions, VectorStep* out) override;
  Status StepContinuous(std::span<const float> actions, VectorStep* out) override;

  // Pipelined forms. `last_of_burst` as Session::Send: false only when another request
  // follows immediately.
  Status SendReset(const ResetArgs& args, bool last_of_burst = true);
  Status SendStepDiscrete(std::span<const int32_t> actions, bool last_of_burst = true);
  Status SendStepContinuous(std::span<const float> actions, bool last_of_burst = true);
  // The result of the oldest pending request, which must have been a reset or a step.
  Status Receive(VectorStep* out);
  int pending() const { return static_cast<int>(inflight_count_); }

  // A frame of env `env_index` (Gymnasium's rgb_array picture, 600 x 400, PNG or raw RGB) from
  // the server's Render, in the stream. The vector must be made with options.render; each call
  // ages the env's engine particles by one frame, as Gymnasium's render() does. Blocking, like
  // Reset and Step.
  Status Render(int env_index, v1::ImageFormat format, v1::RenderResponse* out);

  // Closes the vector and ends the stream now, returning how that went (the destructor does
  // the same and drops the status). Later calls fail with FAILED_PRECONDITION.
  Status Close();

  uint64_t vector_id() const { return vector_id_; }
  // The server's address as gRPC saw it ("ipv4:127.0.0.1:50051"), e.g. to see which replica
  // a round-robin channel picked.
  const std::string& peer() const { return peer_; }

  // Rebuilds so far (moves included), for tests and logs.
  int64_t rebuilds() const { return rebuilds_; }

 private:
  using Clock = std::chrono::steady_clock;

  Status CheckUsable(bool needs_idle);
  bool ShouldRebuild(const Status& status) const;
  // The slot the next request is written into; Commit makes it pending.
  v1::SessionRequest& NextSlot();
  Status Dispatch(bool last_of_burst);
  void DropIfBroken();
  Status ReceiveReply();
  Status Record(const v1::SessionRequest& sent);
  // Makes the vector on a new session (resumed from the journal once it has been used) and
  // re-sends the pending requests; on success the new session replaces the old one.
  Status Rebuild(int attempt);
  // Rebuild with backoff until it works, is refused, or `resume_.timeout` passes; returns
  // OK or `cause` with the reason appended.
  Status Recover(const Status& cause, int first_attempt, bool count);
  void MaybeMove();
  void CountRebuild(Clock::time_point since, int64_t replayed, bool move);

  std::shared_ptr<grpc::Channel> channel_;
  const ResumeOptions resume_;
  std::unique_ptr<Session> session_;
  const VectorEnvSpec spec_;
  uint64_t vector_id_ = 0;
  std::string peer_;
  bool closed_ = false;
  std::optional<VectorJournal> journal_;  // with resume
  // Requests sent and not yet answered, oldest at inflight_head_ (a ring that grows to the
  // deepest pipeline used, then reuses its messages' capacity).
  std::vector<v1::SessionRequest> inflight_;
  size_t inflight_head_ = 0;
  size_t inflight_count_ = 0;
  bool draining_ = false;
  int move_attempts_ = 0;
  Clock::time_point next_move_;
  int64_t rebuilds_ = 0;
  // Reused across calls: after the first step they hold the capacity a batch needs.
  v1::SessionRequest request_;
  v1::SessionResponse response_;
};

}  // namespace lander

#endif  // LANDER_CLIENT_REMOTE_VECTOR_ENV_H_
