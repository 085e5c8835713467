// Copyright 2026 The Lunar Lander Service Authors.
//
// Helpers shared by the server's tests: stubs and contexts carrying a client id, a blocking
// Session client, and comparisons of wire replies against the in-process simulator
// (lander::LocalVectorEnv), which must match bit for bit.

#ifndef LANDER_TESTS_SERVER_SERVER_TEST_UTIL_H_
#define LANDER_TESTS_SERVER_SERVER_TEST_UTIL_H_

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "lander/v1/lander.grpc.pb.h"
#include "server/sim/local_vector_env.h"
#include "tests/support/server_process.h"

namespace lander::testing {

// Starts lander-server with `args`; fails the test (fatally) if it does not come up.
std::unique_ptr<ServerProcess> StartServerOrDie(std::vector<std::string> args = {});

std::unique_ptr<v1::LanderService::Stub> NewStub(const std::string& address);

// A context with x-lander-client-id = client (none if empty) and a 30 s deadline.
std::unique_ptr<grpc::ClientContext> ClientContextFor(const std::string& client);

// A Session stream with blocking request/reply helpers.
class SessionClient {
 public:
  SessionClient(v1::LanderService::Stub* stub, const std::string& client);
  ~SessionClient();

  bool Send(const v1::SessionRequest& request);
  bool Receive(v1::SessionResponse* response);
  // Send + Receive; fails the test if the stream broke.
  v1::SessionResponse Call(const v1::SessionRequest& request);
  // Half-closes and returns the final status.
  grpc::Status Finish();
  grpc::ClientContext* context() { return context_.get(); }

 private:
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::SessionRequest, v1::SessionResponse>> stream_;
  bool finished_ = false;
};

// Request builders.
v1::MakeRequest MakeRequestFor(int num_envs, uint64_t seed, bool continuous = false,
                               v1::AutoresetMode mode = v1::AUTORESET_MODE_NEXT_STEP);
v1::SessionRequest AsSession(const v1::MakeRequest& r);
v1::SessionRequest AsSession(const v1::ResetRequest& r);
v1::SessionRequest AsSession(const v1::StepRequest& r);
v1::SessionRequest AsSession(const v1::CloseRequest& r);
v1::StepRequest DiscreteStep(uint64_t vector_id, const std::vector<int32_t>& actions);
v1::StepRequest ContinuousStep(uint64_t vector_id, const std::vector<float>& actions);

// The simulator-side twin of a MakeRequest.
VectorEnvSpec SpecOf(const v1::MakeRequest& request);
std::unique_ptr<LocalVectorEnv> LocalTwin(const v1::MakeRequest& request);

// Bit-identical comparisons; `where` names the step in failure messages.
void ExpectSameReset(const VectorStep& local, const v1::ResetResponse& remote,
                     const std::string& where);
void ExpectSameStep(const VectorStep& local, AutoresetMode mode, const v1::StepResponse& remote,
                    const std::string& where);

}  // namespace lander::testing

#endif  // LANDER_TESTS_SERVER_SERVER_TEST_UTIL_H_
