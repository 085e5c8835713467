// Copyright 2026 The Lunar Lander Service Authors.
//
// RemoteVectorEnv with resume against real lander-server processes that are killed, stopped
// or drained mid-episode: the caller sees no error, and every reply stays bit-identical to a
// LocalVectorEnv stepped with the same seeds and actions (so the rebuilt envs are the same
// envs). A fault no rebuild can cure still surfaces, within the resume timeout.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "client/channel.h"
#include "client/remote_vector_env.h"
#include "server/sim/local_vector_env.h"
#include "tests/client/test_util.h"
#include "tests/support/server_process.h"

namespace lander::testing {
namespace {

// Two replicas and an env whose rebuild attempt n goes to replica (n mod 2), as the trainer
// rotates its servers.
class ResumeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (auto& server : servers_) {
      ASSERT_TRUE(ServerProcess::Start({"--grace-period", "3"}, &server).ok());
    }
    addresses_ = {servers_[0]->grpc_address(), servers_[1]->grpc_address()};
    resume_.counters = counters_;
    resume_.timeout = std::chrono::seconds(10);
    resume_.reconnect = [addresses = addresses_](int attempt) {
      ChannelConfig config;
      config.target = addresses[static_cast<size_t>(attempt) % addresses.size()];
      return CreateLanderChannel(config);
    };
  }

  // Steps remote and local `steps` times with the same actions, checking every reply;
  // `fault` runs before step `fault_at`.
  template <typename Fault>
  void StepAlongside(RemoteVectorEnv* remote, LocalVectorEnv* local, int steps, int fault_at,
                     Fault fault) {
    TestActions actions(remote->num_envs(), 7);
    VectorStep r, l;
    for (int t = 0; t < steps; ++t) {
      if (t == fault_at) fault();
      const std::vector<int32_t> a = actions.Discrete();
      const Status s = remote->StepDiscrete(a, &r);
      ASSERT_TRUE(s.ok()) << "step " << t << ": " << s.ToString();
      ASSERT_TRUE(local->StepDiscrete(a, &l).ok());
      ASSERT_TRUE(SameStep(r, l)) << "step " << t;
    }
  }

  static VectorEnvSpec Spec(AutoresetMode mode) {
    VectorEnvSpec spec;
    spec.num_envs = 3;
    spec.autoreset = mode;
    spec.options.max_episode_steps = 60;  // truncations and autoresets inside the test
    return spec;
  }

  void MakePair(const VectorEnvSpec& spec, std::unique_ptr<RemoteVectorEnv>* remote,
                std::unique_ptr<LocalVectorEnv>* local) {
    ASSERT_TRUE(RemoteVectorEnv::Create(resume_.reconnect(0), spec, resume_, remote).ok());
    ASSERT_TRUE(LocalVectorEnv::Create(spec, nullptr, local).ok());
    ResetArgs reset;
    reset.seed = 11;
    VectorStep r, l;
    ASSERT_TRUE((*remote)->Reset(reset, &r).ok());
    ASSERT_TRUE((*local)->Reset(reset, &l).ok());
    ASSERT_TRUE(SameStep(r, l));
  }

  std::unique_ptr<ServerProcess> servers_[2];
  std::vector<std::string> addresses_;
  std::shared_ptr<RecoveryCounters> counters_ = std::make_shared<RecoveryCounters>();
  ResumeOptions resume_;
};

TEST_F(ResumeTest, KilledServerMidEpisodeIsInvisibleInBothAutoresetModes) {
  for (AutoresetMode mode : {AutoresetMode::kNextStep, AutoresetMode::kSameStep}) {
    SetUp();
    std::unique_ptr<RemoteVectorEnv> remote;
    std::unique_ptr<LocalVectorEnv> local;
    MakePair(Spec(mode), &remote, &local);
    StepAlongside(remote.get(), local.get(), 150, 95, [&] {
      servers_[0]->Signal(SIGKILL);
      ASSERT_TRUE(servers_[0]->Wait(std::chrono::seconds(10)).has_value());
    });
    EXPECT_EQ(remote->rebuilds(), 1);
    EXPECT_NE(remote->peer().find(addresses_[1].substr(addresses_[1].rfind(':'))),
              std::string::npos)
        << remote->peer();
  }
  EXPECT_EQ(counters_->rebuilds.load(), 2);
  EXPECT_EQ(counters_->failures.load(), 0);
  EXPECT_GT(counters_->replayed_steps.load(), 0);
}

TEST_F(ResumeTest, PipelinedRequestsAreAllAnsweredInOrderAfterARebuild) {
  const VectorEnvSpec spec = Spec(AutoresetMode::kNextStep);
  std::unique_ptr<RemoteVectorEnv> remote;
  std::unique_ptr<LocalVectorEnv> local;
  MakePair(spec, &remote, &local);
  TestActions actions(spec.num_envs, 3);
  std::vector<std::vector<int32_t>> sent;
  // Two in flight at the kill (their replies may or may not have made it out) and one sent
  // after it, which the dead server cannot have answered.
  for (int i = 0; i < 3; ++i) {
    if (i == 2) {
      servers_[0]->Signal(SIGKILL);
      ASSERT_TRUE(servers_[0]->Wait(std::chrono::seconds(10)).has_value());
    }
    sent.push_back(actions.Discrete());
    ASSERT_TRUE(remote->SendStepDiscrete(sent.back(), /*last_of_burst=*/i != 0).ok());
  }
  for (int i = 0; i < 3; ++i) {
    VectorStep r, l;
    const Status s = remote->Receive(&r);
    ASSERT_TRUE(s.ok()) << i << ": " << s.ToString();
    ASSERT_TRUE(local->StepDiscrete(sent[i], &l).ok());
    ASSERT_TRUE(SameStep(r, l)) << "pipelined reply " << i;
  }
  EXPECT_EQ(remote->pending(), 0);
  EXPECT_EQ(remote->rebuilds(), 1);
}

TEST_F(ResumeTest, DrainingServerHandsTheVectorOverBeforeItExits) {
  std::unique_ptr<RemoteVectorEnv> remote;
  std::unique_ptr<LocalVectorEnv> local;
  MakePair(Spec(AutoresetMode::kSameStep), &remote, &local);
  StepAlongside(remote.get(), local.get(), 120, 40, [&] { servers_[0]->Signal(SIGTERM); });
  EXPECT_EQ(counters_->moves.load(), 1);
  EXPECT_EQ(counters_->failures.load(), 0);
  // The server's drain ended early: its last session moved away.
  EXPECT_TRUE(servers_[0]->Wait(std::chrono::seconds(10)).has_value());
}

TEST_F(ResumeTest, FaultNoRebuildCanCureSurfacesWithinTheTimeout) {
  resume_.timeout = std::chrono::milliseconds(600);
  std::unique_ptr<RemoteVectorEnv> remote;
  std::unique_ptr<LocalVectorEnv> local;
  MakePair(Spec(AutoresetMode::kNextStep), &remote, &local);
  for (auto& server : servers_) {
    server->Signal(SIGKILL);
    ASSERT_TRUE(server->Wait(std::chrono::seconds(10)).has_value());
  }
  VectorStep r;
  const auto start = std::chrono::steady_clock::now();
  const Status s = remote->StepDiscrete(std::vector<int32_t>{0, 0, 0}, &r);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s.ToString();
  EXPECT_NE(s.message().find("gave up rebuilding"), std::string::npos) << s.ToString();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_EQ(counters_->failures.load(), 1);
}

// A server that stops answering without closing its connections (SIGSTOP: a frozen host, or a
// link that swallows bytes) is noticed after the reply timeout, and the vector moves to the
// other replica unseen: without the timeout the step would wait for ever (keepalive is off).
TEST_F(ResumeTest, SilentServerIsLeftAfterTheReplyTimeout) {
  resume_.reply_timeout = std::chrono::milliseconds(500);
  std::unique_ptr<RemoteVectorEnv> remote;
  std::unique_ptr<LocalVectorEnv> local;
  MakePair(Spec(AutoresetMode::kNextStep), &remote, &local);
  const auto start = std::chrono::steady_clock::now();
  StepAlongside(remote.get(), local.get(), 120, 50, [&] { servers_[0]->Freeze(); });
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_EQ(remote->rebuilds(), 1);
  EXPECT_NE(remote->peer().find(addresses_[1].substr(addresses_[1].rfind(':'))), std::string::npos)
      << remote->peer();
  EXPECT_EQ(counters_->failures.load(), 0);
  remote.reset();
  servers_[0]->Signal(SIGKILL);  // a stopped process would sit out SIGTERM's grace period
  EXPECT_TRUE(servers_[0]->Wait(std::chrono::seconds(10)).has_value());
}

// Without resume the silent server's call fails, UNAVAILABLE and saying why, within the reply
// timeout instead of hanging.
TEST_F(ResumeTest, SilentServerWithoutResumeFailsWithinTheReplyTimeout) {
  resume_.enabled = false;
  resume_.reply_timeout = std::chrono::milliseconds(500);
  std::unique_ptr<RemoteVectorEnv> remote;
  std::unique_ptr<LocalVectorEnv> local;
  MakePair(Spec(AutoresetMode::kNextStep), &remote, &local);
  servers_[0]->Freeze();
  VectorStep r;
  const auto start = std::chrono::steady_clock::now();
  const Status s = remote->StepDiscrete(std::vector<int32_t>{0, 0, 0}, &r);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s.ToString();
  EXPECT_NE(s.message().find("no reply from"), std::string::npos) << s.ToString();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  remote.reset();  // its close is bounded by the same timeout
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(8));
  servers_[0]->Signal(SIGKILL);
  EXPECT_TRUE(servers_[0]->Wait(std::chrono::seconds(10)).has_value());
}

// A replica frozen before the vector is made (it accepts TCP, the kernel does that, but never
// completes the HTTP/2 handshake) is left after the reply timeout too, not after gRPC's own
// 20 s connect timeout: with resume the vector is made on the other replica, without it
// Create fails saying why.
TEST_F(ResumeTest, ReplicaFrozenBeforeConnectIsLeftAfterTheReplyTimeout) {
  servers_[0]->Freeze();
  resume_.reply_timeout = std::chrono::milliseconds(500);
  const VectorEnvSpec spec = Spec(AutoresetMode::kNextStep);
  auto start = std::chrono::steady_clock::now();
  std::unique_ptr<RemoteVectorEnv> remote;
  const Status made = RemoteVectorEnv::Create(resume_.reconnect(0), spec, resume_, &remote);
  ASSERT_TRUE(made.ok()) << made.ToString();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_NE(remote->peer().find(addresses_[1].substr(addresses_[1].rfind(':'))), std::string::npos)
      << remote->peer();
  remote.reset();

  resume_.enabled = false;
  start = std::chrono::steady_clock::now();
  const Status refused = RemoteVectorEnv::Create(resume_.reconnect(0), spec, resume_, &remote);
  EXPECT_EQ(refused.code(), StatusCode::kUnavailable) << refused.ToString();
  EXPECT_NE(refused.message().find("no reply from"), std::string::npos) << refused.ToString();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  servers_[0]->Signal(SIGKILL);
  EXPECT_TRUE(servers_[0]->Wait(std::chrono::seconds(10)).has_value());
}

}  // namespace
}  // namespace lander::testing
