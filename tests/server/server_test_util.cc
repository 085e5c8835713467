// Copyright 2026 The Lunar Lander Service Authors.

#include "tests/server/server_test_util.h"

#include <chrono>
#include <cstring>

namespace lander::testing {

std::unique_ptr<ServerProcess> StartServerOrDie(std::vector<std::string> args) {
  std::unique_ptr<ServerProcess> server;
  const Status status = ServerProcess::Start(std::move(args), &server);
  if (!status.ok()) {
    ADD_FAILURE() << status.ToString();
    std::abort();
  }
  return server;
}

std::unique_ptr<v1::LanderService::Stub> NewStub(const std::string& address) {
  return v1::LanderService::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

std::unique_ptr<grpc::ClientContext> ClientContextFor(const std::string& client) {
  auto context = std::make_unique<grpc::ClientContext>();
  if (!client.empty()) context->AddMetadata("x-lander-client-id", client);
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return context;
}

SessionClient::SessionClient(v1::LanderService::Stub* stub, const std::string& client)
    : context_(ClientContextFor(client)), stream_(stub->Session(context_.get())) {}

SessionClient::~SessionClient() {
  if (!finished_) {
    context_->TryCancel();
    stream_->Finish().ok();
  }
}

bool SessionClient::Send(const v1::SessionRequest& request) { return stream_->Write(request); }
bool SessionClient::Receive(v1::SessionResponse* response) { return stream_->Read(response); }

v1::SessionResponse SessionClient::Call(const v1::SessionRequest& request) {
  v1::SessionResponse response;
  EXPECT_TRUE(Send(request)) << "session stream broke on write";
  EXPECT_TRUE(Receive(&response)) << "session stream broke on read";
  return response;
}

grpc::Status SessionClient::Finish() {
  stream_->WritesDone();
  finished_ = true;
  return stream_->Finish();
}

v1::MakeRequest MakeRequestFor(int num_envs, uint64_t seed, bool continuous,
                               v1::AutoresetMode mode) {
  v1::MakeRequest request;
  request.set_num_envs(num_envs);
  request.set_seed(seed);
  request.mutable_options()->set_continuous(continuous);
  request.set_autoreset_mode(mode);
  return request;
}

v1::SessionRequest AsSession(const v1::MakeRequest& r) {
  v1::SessionRequest s;
  *s.mutable_make() = r;
  return s;
}
v1::SessionRequest AsSession(const v1::ResetRequest& r) {
  v1::SessionRequest s;
  *s.mutable_reset() = r;
  return s;
}
v1::SessionRequest AsSession(const v1::StepRequest& r) {
  v1::SessionRequest s;
  *s.mutable_step() = r;
  return s;
}
v1::SessionRequest AsSession(const v1::CloseRequest& r) {
  v1::SessionRequest s;
  *s.mutable_close() = r;
  return s;
}

v1::StepRequest DiscreteStep(uint64_t vector_id, const std::vector<int32_t>& actions) {
  v1::StepRequest request;
  request.set_vector_id(vector_id);
  request.mutable_discrete_actions()->Assign(actions.begin(), actions.end());
  return request;
}

v1::StepRequest ContinuousStep(uint64_t vector_id, const std::vector<float>& actions) {
  v1::StepRequest request;
  request.set_vector_id(vector_id);
  request.mutable_continuous_actions()->Assign(actions.begin(), actions.end());
  return request;
}

VectorEnvSpec SpecOf(const v1::MakeRequest& request) {
  VectorEnvSpec spec;
  const v1::EnvOptions& o = request.options();
  spec.options.continuous = o.continuous();
  if (o.has_gravity()) spec.options.gravity = o.gravity();
  spec.options.enable_wind = o.enable_wind();
  if (o.has_wind_power()) spec.options.wind_power = o.wind_power();
  if (o.has_turbulence_power()) spec.options.turbulence_power = o.turbulence_power();
  if (o.has_max_episode_steps()) spec.options.max_episode_steps = o.max_episode_steps();
  spec.options.render = o.render();
  spec.num_envs = request.num_envs();
  spec.autoreset = static_cast<AutoresetMode>(request.autoreset_mode());
  if (request.has_seed()) spec.seed = request.seed();
  return spec;
}

std::unique_ptr<LocalVectorEnv> LocalTwin(const v1::MakeRequest& request) {
  std::unique_ptr<LocalVectorEnv> env;
  const Status status = LocalVectorEnv::Create(SpecOf(request), nullptr, &env);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return env;
}

namespace {

// Exact float equality, spelled out per element so a failure names the index.
template <typename A, typename B>
void ExpectSameValues(const A& local, const B& remote, const std::string& what,
                      const std::string& where) {
  ASSERT_EQ(static_cast<size_t>(remote.size()), local.size()) << what << " count at " << where;
  for (size_t i = 0; i < local.size(); ++i) {
    ASSERT_EQ(static_cast<double>(local[i]), static_cast<double>(remote[static_cast<int>(i)]))
        << what << "[" << i << "] at " << where;
  }
}

}  // namespace

void ExpectSameReset(const VectorStep& local, const v1::ResetResponse& remote,
                     const std::string& where) {
  ExpectSameValues(local.observations, remote.observations(), "observations", where);
}

void ExpectSameStep(const VectorStep& local, AutoresetMode mode, const v1::StepResponse& remote,
                    const std::string& where) {
  ExpectSameValues(local.observations, remote.observations(), "observations", where);
  ExpectSameValues(local.rewards, remote.rewards(), "rewards", where);
  ExpectSameValues(local.terminated, remote.terminated(), "terminated", where);
  ExpectSameValues(local.truncated, remote.truncated(), "truncated", where);
  if (mode != AutoresetMode::kSameStep) {
    EXPECT_EQ(remote.has_final_observation_size(), 0) << where;
    EXPECT_EQ(remote.final_observations_size(), 0) << where;
    return;
  }
  ExpectSameValues(local.has_final, remote.has_final_observation(), "has_final_observation", where);
  std::vector<float> finals;
  for (int i = 0; i < local.num_envs(); ++i) {
    if (!local.has_final[i]) continue;
    finals.insert(finals.end(), local.final_observations.begin() + i * kObservationSize,
                  local.final_observations.begin() + (i + 1) * kObservationSize);
  }
  ExpectSameValues(finals, remote.final_observations(), "final_observations", where);
}

}  // namespace lander::testing
