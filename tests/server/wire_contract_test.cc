// Copyright 2026 The Lunar Lander Service Authors.
//
// The wire contract against a real lander-server process on loopback: remote equals local
// (bit-identical to the in-process simulator), Gymnasium 1.x's three autoreset modes, the
// Session stream's ordering and in-band errors, and every error code of the proto header.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "tests/server/server_test_util.h"

namespace lander::testing {
namespace {

using v1::AUTORESET_MODE_DISABLED;
using v1::AUTORESET_MODE_NEXT_STEP;
using v1::AUTORESET_MODE_SAME_STEP;

class WireContractTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = StartServerOrDie({"--workers", "2", "--max-batch", "64"});
  }
  static void TearDownTestSuite() { server_.reset(); }
  void SetUp() override { stub_ = NewStub(server_->grpc_address()); }

  // Unary Make that must succeed.
  uint64_t Make(const v1::MakeRequest& request, const std::string& client = "alice") {
    v1::MakeResponse response;
    auto context = ClientContextFor(client);
    const grpc::Status status = stub_->Make(context.get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(response.num_envs(), request.num_envs());
    return response.vector_id();
  }
  grpc::Status Reset(const v1::ResetRequest& request, v1::ResetResponse* response,
                     const std::string& client = "alice") {
    auto context = ClientContextFor(client);
    return stub_->Reset(context.get(), request, response);
  }
  grpc::Status Step(const v1::StepRequest& request, v1::StepResponse* response,
                    const std::string& client = "alice") {
    auto context = ClientContextFor(client);
    return stub_->Step(context.get(), request, response);
  }
  grpc::Status Close(uint64_t id, const std::string& client = "alice") {
    auto context = ClientContextFor(client);
    v1::CloseRequest request;
    request.set_vector_id(id);
    v1::CloseResponse response;
    return stub_->Close(context.get(), request, &response);
  }
  v1::ResetResponse ResetOk(uint64_t id, const std::string& client = "alice") {
    v1::ResetRequest request;
    request.set_vector_id(id);
    v1::ResetResponse response;
    const grpc::Status status = Reset(request, &response, client);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  }
  // A Step or Reset that must fail with `code` and a message that mentions `hint`.
  void ExpectStepError(const v1::StepRequest& request, grpc::StatusCode code, const char* hint) {
    v1::StepResponse response;
    const grpc::Status status = Step(request, &response);
    EXPECT_EQ(status.error_code(), code) << status.error_message();
    EXPECT_NE(status.error_message().find(hint), std::string::npos) << status.error_message();
  }
  void ExpectResetError(const v1::ResetRequest& request, grpc::StatusCode code, const char* hint) {
    v1::ResetResponse response;
    const grpc::Status status = Reset(request, &response);
    EXPECT_EQ(status.error_code(), code) << status.error_message();
    EXPECT_NE(status.error_message().find(hint), std::string::npos) << status.error_message();
  }
  v1::StepResponse StepOk(const v1::StepRequest& request, const std::string& client = "alice") {
    v1::StepResponse response;
    const grpc::Status status = Step(request, &response, client);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  }
  // Every malformed action of a reset discrete vector `id` (3 envs) and continuous `cid` (2
  // envs), and every malformed reset of `id`, each refused with its code.
  void ExpectEveryBadActionRefused(uint64_t id, uint64_t cid);
  void ExpectEveryBadResetRefused(uint64_t id);

  static std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<v1::LanderService::Stub> stub_;
};

std::unique_ptr<ServerProcess> WireContractTest::server_;

std::vector<int32_t> RandomDiscrete(std::mt19937* rng, int n) {
  std::uniform_int_distribution<int32_t> d(0, 3);
  std::vector<int32_t> a(n);
  for (auto& x : a) x = d(*rng);
  return a;
}

std::vector<float> RandomContinuous(std::mt19937* rng, int n) {
  std::uniform_real_distribution<float> d(-1.5f, 1.5f);  // also exercises clipping
  std::vector<float> a(2 * n);
  for (auto& x : a) x = d(*rng);
  return a;
}

TEST_F(WireContractTest, SpecReportsSpacesAndLimits) {
  v1::Spec spec;
  auto context = ClientContextFor("alice");
  ASSERT_TRUE(stub_->GetSpec(context.get(), v1::GetSpecRequest(), &spec).ok());
  EXPECT_EQ(spec.env_id(), "LunarLander-v3");
  EXPECT_EQ(spec.server_version(), "0.1.0");
  ASSERT_EQ(spec.observation_space().low_size(), kObservationSize);
  EXPECT_FLOAT_EQ(spec.observation_space().high(0), 2.5f);
  EXPECT_EQ(spec.discrete_actions(), 4);
  EXPECT_EQ(spec.continuous_action_space().shape(0), 2);
  EXPECT_EQ(spec.max_envs_per_vector(), 64);  // --max-batch 64
  EXPECT_EQ(spec.default_max_episode_steps(), 1000);
  EXPECT_DOUBLE_EQ(spec.reward_threshold(), 200.0);
  EXPECT_GT(spec.lease_timeout_seconds(), 0.0);
}

// Remote equals local, unary: discrete and continuous, with wind, over whole episodes
// (NEXT_STEP autoresets included).
TEST_F(WireContractTest, UnaryMatchesLocalBitForBit) {
  for (bool continuous : {false, true}) {
    SCOPED_TRACE(continuous ? "continuous" : "discrete");
    v1::MakeRequest make = MakeRequestFor(5, 1234, continuous);
    make.mutable_options()->set_enable_wind(true);
    make.mutable_options()->set_max_episode_steps(150);
    const uint64_t id = Make(make);
    auto local = LocalTwin(make);
    VectorStep expected;
    ASSERT_TRUE(local->Reset(ResetArgs{}, &expected).ok());
    ExpectSameReset(expected, ResetOk(id), "reset");
    std::mt19937 rng(7);
    int finished = 0;
    for (int t = 0; t < 320 && !HasFatalFailure(); ++t) {
      v1::StepResponse remote;
      if (continuous) {
        auto a = RandomContinuous(&rng, 5);
        ASSERT_TRUE(local->StepContinuous(a, &expected).ok());
        remote = StepOk(ContinuousStep(id, a));
      } else {
        auto a = RandomDiscrete(&rng, 5);
        ASSERT_TRUE(local->StepDiscrete(a, &expected).ok());
        remote = StepOk(DiscreteStep(id, a));
      }
      ExpectSameStep(expected, AutoresetMode::kNextStep, remote, "step " + std::to_string(t));
      for (int i = 0; i < 5; ++i) finished += expected.terminated[i] || expected.truncated[i];
    }
    EXPECT_GT(finished, 5) << "the run should cross episode boundaries";
    EXPECT_TRUE(Close(id).ok());
  }
}

// Remote equals local over a Session, per-env seeds and a masked reset included.
TEST_F(WireContractTest, SessionMatchesLocalBitForBit) {
  SessionClient session(stub_.get(), "alice");
  v1::MakeRequest make = MakeRequestFor(3, 99, false, AUTORESET_MODE_SAME_STEP);
  make.mutable_options()->set_max_episode_steps(60);
  v1::SessionResponse made = session.Call(AsSession(make));
  ASSERT_TRUE(made.has_make()) << made.DebugString();
  EXPECT_EQ(made.make().lease_timeout_seconds(), 0.0) << "session vectors are not leased";
  const uint64_t id = made.make().vector_id();
  auto local = LocalTwin(make);
  VectorStep expected;

  v1::ResetRequest reset;
  reset.set_vector_id(id);
  reset.mutable_seeds()->Add(11);
  reset.mutable_seeds()->Add(22);
  reset.mutable_seeds()->Add(33);
  ResetArgs args;
  args.seeds = {11, 22, 33};
  ASSERT_TRUE(local->Reset(args, &expected).ok());
  v1::SessionResponse r = session.Call(AsSession(reset));
  ASSERT_TRUE(r.has_reset()) << r.DebugString();
  ExpectSameReset(expected, r.reset(), "seeded reset");

  std::mt19937 rng(3);
  for (int t = 0; t < 150 && !HasFatalFailure(); ++t) {
    if (t == 75) {
      v1::ResetRequest masked;
      masked.set_vector_id(id);
      masked.set_seed(5);
      for (bool m : {false, true, false}) masked.add_mask(m);
      ResetArgs margs;
      margs.seed = 5;
      margs.mask = {0, 1, 0};
      ASSERT_TRUE(local->Reset(margs, &expected).ok());
      v1::SessionResponse mr = session.Call(AsSession(masked));
      ASSERT_TRUE(mr.has_reset()) << mr.DebugString();
      ExpectSameReset(expected, mr.reset(), "masked reset");
    }
    auto a = RandomDiscrete(&rng, 3);
    ASSERT_TRUE(local->StepDiscrete(a, &expected).ok());
    v1::SessionResponse s = session.Call(AsSession(DiscreteStep(id, a)));
    ASSERT_TRUE(s.has_step()) << s.DebugString();
    ExpectSameStep(expected, AutoresetMode::kSameStep, s.step(), "step " + std::to_string(t));
  }
  EXPECT_TRUE(session.Finish().ok());
}

// The make-time seed seeds the first reset (env i gets seed + i); an explicit reset seed wins.
TEST_F(WireContractTest, MakeSeedSeedsTheFirstResetOnly) {
  const uint64_t a = Make(MakeRequestFor(2, 500));
  const uint64_t b = Make(MakeRequestFor(2, 500));
  v1::ResetResponse ra = ResetOk(a);
  EXPECT_EQ(ra.SerializeAsString(), ResetOk(b).SerializeAsString());
  // Env 1 of a vector seeded 500 starts as env 0 of a vector seeded 501.
  const uint64_t c = Make(MakeRequestFor(1, 501));
  v1::ResetResponse rc = ResetOk(c);
  for (int k = 0; k < kObservationSize; ++k) {
    EXPECT_EQ(ra.observations(kObservationSize + k), rc.observations(k));
  }
  // The second reset carries on the RNG streams, so it differs from the first.
  EXPECT_NE(ResetOk(a).SerializeAsString(), ra.SerializeAsString());
  for (uint64_t id : {a, b, c}) EXPECT_TRUE(Close(id).ok());
}

// Gymnasium 1.x NEXT_STEP: the step after an env finished resets it, ignores its action, and
// returns the new first observation with reward 0 and both flags false.
TEST_F(WireContractTest, NextStepAutoresetAsGymnasium) {
  v1::MakeRequest make = MakeRequestFor(2, 42, false, AUTORESET_MODE_NEXT_STEP);
  make.mutable_options()->set_max_episode_steps(25);
  const uint64_t a = Make(make);
  const uint64_t b = Make(make);
  ResetOk(a);
  ResetOk(b);
  std::mt19937 rng(1);
  int finishing_step = -1;
  for (int t = 0; t < 30; ++t) {
    auto act = RandomDiscrete(&rng, 2);
    v1::StepResponse ra = StepOk(DiscreteStep(a, act));
    if (finishing_step >= 0) {
      // The autoreset step: action ignored (b gets different actions), reward 0, flags false.
      std::vector<int32_t> other = {(act[0] + 1) % 4, (act[1] + 2) % 4};
      v1::StepResponse rb = StepOk(DiscreteStep(b, other));
      EXPECT_EQ(ra.SerializeAsString(), rb.SerializeAsString()) << "actions must be ignored";
      for (int i = 0; i < 2; ++i) {
        EXPECT_EQ(ra.rewards(i), 0.0);
        EXPECT_FALSE(ra.terminated(i));
        EXPECT_FALSE(ra.truncated(i));
        EXPECT_EQ(ra.observations(i * kObservationSize + 6), 0.0f) << "legs not in contact";
        EXPECT_GT(ra.observations(i * kObservationSize + 1), 1.3f) << "back at the top";
      }
      // The next step is an ordinary step of the new episode.
      v1::StepResponse next = StepOk(DiscreteStep(a, act));
      EXPECT_NE(next.rewards(0), 0.0);
      break;
    }
    v1::StepResponse rb = StepOk(DiscreteStep(b, act));
    EXPECT_EQ(ra.SerializeAsString(), rb.SerializeAsString());
    if (ra.truncated(0)) {
      EXPECT_EQ(t, 24) << "time limit of 25 steps";
      EXPECT_TRUE(ra.truncated(1));
      EXPECT_NE(ra.rewards(0), 0.0) << "the final step carries its reward";
      finishing_step = t;
    }
  }
  ASSERT_EQ(finishing_step, 24);
  EXPECT_TRUE(Close(a).ok());
  EXPECT_TRUE(Close(b).ok());
}

// Gymnasium 1.x SAME_STEP: the finishing step returns the final step's reward and flags, the
// final observation beside the new episode's first one. Checked against a NEXT_STEP twin:
// SAME_STEP at t = NEXT_STEP at t (final observation) and t + 1 (first observation).
TEST_F(WireContractTest, SameStepAutoresetAsGymnasium) {
  v1::MakeRequest next_make = MakeRequestFor(3, 77, false, AUTORESET_MODE_NEXT_STEP);
  next_make.mutable_options()->set_max_episode_steps(40);
  v1::MakeRequest same_make = next_make;
  same_make.set_autoreset_mode(AUTORESET_MODE_SAME_STEP);
  const uint64_t next = Make(next_make);
  const uint64_t same = Make(same_make);
  ResetOk(next);
  ResetOk(same);
  std::mt19937 rng(5);
  bool checked = false;
  for (int t = 0; t < 45 && !checked; ++t) {
    auto act = RandomDiscrete(&rng, 3);
    v1::StepResponse n = StepOk(DiscreteStep(next, act));
    v1::StepResponse s = StepOk(DiscreteStep(same, act));
    ASSERT_EQ(s.has_final_observation_size(), 3) << "SAME_STEP always sends one flag per env";
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(s.rewards(i), n.rewards(i));
      EXPECT_EQ(s.terminated(i), n.terminated(i));
      EXPECT_EQ(s.truncated(i), n.truncated(i));
      EXPECT_EQ(s.has_final_observation(i), n.terminated(i) || n.truncated(i));
    }
    if (!(n.truncated(0) || n.terminated(0))) {
      EXPECT_EQ(s.final_observations_size(), 0);
      for (int k = 0; k < 3 * kObservationSize; ++k)
        EXPECT_EQ(s.observations(k), n.observations(k));
      continue;
    }
    // All three envs hit the 40-step limit together (no-op-free random play lasts longer).
    ASSERT_EQ(s.final_observations_size(), 3 * kObservationSize);
    for (int k = 0; k < 3 * kObservationSize; ++k) {
      EXPECT_EQ(s.final_observations(k), n.observations(k)) << "final observation " << k;
    }
    v1::StepResponse n_reset = StepOk(DiscreteStep(next, act));
    for (int k = 0; k < 3 * kObservationSize; ++k) {
      EXPECT_EQ(s.observations(k), n_reset.observations(k)) << "first observation " << k;
    }
    checked = true;
  }
  EXPECT_TRUE(checked);
  EXPECT_TRUE(Close(next).ok());
  EXPECT_TRUE(Close(same).ok());
}

// Gymnasium 1.x DISABLED: no implicit reset; stepping a finished env is FAILED_PRECONDITION
// (and changes nothing); a masked reset resets only the selected envs.
TEST_F(WireContractTest, DisabledAutoresetAsGymnasium) {
  v1::MakeRequest make = MakeRequestFor(2, 8, false, AUTORESET_MODE_DISABLED);
  make.mutable_options()->set_max_episode_steps(1000);
  const uint64_t id = Make(make);
  auto local = LocalTwin(make);
  VectorStep expected;
  ASSERT_TRUE(local->Reset(ResetArgs{}, &expected).ok());
  ExpectSameReset(expected, ResetOk(id), "reset");
  // No-ops: both landers fall until they crash or come to rest.
  int t = 0;
  bool env0_done = false;
  bool env1_done = false;
  while (!(env0_done || env1_done) && t < 1000) {
    ASSERT_TRUE(local->StepDiscrete(std::vector<int32_t>{0, 0}, &expected).ok());
    v1::StepResponse r = StepOk(DiscreteStep(id, {0, 0}));
    ExpectSameStep(expected, AutoresetMode::kDisabled, r, "step " + std::to_string(t));
    ASSERT_FALSE(HasFatalFailure());
    env0_done = r.terminated(0) || r.truncated(0);
    env1_done = r.terminated(1) || r.truncated(1);
    ++t;
  }
  ASSERT_TRUE(env0_done || env1_done) << "no-op falls end within the time limit";
  const int finished = env0_done ? 0 : 1;
  v1::StepResponse refused;
  grpc::Status status = Step(DiscreteStep(id, {0, 0}), &refused);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("env " + std::to_string(finished)), std::string::npos)
      << status.error_message();
  EXPECT_NE(status.error_message().find("mask"), std::string::npos) << status.error_message();

  // Reset only the finished env; the other keeps its state and reports its last observation.
  v1::ResetRequest masked;
  masked.set_vector_id(id);
  masked.add_mask(finished == 0);
  masked.add_mask(finished == 1);
  const std::vector<float> before(expected.observations.begin(), expected.observations.end());
  ResetArgs margs;
  margs.mask = {static_cast<uint8_t>(finished == 0), static_cast<uint8_t>(finished == 1)};
  ASSERT_TRUE(local->Reset(margs, &expected).ok());
  v1::ResetResponse rr;
  ASSERT_TRUE(Reset(masked, &rr).ok());
  ExpectSameReset(expected, rr, "masked reset");
  const int kept = 1 - finished;
  for (int k = 0; k < kObservationSize; ++k) {
    EXPECT_EQ(rr.observations(kept * kObservationSize + k), before[kept * kObservationSize + k]);
  }
  // Stepping goes on where the refused request left it: the error changed nothing.
  if (!(env0_done && env1_done)) {
    ASSERT_TRUE(local->StepDiscrete(std::vector<int32_t>{0, 0}, &expected).ok());
    ExpectSameStep(expected, AutoresetMode::kDisabled, StepOk(DiscreteStep(id, {0, 0})),
                   "after masked reset");
  }
  EXPECT_TRUE(Close(id).ok());
}

// A client may send several requests before reading; replies come back in request order,
// an in-band error answers its own request, and the stream goes on.
TEST_F(WireContractTest, SessionPipelinesInOrderWithInBandErrors) {
  SessionClient session(stub_.get(), "bob");
  v1::MakeRequest make = MakeRequestFor(4, 2024);
  v1::SessionResponse made = session.Call(AsSession(make));
  ASSERT_TRUE(made.has_make());
  const uint64_t id = made.make().vector_id();
  auto local = LocalTwin(make);
  VectorStep expected;
  ASSERT_TRUE(local->Reset(ResetArgs{}, &expected).ok());
  v1::ResetRequest reset;
  reset.set_vector_id(id);

  constexpr int kSteps = 40;
  constexpr int kBadAt = 17;
  std::mt19937 rng(9);
  std::vector<std::vector<int32_t>> actions;
  ASSERT_TRUE(session.Send(AsSession(reset)));
  for (int t = 0; t < kSteps; ++t) {
    actions.push_back(RandomDiscrete(&rng, 4));
    if (t == kBadAt) {
      ASSERT_TRUE(session.Send(AsSession(DiscreteStep(id, {0, 1, 9, 0}))));
    }
    ASSERT_TRUE(session.Send(AsSession(DiscreteStep(id, actions.back()))));
  }
  ASSERT_TRUE(session.Send(v1::SessionRequest()));  // empty: in-band INVALID_ARGUMENT
  v1::SessionResponse r;
  ASSERT_TRUE(session.Receive(&r));
  ASSERT_TRUE(r.has_reset()) << r.DebugString();
  ExpectSameReset(expected, r.reset(), "reset");
  for (int t = 0; t < kSteps; ++t) {
    if (t == kBadAt) {
      ASSERT_TRUE(session.Receive(&r));
      ASSERT_TRUE(r.has_error()) << r.DebugString();
      EXPECT_EQ(r.error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
      EXPECT_NE(r.error().message().find("env 2"), std::string::npos) << r.error().message();
    }
    ASSERT_TRUE(local->StepDiscrete(actions[t], &expected).ok());
    ASSERT_TRUE(session.Receive(&r));
    ASSERT_TRUE(r.has_step()) << "reply " << t << ": " << r.DebugString();
    ExpectSameStep(expected, AutoresetMode::kNextStep, r.step(), "step " + std::to_string(t));
    ASSERT_FALSE(HasFatalFailure());
  }
  ASSERT_TRUE(session.Receive(&r));
  ASSERT_TRUE(r.has_error());
  EXPECT_EQ(r.error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  // Still usable after the errors.
  v1::SessionRequest spec_request;
  spec_request.mutable_get_spec();
  EXPECT_TRUE(session.Call(spec_request).has_spec());
  EXPECT_TRUE(session.Finish().ok());
}

// A client that sends far ahead before reading, with 64-env replies (about 450 KB in flight):
// nothing is lost or reordered.
TEST_F(WireContractTest, DeepSessionPipelineKeepsEveryReplyInOrder) {
  SessionClient session(stub_.get(), "eager");
  v1::MakeRequest make = MakeRequestFor(64, 77);
  v1::SessionResponse made = session.Call(AsSession(make));
  ASSERT_TRUE(made.has_make());
  const uint64_t id = made.make().vector_id();
  v1::ResetRequest reset;
  reset.set_vector_id(id);
  ASSERT_TRUE(session.Call(AsSession(reset)).has_reset());
  auto local = LocalTwin(make);
  VectorStep expected;
  ASSERT_TRUE(local->Reset(ResetArgs{}, &expected).ok());
  constexpr int kAhead = 150;  // ~3 KB per reply
  std::mt19937 rng(4);
  std::vector<std::vector<int32_t>> actions;
  for (int t = 0; t < kAhead; ++t) {
    actions.push_back(RandomDiscrete(&rng, 64));
    ASSERT_TRUE(session.Send(AsSession(DiscreteStep(id, actions.back()))));
  }
  for (int t = 0; t < kAhead; ++t) {
    ASSERT_TRUE(local->StepDiscrete(actions[t], &expected).ok());
    v1::SessionResponse r;
    ASSERT_TRUE(session.Receive(&r));
    ASSERT_TRUE(r.has_step()) << r.DebugString();
    ExpectSameStep(expected, AutoresetMode::kNextStep, r.step(), "step " + std::to_string(t));
    ASSERT_FALSE(HasFatalFailure());
  }
  EXPECT_TRUE(session.Finish().ok());
}

struct BadMake {
  const char* what;
  v1::MakeRequest request;
  grpc::StatusCode code;
  const char* hint;  // a word the message must contain
};

TEST_F(WireContractTest, MakeErrors) {
  std::vector<BadMake> cases;
  auto add = [&](const char* what, auto edit, grpc::StatusCode code, const char* hint) {
    v1::MakeRequest r = MakeRequestFor(2, 1);
    edit(&r);
    cases.push_back({what, r, code, hint});
  };
  add(
      "zero envs", [](v1::MakeRequest* r) { r->set_num_envs(0); },
      grpc::StatusCode::INVALID_ARGUMENT, "num_envs");
  add(
      "negative envs", [](v1::MakeRequest* r) { r->set_num_envs(-3); },
      grpc::StatusCode::INVALID_ARGUMENT, "num_envs");
  add(
      "over max batch", [](v1::MakeRequest* r) { r->set_num_envs(65); },
      grpc::StatusCode::RESOURCE_EXHAUSTED, "max-batch");
  add(
      "gravity too strong", [](v1::MakeRequest* r) { r->mutable_options()->set_gravity(-12.5); },
      grpc::StatusCode::INVALID_ARGUMENT, "gravity");
  add(
      "gravity zero", [](v1::MakeRequest* r) { r->mutable_options()->set_gravity(0.0); },
      grpc::StatusCode::INVALID_ARGUMENT, "gravity");
  add(
      "gravity NaN",
      [](v1::MakeRequest* r) {
        r->mutable_options()->set_gravity(std::numeric_limits<double>::quiet_NaN());
      },
      grpc::StatusCode::INVALID_ARGUMENT, "gravity");
  add(
      "wind power infinite",
      [](v1::MakeRequest* r) {
        r->mutable_options()->set_wind_power(std::numeric_limits<double>::infinity());
      },
      grpc::StatusCode::INVALID_ARGUMENT, "wind_power");
  add(
      "turbulence NaN",
      [](v1::MakeRequest* r) {
        r->mutable_options()->set_turbulence_power(std::numeric_limits<double>::quiet_NaN());
      },
      grpc::StatusCode::INVALID_ARGUMENT, "turbulence_power");
  add(
      "time limit zero", [](v1::MakeRequest* r) { r->mutable_options()->set_max_episode_steps(0); },
      grpc::StatusCode::INVALID_ARGUMENT, "max_episode_steps");
  add(
      "unknown autoreset mode",
      [](v1::MakeRequest* r) { r->set_autoreset_mode(static_cast<v1::AutoresetMode>(7)); },
      grpc::StatusCode::INVALID_ARGUMENT, "autoreset_mode");
  SessionClient session(stub_.get(), "carol");
  for (const BadMake& c : cases) {
    SCOPED_TRACE(c.what);
    v1::MakeResponse response;
    auto context = ClientContextFor("carol");
    grpc::Status status = stub_->Make(context.get(), c.request, &response);
    EXPECT_EQ(status.error_code(), c.code) << status.error_message();
    EXPECT_NE(status.error_message().find(c.hint), std::string::npos) << status.error_message();
    // The same error in-band on a session, which stays open.
    v1::SessionResponse r = session.Call(AsSession(c.request));
    ASSERT_TRUE(r.has_error()) << r.DebugString();
    EXPECT_EQ(r.error().code(), static_cast<int>(c.code));
    EXPECT_EQ(r.error().message(), status.error_message());
  }
  EXPECT_TRUE(session.Finish().ok());
}

void WireContractTest::ExpectEveryBadActionRefused(uint64_t id, uint64_t cid) {
  const auto invalid = grpc::StatusCode::INVALID_ARGUMENT;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  ExpectStepError(DiscreteStep(id, {0, 0}), invalid, "3 envs");
  ExpectStepError(DiscreteStep(id, {0, 0, 0, 0}), invalid, "3 envs");
  ExpectStepError(DiscreteStep(id, {}), invalid, "3 envs");
  ExpectStepError(DiscreteStep(id, {0, 4, 0}), invalid, "env 1");
  ExpectStepError(DiscreteStep(id, {0, 0, -1}), invalid, "env 2");
  ExpectStepError(ContinuousStep(id, {0, 0, 0, 0, 0, 0}), invalid, "discrete");
  v1::StepRequest both = DiscreteStep(id, {0, 0, 0});
  both.add_continuous_actions(0.0f);
  ExpectStepError(both, invalid, "not both");
  ExpectStepError(ContinuousStep(cid, {0, 0, nan, 0}), invalid, "env 1");
  ExpectStepError(ContinuousStep(cid, {inf, 0, 0, 0}), invalid, "finite");
  ExpectStepError(ContinuousStep(cid, {0, 0, 0}), invalid, "send 4");
  ExpectStepError(DiscreteStep(cid, {0, 0}), invalid, "continuous");
  ExpectStepError(DiscreteStep(987654321, {0, 0, 0}), grpc::StatusCode::NOT_FOUND, "make");
}

void WireContractTest::ExpectEveryBadResetRefused(uint64_t id) {
  v1::ResetRequest r;
  r.set_vector_id(id);
  r.add_seeds(1);
  r.add_seeds(2);
  ExpectResetError(r, grpc::StatusCode::INVALID_ARGUMENT, "2 seeds");
  r.add_seeds(3);
  r.set_seed(4);
  ExpectResetError(r, grpc::StatusCode::INVALID_ARGUMENT, "not both");
  v1::ResetRequest m;
  m.set_vector_id(id);
  m.add_mask(true);
  ExpectResetError(m, grpc::StatusCode::INVALID_ARGUMENT, "mask");
  m.set_vector_id(id + 1);
  ExpectResetError(m, grpc::StatusCode::NOT_FOUND, "no vector");
}

TEST_F(WireContractTest, StepAndResetErrorsChangeNothing) {
  v1::MakeRequest make = MakeRequestFor(3, 31);
  const uint64_t id = Make(make);
  v1::MakeRequest cmake = MakeRequestFor(2, 32, /*continuous=*/true);
  const uint64_t cid = Make(cmake);
  // Before the first reset.
  ExpectStepError(DiscreteStep(id, {0, 0, 0}), grpc::StatusCode::FAILED_PRECONDITION, "Reset");
  ExpectStepError(ContinuousStep(cid, {0, 0, 0, 0}), grpc::StatusCode::FAILED_PRECONDITION,
                  "Reset");

  auto local = LocalTwin(make);
  auto clocal = LocalTwin(cmake);
  VectorStep expected, cexpected;
  ASSERT_TRUE(local->Reset(ResetArgs{}, &expected).ok());
  ASSERT_TRUE(clocal->Reset(ResetArgs{}, &cexpected).ok());
  ResetOk(id);
  ResetOk(cid);
  ExpectEveryBadActionRefused(id, cid);
  ExpectEveryBadResetRefused(id);

  // None of it touched the envs: the trajectories continue exactly as the local twins'.
  ASSERT_TRUE(local->StepDiscrete(std::vector<int32_t>{1, 2, 3}, &expected).ok());
  ExpectSameStep(expected, AutoresetMode::kNextStep, StepOk(DiscreteStep(id, {1, 2, 3})),
                 "after errors");
  ASSERT_TRUE(clocal->StepContinuous(std::vector<float>{0.7f, -0.6f, 1.0f, 0.2f}, &cexpected).ok());
  ExpectSameStep(cexpected, AutoresetMode::kNextStep,
                 StepOk(ContinuousStep(cid, {0.7f, -0.6f, 1.0f, 0.2f})), "after errors");

  EXPECT_TRUE(Close(id).ok());
  EXPECT_EQ(Close(id).error_code(), grpc::StatusCode::NOT_FOUND) << "closed twice";
  ExpectStepError(DiscreteStep(id, {0, 0, 0}), grpc::StatusCode::NOT_FOUND, "closed");
  EXPECT_TRUE(Close(cid).ok());
}

// Vectors are private to their client id: another client gets NOT_FOUND for every call,
// exactly as for a handle that never existed, and cannot disturb the owner's envs.
TEST_F(WireContractTest, OtherClientsCannotTouchAVector) {
  v1::MakeRequest make = MakeRequestFor(2, 64);
  const uint64_t id = Make(make, "owner");
  auto local = LocalTwin(make);
  VectorStep expected;
  ASSERT_TRUE(local->Reset(ResetArgs{}, &expected).ok());
  ResetOk(id, "owner");

  v1::ResetRequest reset;
  reset.set_vector_id(id);
  v1::ResetResponse reset_response;
  EXPECT_EQ(Reset(reset, &reset_response, "intruder").error_code(), grpc::StatusCode::NOT_FOUND);
  v1::StepResponse step_response;
  EXPECT_EQ(Step(DiscreteStep(id, {2, 2}), &step_response, "intruder").error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(Close(id, "intruder").error_code(), grpc::StatusCode::NOT_FOUND);
  {
    v1::RenderRequest render;
    render.set_vector_id(id);
    v1::RenderResponse response;
    auto context = ClientContextFor("intruder");
    EXPECT_EQ(stub_->Render(context.get(), render, &response).error_code(),
              grpc::StatusCode::NOT_FOUND);
  }
  // Without a client id the peer address is the identity, which is not "owner" either.
  EXPECT_EQ(Step(DiscreteStep(id, {2, 2}), &step_response, "").error_code(),
            grpc::StatusCode::NOT_FOUND);
  {
    SessionClient intruder(stub_.get(), "intruder");
    v1::SessionResponse r = intruder.Call(AsSession(DiscreteStep(id, {2, 2})));
    ASSERT_TRUE(r.has_error());
    EXPECT_EQ(r.error().code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  }
  ASSERT_TRUE(local->StepDiscrete(std::vector<int32_t>{1, 3}, &expected).ok());
  ExpectSameStep(expected, AutoresetMode::kNextStep, StepOk(DiscreteStep(id, {1, 3}), "owner"),
                 "owner's step");
  EXPECT_TRUE(Close(id, "owner").ok());
}

TEST_F(WireContractTest, RenderErrors) {
  auto render = [&](uint64_t id, int index) {
    v1::RenderRequest request;
    request.set_vector_id(id);
    request.set_env_index(index);
    v1::RenderResponse response;
    auto context = ClientContextFor("alice");
    return stub_->Render(context.get(), request, &response);
  };
  const uint64_t plain = Make(MakeRequestFor(2, 1));
  grpc::Status status = render(plain, 0);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("render = true"), std::string::npos);

  v1::MakeRequest make = MakeRequestFor(2, 1);
  make.mutable_options()->set_render(true);
  const uint64_t drawn = Make(make);
  EXPECT_EQ(render(drawn, 2).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(render(drawn, -1).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  status = render(drawn, 1);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("before reset"), std::string::npos);
  EXPECT_EQ(render(12345, 0).error_code(), grpc::StatusCode::NOT_FOUND);
  // The vector is not left busy by a failed render.
  ResetOk(drawn);
  EXPECT_TRUE(Close(plain).ok());
  EXPECT_TRUE(Close(drawn).ok());
}

// Unary requests on one vector must not overlap: the second gets ABORTED while the first runs
// (a 64-env step takes about a millisecond of physics, so back-to-back async calls collide).
TEST_F(WireContractTest, OverlappingUnaryRequestsOnOneVectorAreAborted) {
  const uint64_t id = Make(MakeRequestFor(64, 3));
  ResetOk(id);
  const v1::StepRequest step = DiscreteStep(id, std::vector<int32_t>(64, 2));
  int aborted = 0;
  int ok = 0;
  for (int round = 0; round < 50 && aborted == 0; ++round) {
    constexpr int kInFlight = 4;
    grpc::CompletionQueue cq;
    std::unique_ptr<grpc::ClientContext> contexts[kInFlight];
    v1::StepResponse responses[kInFlight];
    grpc::Status statuses[kInFlight];
    std::unique_ptr<grpc::ClientAsyncResponseReader<v1::StepResponse>> calls[kInFlight];
    for (int k = 0; k < kInFlight; ++k) {
      contexts[k] = ClientContextFor("alice");
      calls[k] = stub_->AsyncStep(contexts[k].get(), step, &cq);
      calls[k]->Finish(&responses[k], &statuses[k], reinterpret_cast<void*>(k));
    }
    for (int k = 0; k < kInFlight; ++k) {
      void* tag;
      bool got;
      ASSERT_TRUE(cq.Next(&tag, &got));
      const grpc::Status& s = statuses[reinterpret_cast<intptr_t>(tag)];
      if (s.ok()) {
        ++ok;
      } else {
        EXPECT_EQ(s.error_code(), grpc::StatusCode::ABORTED) << s.error_message();
        EXPECT_NE(s.error_message().find("busy"), std::string::npos);
        ++aborted;
      }
    }
  }
  EXPECT_GT(aborted, 0) << "overlapping calls should have collided at least once";
  EXPECT_GT(ok, 0);
  ResetOk(id);  // and the vector is usable afterwards
  EXPECT_TRUE(Close(id).ok());
}

}  // namespace
}  // namespace lander::testing
