// Copyright 2026 The Lunar Lander Service Authors.
//
// RemoteVectorEnv and LanderClient against a real lander-server on loopback: remote results
// are bit-identical to LocalVectorEnv, errors carry the server's codes, pipelining keeps
// order, a killed server is UNAVAILABLE without resume (resume_test.cc has it on), client ids reach
// the server, round-robin channels spread sessions.

#include "client/remote_vector_env.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "client/channel.h"
#include "client/lander_client.h"
#include "server/sim/local_vector_env.h"
#include "tests/client/test_util.h"
#include "tests/support/server_process.h"

namespace lander::testing {
namespace {

class RemoteVectorEnvTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Status status = ServerProcess::Start(std::vector<std::string>{}, &server_);
    ASSERT_TRUE(status.ok()) << status.ToString();
  }
  static void TearDownTestSuite() { server_.reset(); }

  static std::shared_ptr<grpc::Channel> Channel(const std::string& client_id = "client-test") {
    ChannelConfig config;
    config.target = server_->grpc_address();
    config.client_id = client_id;
    return CreateLanderChannel(config);
  }

  static std::unique_ptr<RemoteVectorEnv> MakeRemote(const VectorEnvSpec& spec) {
    std::unique_ptr<RemoteVectorEnv> env;
    Status status = RemoteVectorEnv::Create(Channel(), spec, &env);
    EXPECT_TRUE(status.ok()) << status.ToString();
    return env;
  }

  static std::unique_ptr<LocalVectorEnv> MakeLocal(const VectorEnvSpec& spec) {
    std::unique_ptr<LocalVectorEnv> env;
    Status status = LocalVectorEnv::Create(spec, nullptr, &env);
    EXPECT_TRUE(status.ok()) << status.ToString();
    return env;
  }

  static std::unique_ptr<ServerProcess> server_;
};

std::unique_ptr<ServerProcess> RemoteVectorEnvTest::server_;

ResetArgs Seeded(uint64_t seed) {
  ResetArgs args;
  args.seed = seed;
  return args;
}

TEST_F(RemoteVectorEnvTest, DiscreteNextStepMatchesLocalBitForBit) {
  VectorEnvSpec spec;
  spec.num_envs = 4;
  auto remote = MakeRemote(spec);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(remote && local);
  VectorStep r, l;
  ASSERT_TRUE(remote->Reset(Seeded(42), &r).ok());
  ASSERT_TRUE(local->Reset(Seeded(42), &l).ok());
  ASSERT_TRUE(SameStep(r, l));
  TestActions actions(spec.num_envs, 1);
  int finished = 0;
  for (int t = 0; t < 400; ++t) {
    const std::vector<int32_t> a = actions.Discrete();
    ASSERT_TRUE(remote->StepDiscrete(a, &r).ok());
    ASSERT_TRUE(local->StepDiscrete(a, &l).ok());
    ASSERT_TRUE(SameStep(r, l)) << "step " << t;
    finished += CountFinished(l);
  }
  // Random actions crash within a few hundred steps, so autoresets were exercised too.
  EXPECT_GT(finished, 0);
}

TEST_F(RemoteVectorEnvTest, ContinuousWindSameStepMatchesLocalIncludingFinalObservations) {
  VectorEnvSpec spec;
  spec.num_envs = 3;
  spec.options.continuous = true;
  spec.options.enable_wind = true;
  spec.autoreset = AutoresetMode::kSameStep;
  auto remote = MakeRemote(spec);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(remote && local);
  VectorStep r, l;
  ResetArgs reset;
  reset.seeds = {5, 17, 99};
  ASSERT_TRUE(remote->Reset(reset, &r).ok());
  ASSERT_TRUE(local->Reset(reset, &l).ok());
  ASSERT_TRUE(SameStep(r, l));
  TestActions actions(spec.num_envs, 2);
  int finals = 0;
  for (int t = 0; t < 400; ++t) {
    const std::vector<float> a = actions.Continuous();
    ASSERT_TRUE(remote->StepContinuous(a, &r).ok());
    ASSERT_TRUE(local->StepContinuous(a, &l).ok());
    ASSERT_TRUE(SameStep(r, l)) << "step " << t;
    for (uint8_t f : l.has_final) finals += f;
  }
  EXPECT_GT(finals, 0);
}

TEST_F(RemoteVectorEnvTest, DisabledModeMaskResetMatchesLocal) {
  VectorEnvSpec spec;
  spec.num_envs = 2;
  spec.autoreset = AutoresetMode::kDisabled;
  auto remote = MakeRemote(spec);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(remote && local);
  VectorStep r, l;
  ASSERT_TRUE(remote->Reset(Seeded(3), &r).ok());
  ASSERT_TRUE(local->Reset(Seeded(3), &l).ok());
  // Full main engine on env 0 flies it out of bounds; env 1 falls. Step until one finishes.
  std::vector<uint8_t> done(2, 0);
  for (int t = 0; t < 1000 && done[0] == 0 && done[1] == 0; ++t) {
    const std::vector<int32_t> a = {2, 0};
    ASSERT_TRUE(remote->StepDiscrete(a, &r).ok());
    ASSERT_TRUE(local->StepDiscrete(a, &l).ok());
    ASSERT_TRUE(SameStep(r, l)) << "step " << t;
    for (int i = 0; i < 2; ++i) done[i] = l.terminated[i] | l.truncated[i];
  }
  ASSERT_TRUE(done[0] != 0 || done[1] != 0);
  // Stepping a finished env without autoreset is refused the same way on both sides.
  const std::vector<int32_t> idle = {0, 0};
  Status rs = remote->StepDiscrete(idle, &r);
  Status ls = local->StepDiscrete(idle, &l);
  EXPECT_EQ(rs.code(), StatusCode::kFailedPrecondition) << rs.ToString();
  EXPECT_EQ(ls.code(), StatusCode::kFailedPrecondition) << ls.ToString();
  // Reset only the finished env(s); the others carry on from where they were.
  ResetArgs mask;
  mask.mask = done;
  ASSERT_TRUE(remote->Reset(mask, &r).ok());
  ASSERT_TRUE(local->Reset(mask, &l).ok());
  ASSERT_TRUE(SameStep(r, l));
  for (int t = 0; t < 5; ++t) {
    ASSERT_TRUE(remote->StepDiscrete(idle, &r).ok());
    ASSERT_TRUE(local->StepDiscrete(idle, &l).ok());
    ASSERT_TRUE(SameStep(r, l)) << "after mask reset, step " << t;
  }
}

TEST_F(RemoteVectorEnvTest, PipelinedStepsComeBackInOrderAndMatchLocal) {
  VectorEnvSpec spec;
  spec.num_envs = 2;
  auto remote = MakeRemote(spec);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(remote && local);
  VectorStep r, l;
  ASSERT_TRUE(remote->SendReset(Seeded(11), /*last_of_burst=*/false).ok());
  TestActions actions(spec.num_envs, 3);
  std::vector<std::vector<int32_t>> sent;
  for (int t = 0; t < 8; ++t) {
    sent.push_back(actions.Discrete());
    ASSERT_TRUE(remote->SendStepDiscrete(sent.back(), /*last_of_burst=*/t == 7).ok());
  }
  EXPECT_EQ(remote->pending(), 9);
  // A blocking call with replies outstanding is refused, and changes nothing.
  EXPECT_EQ(remote->StepDiscrete(sent[0], &r).code(), StatusCode::kFailedPrecondition);
  ASSERT_TRUE(local->Reset(Seeded(11), &l).ok());
  ASSERT_TRUE(remote->Receive(&r).ok());
  ASSERT_TRUE(SameStep(r, l));
  for (const auto& a : sent) {
    ASSERT_TRUE(local->StepDiscrete(a, &l).ok());
    ASSERT_TRUE(remote->Receive(&r).ok());
    ASSERT_TRUE(SameStep(r, l));
  }
  EXPECT_EQ(remote->pending(), 0);
  EXPECT_EQ(remote->Receive(&r).code(), StatusCode::kFailedPrecondition);
}

TEST_F(RemoteVectorEnvTest, PipelinedBadRequestFailsAloneAndTheStreamGoesOn) {
  VectorEnvSpec spec;
  spec.num_envs = 2;
  auto remote = MakeRemote(spec);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(remote && local);
  VectorStep r, l;
  ASSERT_TRUE(remote->Reset(Seeded(8), &r).ok());
  ASSERT_TRUE(local->Reset(Seeded(8), &l).ok());
  const std::vector<int32_t> good = {1, 3};
  const std::vector<int32_t> bad = {1, 3, 2};
  ASSERT_TRUE(remote->SendStepDiscrete(good).ok());
  ASSERT_TRUE(remote->SendStepDiscrete(bad).ok());
  ASSERT_TRUE(remote->SendStepDiscrete(good).ok());
  ASSERT_TRUE(remote->Receive(&r).ok());
  ASSERT_TRUE(local->StepDiscrete(good, &l).ok());
  EXPECT_TRUE(SameStep(r, l));
  EXPECT_EQ(remote->Receive(&r).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(remote->Receive(&r).ok());
  ASSERT_TRUE(local->StepDiscrete(good, &l).ok());
  EXPECT_TRUE(SameStep(r, l));
}

TEST_F(RemoteVectorEnvTest, ErrorsCarryTheServersCodesAndLeaveTheEnvUsable) {
  VectorEnvSpec spec;
  spec.num_envs = 2;
  auto remote = MakeRemote(spec);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(remote && local);
  VectorStep r, l;

  Status s = remote->StepDiscrete(std::vector<int32_t>{0, 0}, &r);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition) << "step before reset: " << s.ToString();

  ASSERT_TRUE(remote->Reset(Seeded(21), &r).ok());
  ASSERT_TRUE(local->Reset(Seeded(21), &l).ok());

  s = remote->StepDiscrete(std::vector<int32_t>{0}, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << "one action for two envs: " << s.ToString();
  EXPECT_FALSE(s.message().empty());
  s = remote->StepDiscrete(std::vector<int32_t>{0, 4}, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << "action 4: " << s.ToString();
  s = remote->StepContinuous(std::vector<float>{0, 0, 0, 0}, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << "continuous on discrete: " << s.ToString();
  ResetArgs bad_seeds;
  bad_seeds.seeds = {1, 2, 3};
  s = remote->Reset(bad_seeds, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << "3 seeds for 2 envs: " << s.ToString();

  // None of that changed the envs: the next good step still equals the local one.
  const std::vector<int32_t> a = {2, 1};
  ASSERT_TRUE(remote->StepDiscrete(a, &r).ok());
  ASSERT_TRUE(local->StepDiscrete(a, &l).ok());
  EXPECT_TRUE(SameStep(r, l));
}

TEST_F(RemoteVectorEnvTest, NonFiniteContinuousActionIsInvalidArgument) {
  VectorEnvSpec spec;
  spec.options.continuous = true;
  auto remote = MakeRemote(spec);
  ASSERT_TRUE(remote);
  VectorStep r;
  ASSERT_TRUE(remote->Reset(Seeded(1), &r).ok());
  Status s =
      remote->StepContinuous(std::vector<float>{std::numeric_limits<float>::quiet_NaN(), 0.0f}, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  s = remote->StepContinuous(std::vector<float>{0.0f, std::numeric_limits<float>::infinity()}, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
}

TEST_F(RemoteVectorEnvTest, BadMakeRequestsAreRefusedWithTheRightCode) {
  std::unique_ptr<RemoteVectorEnv> env;
  VectorEnvSpec bad_gravity;
  bad_gravity.options.gravity = 0.0;
  Status s = RemoteVectorEnv::Create(Channel(), bad_gravity, &env);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_EQ(env, nullptr);

  VectorEnvSpec no_envs;
  no_envs.num_envs = 0;
  s = RemoteVectorEnv::Create(Channel(), no_envs, &env);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();

  LanderClient client(Channel());
  v1::Spec server_spec;
  ASSERT_TRUE(client.GetSpec(&server_spec).ok());
  VectorEnvSpec too_big;
  too_big.num_envs = server_spec.max_envs_per_vector() + 1;
  s = RemoteVectorEnv::Create(Channel(), too_big, &env);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.ToString();
}

TEST_F(RemoteVectorEnvTest, UnaryHelpersMatchLocalAndReportUnknownVectors) {
  LanderClient client(Channel());
  v1::Spec server_spec;
  ASSERT_TRUE(client.GetSpec(&server_spec).ok());
  EXPECT_EQ(server_spec.env_id(), "LunarLander-v3");
  EXPECT_EQ(server_spec.discrete_actions(), kNumDiscreteActions);
  ASSERT_EQ(server_spec.observation_space().low_size(), kObservationSize);

  VectorEnvSpec spec;
  spec.num_envs = 3;
  spec.seed = 77;  // seeds the first reset, which carries none
  VectorHandle vector;
  ASSERT_TRUE(client.Make(spec, &vector).ok());
  EXPECT_EQ(vector.num_envs, 3);
  EXPECT_GT(vector.lease_timeout_seconds, 0.0);
  auto local = MakeLocal(spec);
  ASSERT_TRUE(local);
  VectorStep r, l;
  ASSERT_TRUE(client.Reset(vector, ResetArgs{}, &r).ok());
  ASSERT_TRUE(local->Reset(ResetArgs{}, &l).ok());
  ASSERT_TRUE(SameStep(r, l));
  TestActions actions(spec.num_envs, 4);
  for (int t = 0; t < 50; ++t) {
    const std::vector<int32_t> a = actions.Discrete();
    ASSERT_TRUE(client.StepDiscrete(vector, a, &r).ok());
    ASSERT_TRUE(local->StepDiscrete(a, &l).ok());
    ASSERT_TRUE(SameStep(r, l)) << "step " << t;
  }
  Status s = client.StepDiscrete(vector, std::vector<int32_t>{0, 0}, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();

  ASSERT_TRUE(client.Close(vector).ok());
  s = client.StepDiscrete(vector, actions.Discrete(), &r);
  EXPECT_EQ(s.code(), StatusCode::kNotFound) << "step after close: " << s.ToString();
  VectorHandle unknown{vector.vector_id + 1000003, 3, 0.0};
  s = client.Reset(unknown, ResetArgs{}, &r);
  EXPECT_EQ(s.code(), StatusCode::kNotFound) << s.ToString();
}

TEST_F(RemoteVectorEnvTest, VectorsOfOneClientAreInvisibleToAnother) {
  LanderClient alice(Channel("alice"));
  LanderClient bob(Channel("bob"));
  VectorHandle vector;
  ASSERT_TRUE(alice.Make(VectorEnvSpec{}, &vector).ok());
  VectorStep step;
  Status s = bob.Reset(vector, ResetArgs{}, &step);
  EXPECT_TRUE(s.code() == StatusCode::kNotFound || s.code() == StatusCode::kPermissionDenied)
      << s.ToString();
  EXPECT_TRUE(alice.Reset(vector, ResetArgs{}, &step).ok());
  EXPECT_TRUE(alice.Close(vector).ok());
}

TEST_F(RemoteVectorEnvTest, HealthIsServing) {
  LanderClient client(Channel());
  ServingStatus serving = ServingStatus::kUnknown;
  Status s = client.CheckHealth("", std::chrono::seconds(2), &serving);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(serving, ServingStatus::kServing);
}

ResumeOptions NoResume() {
  ResumeOptions resume;
  resume.enabled = false;
  return resume;
}

TEST(RemoteVectorEnvStandaloneTest, KilledServerIsUnavailableAndStaysSoWithoutResume) {
  std::unique_ptr<ServerProcess> server;
  ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &server).ok());
  ChannelConfig config;
  config.target = server->grpc_address();
  std::unique_ptr<RemoteVectorEnv> env;
  VectorEnvSpec spec;
  spec.num_envs = 2;
  ASSERT_TRUE(RemoteVectorEnv::Create(CreateLanderChannel(config), spec, NoResume(), &env).ok());
  VectorStep step;
  ASSERT_TRUE(env->Reset(Seeded(0), &step).ok());
  ASSERT_TRUE(env->StepDiscrete(std::vector<int32_t>{0, 0}, &step).ok());

  server->Signal(SIGKILL);
  ASSERT_TRUE(server->Wait(std::chrono::seconds(10)).has_value());
  Status s = env->StepDiscrete(std::vector<int32_t>{0, 0}, &step);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s.ToString();
  s = env->Reset(Seeded(0), &step);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << "sticky: " << s.ToString();
  EXPECT_EQ(env->Close().code(), StatusCode::kUnavailable);

  // A new env on the dead address fails the same way instead of hanging.
  std::unique_ptr<RemoteVectorEnv> again;
  s = RemoteVectorEnv::Create(CreateLanderChannel(config), spec, &again);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s.ToString();
  LanderClient client(CreateLanderChannel(config));
  ServingStatus serving;
  s = client.CheckHealth("", std::chrono::seconds(2), &serving);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s.ToString();
}

TEST(RemoteVectorEnvStandaloneTest, DrainingServerEndsTheSessionAsUnavailableWithoutResume) {
  std::unique_ptr<ServerProcess> server;
  ASSERT_TRUE(ServerProcess::Start({"--grace-period", "0.5"}, &server).ok());
  ChannelConfig config;
  config.target = server->grpc_address();
  std::unique_ptr<RemoteVectorEnv> env;
  ASSERT_TRUE(
      RemoteVectorEnv::Create(CreateLanderChannel(config), VectorEnvSpec{}, NoResume(), &env).ok());
  VectorStep step;
  ASSERT_TRUE(env->Reset(Seeded(0), &step).ok());
  server->Signal(SIGTERM);
  ASSERT_EQ(server->Wait(std::chrono::seconds(10)), 0);
  Status s = env->StepDiscrete(std::vector<int32_t>{0}, &step);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s.ToString();
}

TEST(RemoteVectorEnvStandaloneTest, ClientIdMetadataIsWhatTheQuotaCounts) {
  std::unique_ptr<ServerProcess> server;
  ASSERT_TRUE(ServerProcess::Start({"--max-envs-per-client", "4"}, &server).ok());
  auto channel = [&](const std::string& id, int connection) {
    ChannelConfig config;
    config.target = server->grpc_address();
    config.client_id = id;
    config.connection_index = connection;
    return CreateLanderChannel(config);
  };
  VectorEnvSpec four;
  four.num_envs = 4;
  VectorEnvSpec one;
  std::unique_ptr<RemoteVectorEnv> a1, a2, b, anonymous1, anonymous2;
  ASSERT_TRUE(RemoteVectorEnv::Create(channel("alice", 1), four, &a1).ok());
  // Another connection of the same client id shares the quota...
  Status s = RemoteVectorEnv::Create(channel("alice", 2), one, &a2);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted) << s.ToString();
  // ... another id has its own ...
  EXPECT_TRUE(RemoteVectorEnv::Create(channel("bob", 2), four, &b).ok());
  // ... and without the metadata the server counts per peer address, i.e. per connection.
  EXPECT_TRUE(RemoteVectorEnv::Create(channel("", 3), four, &anonymous1).ok());
  EXPECT_TRUE(RemoteVectorEnv::Create(channel("", 4), four, &anonymous2).ok());
  // Closing frees the quota at once.
  ASSERT_TRUE(a1->Close().ok());
  EXPECT_TRUE(RemoteVectorEnv::Create(channel("alice", 2), one, &a2).ok());
}

TEST(RemoteVectorEnvStandaloneTest, RoundRobinChannelSpreadsSessionsOverReplicas) {
  std::unique_ptr<ServerProcess> a, b;
  ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &a).ok());
  ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &b).ok());
  ChannelConfig config;
  // A target that resolves to both replicas, as dns:/// does for a headless service.
  config.target = "ipv4:" + a->grpc_address() + "," + b->grpc_address();
  config.round_robin = true;
  auto channel = CreateLanderChannel(config);
  // A cold channel sends its first sessions to whichever replica connected first (see
  // SpreadTargets), so on a loaded machine the first few may all land on one. Round robin
  // must reach the second within a bounded number of sessions; pick_first never would.
  std::vector<std::unique_ptr<RemoteVectorEnv>> envs;
  std::set<std::string> peers;
  for (int i = 0; i < 64 && peers.size() < 2; ++i) {
    envs.emplace_back();
    ASSERT_TRUE(RemoteVectorEnv::Create(channel, VectorEnvSpec{}, &envs.back()).ok());
    VectorStep step;
    ASSERT_TRUE(envs.back()->Reset(Seeded(1), &step).ok());
    peers.insert(envs.back()->peer());
    if (peers.size() < 2) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(peers.size(), 2u) << envs.size() << " sessions all went to " << *peers.begin();
}

}  // namespace
}  // namespace lander::testing
