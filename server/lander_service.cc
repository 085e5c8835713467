// Copyright 2026 The Lunar Lander Service Authors.

#include "server/lander_service.h"

#include <chrono>

#include "server/proto_convert.h"
#include "server/session_reactor.h"

namespace lander::server {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A unary call whose reply is finished by the worker pool. gRPC's callback API owns reactors
// through raw pointers: the object deletes itself in OnDone, after Finish has been sent.
class UnaryCall final : public grpc::ServerUnaryReactor, public Completion {
 public:
  UnaryCall(ServerMetrics* metrics, Method method, ActiveCalls* active_calls)
      : metrics_(metrics), method_(method), start_(Clock::now()), active_calls_(active_calls) {
    active_calls_->Begin();
  }

  void OnComplete(const Status& status) override {
    if (metrics_ != nullptr) {
      metrics_->RecordRequest(method_, Transport::kUnary, status.code(), SecondsSince(start_));
    }
    Finish(ToGrpcStatus(status));  // may delete this
  }
  void OnDone() override {
    ActiveCalls* active_calls = active_calls_;
    delete this;
    active_calls->End();
  }

 private:
  ~UnaryCall() override = default;

  ServerMetrics* const metrics_;
  const Method method_;
  const Clock::time_point start_;
  ActiveCalls* const active_calls_;
};

}  // namespace

std::string ClientIdOf(const grpc::CallbackServerContext& context) {
  const auto& metadata = context.client_metadata();
  if (auto it = metadata.find(kClientIdMetadataKey); it != metadata.end() && !it->second.empty()) {
    return std::string(it->second.data(), it->second.size());
  }
  return context.peer();
}

LanderServiceImpl::LanderServiceImpl(RequestRunner* runner, ServerMetrics* metrics)
    : runner_(runner), metrics_(metrics) {}

grpc::ServerUnaryReactor* LanderServiceImpl::FinishInline(grpc::CallbackServerContext* context,
                                                          Method method, Clock::time_point start,
                                                          const Status& status) {
  if (metrics_ != nullptr) {
    metrics_->RecordRequest(method, Transport::kUnary, status.code(), SecondsSince(start));
  }
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(ToGrpcStatus(status));
  return reactor;
}

grpc::ServerUnaryReactor* LanderServiceImpl::GetSpec(grpc::CallbackServerContext* context,
                                                     const v1::GetSpecRequest* request,
                                                     v1::Spec* response) {
  const auto start = Clock::now();
  runner_->GetSpec(response);
  return FinishInline(context, Method::kGetSpec, start, Status::Ok());
}

grpc::ServerUnaryReactor* LanderServiceImpl::Make(grpc::CallbackServerContext* context,
                                                  const v1::MakeRequest* request,
                                                  v1::MakeResponse* response) {
  const auto start = Clock::now();
  const std::string client = ClientIdOf(*context);
  const Status status = runner_->Make(Caller{client, 0}, *request, response);
  return FinishInline(context, Method::kMake, start, status);
}

grpc::ServerUnaryReactor* LanderServiceImpl::Close(grpc::CallbackServerContext* context,
                                                   const v1::CloseRequest* request,
                                                   v1::CloseResponse* response) {
  const auto start = Clock::now();
  const std::string client = ClientIdOf(*context);
  const Status status = runner_->Close(Caller{client, 0}, *request);
  return FinishInline(context, Method::kClose, start, status);
}

grpc::ServerUnaryReactor* LanderServiceImpl::Reset(grpc::CallbackServerContext* context,
                                                   const v1::ResetRequest* request,
                                                   v1::ResetResponse* response) {
  auto* call = new UnaryCall(metrics_, Method::kReset, &active_calls_);
  const std::string client = ClientIdOf(*context);
  runner_->Reset(Caller{client, 0}, *request, response, call);
  return call;
}

grpc::ServerUnaryReactor* LanderServiceImpl::Step(grpc::CallbackServerContext* context,
                                                  const v1::StepRequest* request,
                                                  v1::StepResponse* response) {
  auto* call = new UnaryCall(metrics_, Method::kStep, &active_calls_);
  const std::string client = ClientIdOf(*context);
  runner_->Step(Caller{client, 0}, *request, response, call);
  return call;
}

grpc::ServerUnaryReactor* LanderServiceImpl::Render(grpc::CallbackServerContext* context,
                                                    const v1::RenderRequest* request,
                                                    v1::RenderResponse* response) {
  auto* call = new UnaryCall(metrics_, Method::kRender, &active_calls_);
  const std::string client = ClientIdOf(*context);
  runner_->Render(Caller{client, 0}, *request, response, call);
  return call;
}

grpc::ServerBidiReactor<v1::SessionRequest, v1::SessionResponse>* LanderServiceImpl::Session(
    grpc::CallbackServerContext* context) {
  return new SessionReactor(runner_, metrics_, &active_calls_, ClientIdOf(*context),
                            next_session_id_.fetch_add(1, std::memory_order_relaxed));
}

}  // namespace lander::server
