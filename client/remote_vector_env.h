// Copyright 2026 The Lunar Lander Service Authors.
//
// RemoteVectorEnv is the VectorEnv interface over one Session stream to lander-server: Create
// opens the stream and makes the vector on it, Reset/Step are session requests, and the
// destructor closes the vector and ends the stream. A trainer written against VectorEnv runs
// unchanged on a RemoteVectorEnv or a LocalVectorEnv; the same seeds and actions give
// bit-identical results on both.
//
// Errors are the server's statuses (INVALID_ARGUMENT for a wrong action count, and so on; see
// lander.proto). A refused request changes nothing and the env stays usable. A broken stream
// (server gone, connection lost) is UNAVAILABLE, for this call and every later one: the envs
// died with the stream, so make a new RemoteVectorEnv.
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

#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include "client/session.h"
#include "lander/v1/lander.pb.h"
#include "server/sim/vector_env.h"

namespace lander {

class RemoteVectorEnv final : public VectorEnv {
 public:
  // Opens a session on `channel` and makes `spec` on it. On error *out is untouched; the
  // status is the server's (e.g. RESOURCE_EXHAUSTED over quota) or UNAVAILABLE.
  static Status Create(const std::shared_ptr<grpc::Channel>& channel, const VectorEnvSpec& spec,
                       std::unique_ptr<RemoteVectorEnv>* out);

  // Use Create; this adopts a session on which vector `id` of `spec` has been made.
  RemoteVectorEnv(std::unique_ptr<Session> session, const VectorEnvSpec& spec, uint64_t id,
                  std::string peer);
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
  int pending() const { return session_->pending(); }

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

 private:
  Status CheckUsable(bool needs_idle) const;

  std::unique_ptr<Session> session_;
  const VectorEnvSpec spec_;
  const uint64_t vector_id_;
  const std::string peer_;
  bool closed_ = false;
  // Reused across calls: after the first step they hold the capacity a batch needs.
  v1::SessionRequest request_;
  v1::SessionResponse response_;
};

}  // namespace lander

#endif  // LANDER_CLIENT_REMOTE_VECTOR_ENV_H_
