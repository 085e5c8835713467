// Copyright 2026 The Lunar Lander Service Authors.

#include "server/lander_service.h"

#include <chrono>

#include "server/proto_convert.h"
#include "server/session_reactor.h"

namespace lander::server {
namespace {

using Clock = std::chrono::steady_clock;

Caller CallerOf(const TokenEntry& identity) {
  return Caller{identity.client_id, 0, identity.max_envs};
}

inline constexpr char kDrainingMetadataKey[] = "x-lander-draining";

// Tells a unary caller, in its reply's trailers, that this server is going away.
void MarkIfDraining(const RequestRunner& runner, grpc::CallbackServerContext* context) {
  if (runner.draining()) context->AddTrailingMetadata(kDrainingMetadataKey, "1");
}

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A unary call whose reply is finished by the worker pool. gRPC's callback API owns reactors
// through raw pointers: the object deletes itself in OnDone, after Finish has been sent.
class UnaryCall final : public grpc::ServerUnaryReactor, public Completion {
 public:
  UnaryCall(grpc::CallbackServerContext* context, const RequestRunner* runner,
            ServerMetrics* metrics, Method method, ActiveCalls* active_calls)
      : context_(context),
        runner_(runner),
        metrics_(metrics),
        method_(method),
        start_(Clock::now()),
        active_calls_(active_calls) {
    active_calls_->Begin();
  }

  void OnComplete(const Status& status) override {
    MarkIfDraining(*runner_, context_);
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

  grpc::CallbackServerContext* const context_;
  const RequestRunner* const runner_;
  ServerMetrics* const metrics_;
  const Method method_;
  const Clock::time_point start_;
  ActiveCalls* const active_calls_;
};

// A Session stream refused before it started (no or bad token): finished at once.
class RejectedSession final
    : public grpc::ServerBidiReactor<v1::SessionRequest, v1::SessionResponse> {
 public:
  RejectedSession(const Status& status, ActiveCalls* active_calls) : active_calls_(active_calls) {
    active_calls_->Begin();
    Finish(ToGrpcStatus(status));
  }
  void OnDone() override {
    ActiveCalls* active_calls = active_calls_;
    delete this;
    active_calls->End();
  }

 private:
  ~RejectedSession() override = default;
  ActiveCalls* const active_calls_;
};

std::string_view PeerOf(const grpc::CallbackServerContext& context, std::string* storage) {
  *storage = context.peer();
  return *storage;
}

}  // namespace

std::string ClientIdOf(const grpc::CallbackServerContext& context) {
  const auto& metadata = context.client_metadata();
  if (auto it = metadata.find(kClientIdMetadataKey); it != metadata.end() && !it->second.empty()) {
    return std::string(it->second.data(), it->second.size());
  }
  return context.peer();
}

LanderServiceImpl::LanderServiceImpl(RequestRunner* runner, ServerMetrics* metrics,
                                     Authenticator* auth)
    : runner_(runner), metrics_(metrics), auth_(auth) {}

Status LanderServiceImpl::Identify(const grpc::CallbackServerContext& context, Method method,
                                   TokenEntry* identity) const {
  if (auth_ == nullptr) {
    *identity = TokenEntry{};
    identity->client_id = ClientIdOf(context);
    return Status::Ok();
  }
  const auto& metadata = context.client_metadata();
  const auto it = metadata.find(kAuthorizationMetadataKey);
  const std::string_view value = it == metadata.end()
                                     ? std::string_view()
                                     : std::string_view(it->second.data(), it->second.size());
  std::string peer;
  const char* name = method == Method::kCount ? "Session" : MethodName(method);
  LANDER_RETURN_IF_ERROR(auth_->Authenticate(it == metadata.end() ? nullptr : &value,
                                             PeerOf(context, &peer), name, identity));
  if (method == Method::kCount) return Status::Ok();  // a Session authorizes each request
  return auth_->Authorize(*identity, method == Method::kGetSpec, peer, name);
}

grpc::ServerUnaryReactor* LanderServiceImpl::FinishInline(grpc::CallbackServerContext* context,
                                                          Method method, Clock::time_point start,
                                                          const Status& status) {
  if (metrics_ != nullptr) {
    metrics_->RecordRequest(method, Transport::kUnary, status.code(), SecondsSince(start));
  }
  MarkIfDraining(*runner_, context);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(ToGrpcStatus(status));
  return reactor;
}

grpc::ServerUnaryReactor* LanderServiceImpl::GetSpec(grpc::CallbackServerContext* context,
                                                     const v1::GetSpecRequest* request,
                                                     v1::Spec* response) {
  const auto start = Clock::now();
  TokenEntry identity;
  const Status status = Identify(*context, Method::kGetSpec, &identity);
  if (status.ok()) runner_->GetSpec(response);
  return FinishInline(context, Method::kGetSpec, start, status);
}

grpc::ServerUnaryReactor* LanderServiceImpl::Make(grpc::CallbackServerContext* context,
                                                  const v1::MakeRequest* request,
                                                  v1::MakeResponse* response) {
  TokenEntry identity;
  if (Status status = Identify(*context, Method::kMake, &identity); !status.ok()) {
    return FinishInline(context, Method::kMake, Clock::now(), status);
  }
  auto* call = new UnaryCall(context, runner_, metrics_, Method::kMake, &active_calls_);
  runner_->Make(CallerOf(identity), *request, response, call);
  return call;
}

grpc::ServerUnaryReactor* LanderServiceImpl::Close(grpc::CallbackServerContext* context,
                                                   const v1::CloseRequest* request,
                                                   v1::CloseResponse* response) {
  const auto start = Clock::now();
  TokenEntry identity;
  Status status = Identify(*context, Method::kClose, &identity);
  if (status.ok()) status = runner_->Close(CallerOf(identity), *request);
  return FinishInline(context, Method::kClose, start, status);
}

grpc::ServerUnaryReactor* LanderServiceImpl::Reset(grpc::CallbackServerContext* context,
                                                   const v1::ResetRequest* request,
                                                   v1::ResetResponse* response) {
  TokenEntry identity;
  if (Status status = Identify(*context, Method::kReset, &identity); !status.ok()) {
    return FinishInline(context, Method::kReset, Clock::now(), status);
  }
  auto* call = new UnaryCall(context, runner_, metrics_, Method::kReset, &active_calls_);
  runner_->Reset(CallerOf(identity), *request, response, call);
  return call;
}

grpc::ServerUnaryReactor* LanderServiceImpl::Step(grpc::CallbackServerContext* context,
                                                  const v1::StepRequest* request,
                                                  v1::StepResponse* response) {
  TokenEntry identity;
  if (Status status = Identify(*context, Method::kStep, &identity); !status.ok()) {
    return FinishInline(context, Method::kStep, Clock::now(), status);
  }
  auto* call = new UnaryCall(context, runner_, metrics_, Method::kStep, &active_calls_);
  runner_->Step(CallerOf(identity), *request, response, call);
  return call;
}

grpc::ServerUnaryReactor* LanderServiceImpl::Render(grpc::CallbackServerContext* context,
                                                    const v1::RenderRequest* request,
                                                    v1::RenderResponse* response) {
  TokenEntry identity;
  if (Status status = Identify(*context, Method::kRender, &identity); !status.ok()) {
    return FinishInline(context, Method::kRender, Clock::now(), status);
  }
  auto* call = new UnaryCall(context, runner_, metrics_, Method::kRender, &active_calls_);
  runner_->Render(CallerOf(identity), *request, response, call);
  return call;
}

grpc::ServerBidiReactor<v1::SessionRequest, v1::SessionResponse>* LanderServiceImpl::Session(
    grpc::CallbackServerContext* context) {
  TokenEntry identity;
  if (Status status = Identify(*context, Method::kCount, &identity); !status.ok()) {
    return new RejectedSession(status, &active_calls_);
  }
  const uint64_t session_id = next_session_id_.fetch_add(1, std::memory_order_relaxed);
  SessionAuth session_auth;
  session_auth.max_envs = identity.max_envs;
  if (auth_ != nullptr) {
    // The reload that revokes this token cancels the stream; OnDone unregisters it first.
    auth_->RegisterSession(session_id, identity, [context] { context->TryCancel(); });
    session_auth.on_done = [auth = auth_, session_id] { auth->UnregisterSession(session_id); };
    std::string peer = context->peer();
    session_auth.authorize = [auth = auth_, identity, peer](Method method) {
      return auth->Authorize(identity, method == Method::kGetSpec, peer, MethodName(method));
    };
  }
  return new SessionReactor(runner_, metrics_, &active_calls_, identity.client_id, session_id,
                            std::move(session_auth));
}

}  // namespace lander::server
