// Copyright 2026 The Lunar Lander Service Authors.
//
// Resumable envs and the drain over real lander-server processes on loopback (issue 17): a
// journaled vector moves from one server to another and steps on there bit for bit; a
// SIGTERMed server refuses Make (UNAVAILABLE), flags every session reply and unary trailer as
// draining, keeps serving the vectors it holds, and exits as soon as its clients have left,
// long before its drain timeout.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tests/server/server_test_util.h"

namespace lander::testing {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::string Bits(const google::protobuf::RepeatedField<float>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
}

v1::Spec SpecOf(v1::LanderService::Stub* stub) {
  auto context = ClientContextFor("spec");
  v1::Spec spec;
  EXPECT_TRUE(stub->GetSpec(context.get(), v1::GetSpecRequest(), &spec).ok());
  return spec;
}

TEST(ResumeWireTest, JournaledVectorMovesToAnotherServer) {
  auto a = StartServerOrDie({"--workers", "1"});
  auto b = StartServerOrDie({"--workers", "1"});
  auto stub_a = NewStub(a->grpc_address());
  auto stub_b = NewStub(b->grpc_address());
  const v1::Spec spec = SpecOf(stub_a.get());
  EXPECT_NE(std::find(spec.capabilities().begin(), spec.capabilities().end(), "resume"),
            spec.capabilities().end());
  EXPECT_FALSE(spec.build_id().empty());
  EXPECT_EQ(spec.build_id(), SpecOf(stub_b.get()).build_id());

  v1::MakeRequest make = MakeRequestFor(3, 21, /*continuous=*/true);
  make.set_journal(true);
  SessionClient session(stub_a.get(), "mover");
  const uint64_t id = session.Call(AsSession(make)).make().vector_id();
  v1::ResetRequest reset;
  reset.set_vector_id(id);
  const v1::SessionResponse reset_reply = session.Call(AsSession(reset));
  ASSERT_EQ(reset_reply.reset().episode_starts_size(), 3);
  v1::MakeRequest rebuild = make;
  for (const v1::EpisodeStart& start : reset_reply.reset().episode_starts()) {
    rebuild.add_resume()->set_episode_start(start.state());
  }
  // 20 steps of a gentle main engine: no episode ends, so no new starts to journal.
  const std::vector<float> actions = {0.3f, 0.1f, 0.6f, -0.2f, 0.0f, 0.0f};
  v1::StepResponse last;
  for (int t = 0; t < 20; ++t) {
    last = session.Call(AsSession(ContinuousStep(id, actions))).step();
    ASSERT_EQ(last.episode_starts_size(), 0);
    for (int i = 0; i < 3; ++i) {
      rebuild.mutable_resume(i)->add_continuous_actions(actions[2 * i]);
      rebuild.mutable_resume(i)->add_continuous_actions(actions[2 * i + 1]);
    }
  }
  for (int i = 0; i < 3; ++i) {
    auto* expected = rebuild.mutable_resume(i)->mutable_expected_observation();
    expected->Add(last.observations().begin() + 8 * i, last.observations().begin() + 8 * i + 8);
  }
  auto context = ClientContextFor("mover");
  v1::MakeResponse moved;
  const grpc::Status status = stub_b->Make(context.get(), rebuild, &moved);
  ASSERT_TRUE(status.ok()) << status.error_message();
  for (int t = 0; t < 5; ++t) {
    const v1::StepResponse on_a = session.Call(AsSession(ContinuousStep(id, actions))).step();
    auto step_context = ClientContextFor("mover");
    v1::StepResponse on_b;
    ASSERT_TRUE(
        stub_b->Step(step_context.get(), ContinuousStep(moved.vector_id(), actions), &on_b).ok());
    EXPECT_EQ(Bits(on_a.observations()), Bits(on_b.observations())) << "step " << t;
    EXPECT_EQ(on_a.rewards(0), on_b.rewards(0));
  }
  // Altered: the observation misses by one ulp, so the rebuild is refused and nothing stays.
  rebuild.mutable_resume(0)->mutable_expected_observation()->Set(
      0, std::nextafter(rebuild.resume(0).expected_observation(0), 2.0f));
  auto close_context = ClientContextFor("mover");
  v1::CloseRequest close;
  close.set_vector_id(moved.vector_id());
  v1::CloseResponse closed;
  EXPECT_TRUE(stub_b->Close(close_context.get(), close, &closed).ok());
  auto refused_context = ClientContextFor("mover2");
  EXPECT_EQ(stub_b->Make(refused_context.get(), rebuild, &moved).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

std::string TrailerOf(const grpc::ClientContext& context, const std::string& key) {
  const auto& trailers = context.GetServerTrailingMetadata();
  const auto it = trailers.find(key);
  return it == trailers.end() ? "" : std::string(it->second.data(), it->second.size());
}

TEST(ResumeWireTest, DrainRefusesMakeFlagsRepliesAndEndsWhenClientsLeave) {
  auto server = StartServerOrDie({"--grace-period", "60"});
  auto stub = NewStub(server->grpc_address());
  v1::MakeRequest make = MakeRequestFor(2, 5);
  make.set_journal(true);
  auto session = std::make_unique<SessionClient>(stub.get(), "drainee");
  const uint64_t session_vector = session->Call(AsSession(make)).make().vector_id();
  v1::ResetRequest reset;
  reset.set_vector_id(session_vector);
  EXPECT_FALSE(session->Call(AsSession(reset)).draining());
  v1::MakeResponse made;
  auto make_context = ClientContextFor("unary");
  ASSERT_TRUE(stub->Make(make_context.get(), MakeRequestFor(1, 6), &made).ok());
  EXPECT_EQ(TrailerOf(*make_context, "x-lander-draining"), "");

  server->Signal(SIGTERM);
  // The signal is handled asynchronously: wait for the first reply that says so.
  v1::SessionResponse reply;
  const auto give_up = Clock::now() + milliseconds(10000);
  do {
    reply = session->Call(AsSession(DiscreteStep(session_vector, {0, 0})));
    ASSERT_TRUE(reply.has_step()) << "the session's vector keeps working while draining";
  } while (!reply.draining() && Clock::now() < give_up);
  ASSERT_TRUE(reply.draining());
  const v1::SessionResponse refused = session->Call(AsSession(MakeRequestFor(1, 7)));
  EXPECT_TRUE(refused.draining());
  EXPECT_EQ(refused.error().code(), static_cast<int>(grpc::StatusCode::UNAVAILABLE));
  EXPECT_NE(refused.error().message().find("another replica"), std::string::npos);

  auto unary_make = ClientContextFor("unary");
  EXPECT_EQ(stub->Make(unary_make.get(), MakeRequestFor(1, 8), &made).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(TrailerOf(*unary_make, "x-lander-draining"), "1");
  v1::ResetRequest unary_reset;
  unary_reset.set_vector_id(made.vector_id());
  auto reset_context = ClientContextFor("unary");
  v1::ResetResponse reset_reply;
  EXPECT_TRUE(stub->Reset(reset_context.get(), unary_reset, &reset_reply).ok());
  EXPECT_EQ(TrailerOf(*reset_context, "x-lander-draining"), "1");

  EXPECT_FALSE(server->Wait(milliseconds(300)).has_value())
      << "the server must wait for its session to move";
  const auto left_at = Clock::now();
  EXPECT_TRUE(session->Finish().ok());
  session.reset();
  const std::optional<int> exit_code = server->Wait(milliseconds(15000));
  ASSERT_TRUE(exit_code.has_value()) << "server still running after its session left";
  EXPECT_EQ(*exit_code, 0);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - left_at).count(), 10.0)
      << "the server must exit once no session or journaled vector is left, not at the timeout";
}

}  // namespace
}  // namespace lander::testing
