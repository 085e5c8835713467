// Copyright 2026 The Lunar Lander Service Authors.
//
// LanderServiceImpl is lander.v1.LanderService on gRPC's callback API. Handlers never run
// physics: they hand requests to RequestRunner, whose worker-pool completion finishes the RPC
// (see engineering notes §1: callback reactions run on only cores/2 threads). The unary RPCs
// and the Session stream share RequestRunner, so they behave identically.
//
// Client identity: without an Authenticator, metadata `x-lander-client-id` (if non-empty),
// else the call's peer address. With one (--auth-tokens), the client id and quota of the
// call's bearer token, and x-lander-client-id is ignored: every unary call is authenticated
// (UNAUTHENTICATED) and authorized (PERMISSION_DENIED for a read-only token off GetSpec)
// before it touches anything; a Session stream is authenticated once, when it opens, and
// each of its requests is authorized.
//
// Thread-safety: gRPC calls the handlers from many threads; the class's own state is a
// session counter and the count of live reactors.

#ifndef LANDER_SERVER_LANDER_SERVICE_H_
#define LANDER_SERVER_LANDER_SERVICE_H_

#include <atomic>
#include <cstdint>
#include <string>

#include "lander/v1/lander.grpc.pb.h"
#include "server/active_calls.h"
#include "server/auth/authenticator.h"
#include "server/request_runner.h"
#include "server/server_metrics.h"

namespace lander::server {

inline constexpr char kClientIdMetadataKey[] = "x-lander-client-id";

// The client id of a call: its x-lander-client-id metadata if non-empty, else its peer
// address ("ipv4:127.0.0.1:54321").
std::string ClientIdOf(const grpc::CallbackServerContext& context);

class LanderServiceImpl final : public v1::LanderService::CallbackService {
 public:
  // All must outlive the service. `metrics` may be null; `auth` null: no authentication.
  LanderServiceImpl(RequestRunner* runner, ServerMetrics* metrics, Authenticator* auth = nullptr);

  grpc::ServerUnaryReactor* GetSpec(grpc::CallbackServerContext* context,
                                    const v1::GetSpecRequest* request, v1::Spec* response) override;
  grpc::ServerUnaryReactor* Make(grpc::CallbackServerContext* context,
                                 const v1::MakeRequest* request,
                                 v1::MakeResponse* response) override;
  grpc::ServerUnaryReactor* Reset(grpc::CallbackServerContext* context,
                                  const v1::ResetRequest* request,
                                  v1::ResetResponse* response) override;
  grpc::ServerUnaryReactor* Step(grpc::CallbackServerContext* context,
                                 const v1::StepRequest* request,
                                 v1::StepResponse* response) override;
  grpc::ServerUnaryReactor* Close(grpc::CallbackServerContext* context,
                                  const v1::CloseRequest* request,
                                  v1::CloseResponse* response) override;
  grpc::ServerUnaryReactor* Render(grpc::CallbackServerContext* context,
                                   const v1::RenderRequest* request,
                                   v1::RenderResponse* response) override;
  grpc::ServerBidiReactor<v1::SessionRequest, v1::SessionResponse>* Session(
      grpc::CallbackServerContext* context) override;

  // Blocks until every call answered off the handler thread (Reset, Step, Render, Session)
  // has run its OnDone. Call after grpc::Server::Shutdown, before destroying the runner.
  void WaitForCallsToEnd() { active_calls_.WaitForNone(); }
  // Calls (Session streams included) whose reactors are alive now.
  int calls_active() { return active_calls_.count(); }

 private:
  // Finishes a request that was answered inline.
  grpc::ServerUnaryReactor* FinishInline(grpc::CallbackServerContext* context, Method method,
                                         std::chrono::steady_clock::time_point start,
                                         const Status& status);

  // Who makes this call (see the file comment). Non-OK: refuse the call with this status.
  Status Identify(const grpc::CallbackServerContext& context, Method method,
                  TokenEntry* identity) const;

  RequestRunner* const runner_;
  ServerMetrics* const metrics_;
  Authenticator* const auth_;
  std::atomic<uint64_t> next_session_id_{1};
  ActiveCalls active_calls_;
};

}  // namespace lander::server

#endif  // LANDER_SERVER_LANDER_SERVICE_H_
