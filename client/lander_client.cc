// Copyright 2026 The Lunar Lander Service Authors.

#include "client/lander_client.h"

#include <grpcpp/client_context.h>

#include <utility>

#include "client/wire.h"

namespace lander {

const char* ServingStatusName(ServingStatus status) {
  switch (status) {
    case ServingStatus::kUnknown:
      return "UNKNOWN";
    case ServingStatus::kServing:
      return "SERVING";
    case ServingStatus::kNotServing:
      return "NOT_SERVING";
    case ServingStatus::kServiceUnknown:
      return "SERVICE_UNKNOWN";
  }
  return "UNKNOWN";
}

LanderClient::LanderClient(std::shared_ptr<grpc::Channel> channel,
                           std::chrono::milliseconds timeout)
    : channel_(std::move(channel)),
      stub_(v1::LanderService::NewStub(channel_)),
      health_stub_(grpc::health::v1::Health::NewStub(channel_)),
      timeout_(timeout) {}

void LanderClient::Prepare(grpc::ClientContext* context) const {
  if (timeout_.count() > 0) context->set_deadline(std::chrono::system_clock::now() + timeout_);
}

Status LanderClient::GetSpec(v1::Spec* out) {
  grpc::ClientContext context;
  Prepare(&context);
  return wire::FromGrpc(stub_->GetSpec(&context, v1::GetSpecRequest(), out));
}

Status LanderClient::Make(const VectorEnvSpec& spec, VectorHandle* out) {
  v1::MakeRequest request;
  wire::ToProto(spec, &request);
  v1::MakeResponse response;
  grpc::ClientContext context;
  Prepare(&context);
  LANDER_RETURN_IF_ERROR(wire::FromGrpc(stub_->Make(&context, request, &response)));
  if (response.num_envs() != spec.num_envs) {
    return Status::Internal("server made " + std::to_string(response.num_envs()) +
                            " envs, asked for " + std::to_string(spec.num_envs));
  }
  *out = VectorHandle{response.vector_id(), response.num_envs(), response.lease_timeout_seconds()};
  return Status::Ok();
}

Status LanderClient::Reset(const VectorHandle& vector, const ResetArgs& args, VectorStep* out) {
  v1::ResetRequest request;
  wire::ToProto(vector.vector_id, args, &request);
  v1::ResetResponse response;
  grpc::ClientContext context;
  Prepare(&context);
  LANDER_RETURN_IF_ERROR(wire::FromGrpc(stub_->Reset(&context, request, &response)));
  return wire::FromProto(response, vector.num_envs, out);
}

Status LanderClient::StepDiscrete(const VectorHandle& vector, std::span<const int32_t> actions,
                                  VectorStep* out) {
  v1::StepRequest request;
  wire::SetDiscreteActions(actions, &request);
  return SendStep(vector, &request, out);
}

Status LanderClient::StepContinuous(const VectorHandle& vector, std::span<const float> actions,
                                    VectorStep* out) {
  v1::StepRequest request;
  wire::SetContinuousActions(actions, &request);
  return SendStep(vector, &request, out);
}

Status LanderClient::SendStep(const VectorHandle& vector, v1::StepRequest* request,
                              VectorStep* out) {
  request->set_vector_id(vector.vector_id);
  v1::StepResponse response;
  grpc::ClientContext context;
  Prepare(&context);
  LANDER_RETURN_IF_ERROR(wire::FromGrpc(stub_->Step(&context, *request, &response)));
  return wire::FromProto(response, vector.num_envs, out);
}

Status LanderClient::Close(const VectorHandle& vector) {
  v1::CloseRequest request;
  request.set_vector_id(vector.vector_id);
  v1::CloseResponse response;
  grpc::ClientContext context;
  Prepare(&context);
  return wire::FromGrpc(stub_->Close(&context, request, &response));
}

Status LanderClient::Render(const VectorHandle& vector, int env_index, v1::ImageFormat format,
                            v1::RenderResponse* out) {
  v1::RenderRequest request;
  request.set_vector_id(vector.vector_id);
  request.set_env_index(env_index);
  request.set_format(format);
  grpc::ClientContext context;
  Prepare(&context);
  return wire::FromGrpc(stub_->Render(&context, request, out));
}

Status LanderClient::CheckHealth(const std::string& service, std::chrono::milliseconds timeout,
                                 ServingStatus* out) {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + timeout);
  LANDER_RETURN_IF_ERROR(wire::FromGrpc(health_stub_->Check(&context, request, &response)));
  *out = static_cast<ServingStatus>(response.status());
  return Status::Ok();
}

}  // namespace lander
