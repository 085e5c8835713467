// Copyright 2026 The Lunar Lander Service Authors.
//
// Conversions between the simulator's types (server/sim) and the wire messages of
// lander/v1/lander.proto, for the client side. Replies are checked against the vector's
// shape; a reply of the wrong shape is INTERNAL (a server/client contract mismatch), never a
// crash.

#ifndef LANDER_CLIENT_WIRE_H_
#define LANDER_CLIENT_WIRE_H_

#include <grpcpp/support/status.h>

#include <cstdint>
#include <span>

#include "lander/v1/lander.pb.h"
#include "server/sim/status.h"
#include "server/sim/vector_env.h"

namespace lander::wire {

// Every field is sent explicitly, so the server applies exactly the client's values.
void ToProto(const EnvOptions& options, v1::EnvOptions* out);
v1::AutoresetMode ToProto(AutoresetMode mode);
void ToProto(const VectorEnvSpec& spec, v1::MakeRequest* out);
void ToProto(uint64_t vector_id, const ResetArgs& args, v1::ResetRequest* out);
// Replaces the actions of `out` (keeps its vector_id).
void SetDiscreteActions(std::span<const int32_t> actions, v1::StepRequest* out);
void SetContinuousActions(std::span<const float> actions, v1::StepRequest* out);

// Reset replies carry observations only: rewards are 0 and all flags cleared, as
// VectorEnv::Reset defines.
Status FromProto(const v1::ResetResponse& reply, int num_envs, VectorStep* out);
// Expands the packed final observations (one row per finished env) into rows by env index.
Status FromProto(const v1::StepResponse& reply, int num_envs, VectorStep* out);

Status FromGrpc(const grpc::Status& status);
Status FromProto(const v1::Error& error);

}  // namespace lander::wire

#endif  // LANDER_CLIENT_WIRE_H_
