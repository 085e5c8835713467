// Copyright 2026 The Lunar Lander Service Authors.
//
// LanderClient wraps the unary RPCs of lander.v1.LanderService and the standard gRPC health
// check, with per-call deadlines and lander::Status errors carrying the server's code and
// message. Vectors made here are leased: the server reclaims them after its idle timeout
// (VectorHandle::lease_timeout_seconds), and later calls on them are NOT_FOUND.
//
// For stepping in a loop prefer RemoteVectorEnv: one stream, no per-call setup, about half
// the round trip.
//
// Thread-safety: all methods may be called concurrently from any thread (each call has its own
// context), but the server refuses overlapping calls on one vector with ABORTED.

#ifndef LANDER_CLIENT_LANDER_CLIENT_H_
#define LANDER_CLIENT_LANDER_CLIENT_H_

#include <grpcpp/channel.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "grpc/health/v1/health.grpc.pb.h"
#include "lander/v1/lander.grpc.pb.h"
#include "server/sim/vector_env.h"

namespace lander {

// A vector made by unary Make.
struct VectorHandle {
  uint64_t vector_id = 0;
  int num_envs = 0;
  double lease_timeout_seconds = 0.0;
};

enum class ServingStatus { kUnknown = 0, kServing = 1, kNotServing = 2, kServiceUnknown = 3 };
const char* ServingStatusName(ServingStatus status);

class LanderClient {
 public:
  // `timeout` is the deadline of every call; zero means none.
  explicit LanderClient(std::shared_ptr<grpc::Channel> channel,
                        std::chrono::milliseconds timeout = std::chrono::seconds(10));

  Status GetSpec(v1::Spec* out);
  Status Make(const VectorEnvSpec& spec, VectorHandle* out);
  Status Reset(const VectorHandle& vector, const ResetArgs& args, VectorStep* out);
  Status StepDiscrete(const VectorHandle& vector, std::span<const int32_t> actions,
                      VectorStep* out);
  Status StepContinuous(const VectorHandle& vector, std::span<const float> actions,
                        VectorStep* out);
  Status Close(const VectorHandle& vector);
  Status Render(const VectorHandle& vector, int env_index, v1::ImageFormat format,
                v1::RenderResponse* out);

  // grpc.health.v1.Health/Check for `service` ("" = the whole server). UNAVAILABLE when no
  // server answers, DEADLINE_EXCEEDED past `timeout`, NOT_FOUND for an unknown service.
  Status CheckHealth(const std::string& service, std::chrono::milliseconds timeout,
                     ServingStatus* out);

  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

 private:
  void Prepare(grpc::ClientContext* context) const;
  // The Step RPC shared by StepDiscrete and StepContinuous, `request` holding the actions.
  Status SendStep(const VectorHandle& vector, v1::StepRequest* request, VectorStep* out);

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::LanderService::Stub> stub_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_stub_;
  std::chrono::milliseconds timeout_;
};

}  // namespace lander

#endif  // LANDER_CLIENT_LANDER_CLIENT_H_
