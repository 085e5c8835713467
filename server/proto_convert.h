// Copyright 2026 The Lunar Lander Service Authors.
//
// Conversions between the wire messages (lander.v1) and the simulator's types, and from
// lander::Status to grpc::Status. Output messages are overwritten in place so that reused
// messages keep their capacity (no allocation per step once warm).

#ifndef LANDER_SERVER_PROTO_CONVERT_H_
#define LANDER_SERVER_PROTO_CONVERT_H_

#include <grpcpp/support/status.h>

#include "lander/v1/lander.pb.h"
#include "server/server_config.h"
#include "server/sim/status.h"
#include "server/sim/vector_env.h"

namespace lander::server {

grpc::Status ToGrpcStatus(const Status& status);

// Gymnasium's defaults for unset fields. INVALID_ARGUMENT for an unknown autoreset mode or
// options lander::ValidateOptions refuses. Does not check num_envs (the registry does).
Status ToVectorEnvSpec(const v1::MakeRequest& request, VectorEnvSpec* spec);

// Reuses `args`' buffers. Checks only what the wire can say wrongly (seed and seeds both
// set); counts are checked by EnvBatch::PrepareReset.
Status ToResetArgs(const v1::ResetRequest& request, ResetArgs* args);

void ToResetResponse(const VectorStep& result, v1::ResetResponse* response);
void ToStepResponse(const VectorStep& result, AutoresetMode mode, v1::StepResponse* response);

void FillSpec(const ServerLimits& limits, v1::Spec* spec);

}  // namespace lander::server

#endif  // LANDER_SERVER_PROTO_CONVERT_H_
