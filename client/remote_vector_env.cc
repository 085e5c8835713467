// Copyright 2026 The Lunar Lander Service Authors.

#include "client/remote_vector_env.h"

#include <utility>

#include "client/wire.h"

namespace lander {

RemoteVectorEnv::RemoteVectorEnv(std::unique_ptr<Session> session, const VectorEnvSpec& spec,
                                 uint64_t id, std::string peer)
    : session_(std::move(session)), spec_(spec), vector_id_(id), peer_(std::move(peer)) {}

Status RemoteVectorEnv::Create(const std::shared_ptr<grpc::Channel>& channel,
                               const VectorEnvSpec& spec, std::unique_ptr<RemoteVectorEnv>* out) {
  std::unique_ptr<Session> session = Session::Open(channel);
  v1::SessionRequest request;
  wire::ToProto(spec, request.mutable_make());
  LANDER_RETURN_IF_ERROR(session->Send(request));
  v1::SessionResponse response;
  LANDER_RETURN_IF_ERROR(session->Receive(&response));
  if (!response.has_make()) {
    return Status::Internal("server answered a make request with response case " +
                            std::to_string(response.response_case()));
  }
  if (response.make().num_envs() != spec.num_envs) {
    return Status::Internal("server made " + std::to_string(response.make().num_envs()) +
                            " envs, asked for " + std::to_string(spec.num_envs));
  }
  std::string peer = session->peer();
  *out = std::make_unique<RemoteVectorEnv>(std::move(session), spec, response.make().vector_id(),
                                           std::move(peer));
  return Status::Ok();
}

RemoteVectorEnv::~RemoteVectorEnv() { (void)Close(); }

Status RemoteVectorEnv::CheckUsable(bool needs_idle) const {
  if (closed_) return Status::FailedPrecondition("RemoteVectorEnv is closed; make a new one");
  if (needs_idle && session_->pending() > 0) {
    return Status::FailedPrecondition(std::to_string(session_->pending()) +
                                      " pipelined request(s) pending: Receive their results "
                                      "before a blocking Reset or Step");
  }
  return session_->stream_status();
}

Status RemoteVectorEnv::SendReset(const ResetArgs& args, bool last_of_burst) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  wire::ToProto(vector_id_, args, request_.mutable_reset());
  return session_->Send(request_, last_of_burst);
}

Status RemoteVectorEnv::SendStepDiscrete(std::span<const int32_t> actions, bool last_of_burst) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  v1::StepRequest* step = request_.mutable_step();
  step->set_vector_id(vector_id_);
  wire::SetDiscreteActions(actions, step);
  return session_->Send(request_, last_of_burst);
}

Status RemoteVectorEnv::SendStepContinuous(std::span<const float> actions, bool last_of_burst) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  v1::StepRequest* step = request_.mutable_step();
  step->set_vector_id(vector_id_);
  wire::SetContinuousActions(actions, step);
  return session_->Send(request_, last_of_burst);
}

Status RemoteVectorEnv::Receive(VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  LANDER_RETURN_IF_ERROR(session_->Receive(&response_));
  switch (response_.response_case()) {
    case v1::SessionResponse::kStep:
      return wire::FromProto(response_.step(), spec_.num_envs, out);
    case v1::SessionResponse::kReset:
      return wire::FromProto(response_.reset(), spec_.num_envs, out);
    default:
      return Status::Internal("expected a reset or step reply, got response case " +
                              std::to_string(response_.response_case()));
  }
}

Status RemoteVectorEnv::Reset(const ResetArgs& args, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  LANDER_RETURN_IF_ERROR(SendReset(args));
  return Receive(out);
}

Status RemoteVectorEnv::StepDiscrete(std::span<const int32_t> actions, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  LANDER_RETURN_IF_ERROR(SendStepDiscrete(actions));
  return Receive(out);
}

Status RemoteVectorEnv::StepContinuous(std::span<const float> actions, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  LANDER_RETURN_IF_ERROR(SendStepContinuous(actions));
  return Receive(out);
}

Status RemoteVectorEnv::Render(int env_index, v1::ImageFormat format, v1::RenderResponse* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  v1::RenderRequest* render = request_.mutable_render();
  render->set_vector_id(vector_id_);
  render->set_env_index(env_index);
  render->set_format(format);
  LANDER_RETURN_IF_ERROR(session_->Send(request_));
  LANDER_RETURN_IF_ERROR(session_->Receive(&response_));
  if (!response_.has_render()) {
    return Status::Internal("expected a render reply, got response case " +
                            std::to_string(response_.response_case()));
  }
  out->Swap(response_.mutable_render());
  return Status::Ok();
}

Status RemoteVectorEnv::Close() {
  if (closed_) return Status::Ok();
  closed_ = true;
  if (!session_->stream_status().ok()) return session_->stream_status();
  // Pending replies are read (and dropped) so that the close reply is the one we wait for.
  while (session_->pending() > 0) {
    (void)session_->Receive(&response_);
    if (!session_->stream_status().ok()) return session_->stream_status();
  }
  request_.mutable_close()->set_vector_id(vector_id_);
  Status status = session_->Send(request_);
  if (status.ok()) status = session_->Receive(&response_);
  const Status finished = session_->Finish();
  return status.ok() ? finished : status;
}

}  // namespace lander
