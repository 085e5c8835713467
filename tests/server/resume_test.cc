// Copyright 2026 The Lunar Lander Service Authors.
//
// Resumable envs through RequestRunner (issue 17): the EpisodeStart bytes (round trip and
// every refusal), journaled Reset/Step replies, Make with resume on a second "replica" that
// then steps bit for bit like the first, and each refusal of a rebuild with its code, leaving
// nothing allocated. The draining switch refuses Make.

#include "server/resume.h"

#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/env_registry.h"
#include "server/request_runner.h"
#include "server/sim/worker_pool.h"
#include "tests/support/recorded_completion.h"

namespace lander::server {
namespace {

Status Await(testing::RecordedCompletion* done) {
  EXPECT_TRUE(done->WaitFor(std::chrono::seconds(60))) << "a request never completed";
  EXPECT_EQ(done->calls(), 1);
  return done->status();
}

constexpr ServerLimits kLimits{.max_envs_total = 64,
                               .max_envs_per_client = 16,
                               .max_envs_per_vector = 16,
                               .lease_timeout_seconds = 0};

// One server: registry, pool and runner.
struct Replica {
  Replica() : registry(kLimits, nullptr), runner(kLimits, &registry, &pool, nullptr) {}
  WorkerPool pool{2};
  EnvRegistry registry;
  RequestRunner runner;

  Status Make(const v1::MakeRequest& request, v1::MakeResponse* made, const char* client = "c") {
    testing::RecordedCompletion done;
    runner.Make(Caller{.client_id = client}, request, made, &done);
    return Await(&done);
  }
  Status Reset(uint64_t id, v1::ResetResponse* out) {
    v1::ResetRequest request;
    request.set_vector_id(id);
    testing::RecordedCompletion done;
    runner.Reset(Caller{.client_id = "c"}, request, out, &done);
    return Await(&done);
  }
  Status Step(const v1::StepRequest& request, v1::StepResponse* out) {
    testing::RecordedCompletion done;
    runner.Step(Caller{.client_id = "c"}, request, out, &done);
    return Await(&done);
  }
};

// What a journaling client keeps, per env, and the rebuild request it would send.
class Journal {
 public:
  explicit Journal(const v1::MakeRequest& make) : make_(make), envs_(make.num_envs()) {}

  void OnReset(const v1::ResetResponse& reply) {
    Apply(reply.episode_starts());
    SetObservations(reply.observations());
  }
  void OnStep(const v1::StepRequest& step, const v1::StepResponse& reply) {
    std::map<int, bool> began;
    for (const auto& start : reply.episode_starts()) began[start.env_index()] = true;
    for (int i = 0; i < make_.num_envs(); ++i) {
      if (began[i]) continue;  // NEXT_STEP's reset step, or SAME_STEP's ended episode
      if (make_.options().continuous()) {
        envs_[i].add_continuous_actions(step.continuous_actions(2 * i));
        envs_[i].add_continuous_actions(step.continuous_actions(2 * i + 1));
      } else {
        envs_[i].add_discrete_actions(step.discrete_actions(i));
      }
    }
    Apply(reply.episode_starts());
    SetObservations(reply.observations());
  }
  v1::MakeRequest Rebuild() const {
    v1::MakeRequest request = make_;
    for (const v1::EnvResume& env : envs_) *request.add_resume() = env;
    return request;
  }

 private:
  void Apply(const google::protobuf::RepeatedPtrField<v1::EpisodeStart>& starts) {
    for (const v1::EpisodeStart& start : starts) {
      v1::EnvResume& env = envs_[start.env_index()];
      env.Clear();
      env.set_episode_start(start.state());
    }
  }
  void SetObservations(const google::protobuf::RepeatedField<float>& obs) {
    for (int i = 0; i < make_.num_envs(); ++i) {
      auto* expected = envs_[i].mutable_expected_observation();
      expected->Clear();
      for (int k = 0; k < 8; ++k) expected->Add(obs[8 * i + k]);
    }
  }

  v1::MakeRequest make_;
  std::vector<v1::EnvResume> envs_;
};

v1::StepRequest RandomStep(uint64_t id, const v1::MakeRequest& make, int t) {
  v1::StepRequest step;
  step.set_vector_id(id);
  for (int i = 0; i < make.num_envs(); ++i) {
    const uint32_t r = static_cast<uint32_t>((t * 2654435761u) ^ (i * 40503u));
    if (make.options().continuous()) {
      step.add_continuous_actions(static_cast<float>(r % 200) / 100.0f - 1.0f);
      step.add_continuous_actions(static_cast<float>((r >> 8) % 200) / 100.0f - 1.0f);
    } else {
      step.add_discrete_actions(static_cast<int32_t>(r % 4));
    }
  }
  return step;
}

bool SameReply(const v1::StepResponse& a, const v1::StepResponse& b) {
  auto bits = [](const auto& field) {
    return std::string(reinterpret_cast<const char*>(field.data()),
                       field.size() * sizeof(*field.data()));
  };
  return bits(a.observations()) == bits(b.observations()) &&
         bits(a.rewards()) == bits(b.rewards()) &&
         std::vector<bool>(a.terminated().begin(), a.terminated().end()) ==
             std::vector<bool>(b.terminated().begin(), b.terminated().end()) &&
         std::vector<bool>(a.truncated().begin(), a.truncated().end()) ==
             std::vector<bool>(b.truncated().begin(), b.truncated().end()) &&
         a.episode_starts_size() == b.episode_starts_size();
}

v1::MakeRequest MakeFor(v1::AutoresetMode mode, bool continuous, uint64_t seed) {
  v1::MakeRequest make;
  make.set_num_envs(4);
  make.set_seed(seed);
  make.set_autoreset_mode(mode);
  make.set_journal(true);
  make.mutable_options()->set_continuous(continuous);
  make.mutable_options()->set_enable_wind(continuous);
  make.mutable_options()->set_max_episode_steps(30);
  return make;
}

TEST(EpisodeStartTest, RoundTripsAndRefusesAlteredBytes) {
  EpisodeStartRecord record;
  record.rng = NumpyGenerator(77).state();
  record.rng.has_uint32 = true;
  record.rng.uinteger = 0xdeadbeef;
  record.spec_fingerprint = 0x1234;
  std::string bytes;
  EncodeEpisodeStart(record, &bytes);
  ASSERT_EQ(bytes.size(), kEpisodeStartSize);
  EpisodeStartRecord back;
  ASSERT_TRUE(DecodeEpisodeStart(bytes, &back).ok());
  EXPECT_EQ(back.rng, record.rng);
  EXPECT_EQ(back.spec_fingerprint, record.spec_fingerprint);

  auto refused = [&](std::string altered) {
    const Status s = DecodeEpisodeStart(altered, &back);
    return s.code() == StatusCode::kInvalidArgument && !s.message().empty();
  };
  EXPECT_TRUE(refused(""));
  EXPECT_TRUE(refused(bytes.substr(0, bytes.size() - 1)));
  EXPECT_TRUE(refused(bytes + "x"));
  std::string version = bytes;
  version[0] = 2;
  EXPECT_TRUE(refused(version));
  std::string build = bytes;
  build[3] ^= 1;  // the build hash
  EXPECT_TRUE(refused(build));
  std::string even_inc = bytes;
  even_inc[33] &= ~1;
  EXPECT_TRUE(refused(even_inc));
  std::string flag = bytes;
  flag[49] = 2;
  EXPECT_TRUE(refused(flag));
  EXPECT_NE(BuildId().find("box2d 2.4"), std::string::npos) << BuildId();
}

class RebuildTest : public ::testing::TestWithParam<std::tuple<v1::AutoresetMode, bool>> {};

// Many checkpoints over several seeds: the rebuilt vector on another replica steps on
// exactly like the original (observations, rewards, flags, autoresets).
TEST_P(RebuildTest, RebuiltVectorContinuesBitForBit) {
  const auto [mode, continuous] = GetParam();
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Replica first;
    const v1::MakeRequest make = MakeFor(mode, continuous, seed);
    v1::MakeResponse made;
    ASSERT_TRUE(first.Make(make, &made).ok());
    Journal journal(make);
    v1::ResetResponse reset;
    ASSERT_TRUE(first.Reset(made.vector_id(), &reset).ok());
    ASSERT_EQ(reset.episode_starts_size(), 4);
    journal.OnReset(reset);
    // Checkpoints every 7 steps; the original goes on with the same actions as the rebuilt
    // vector for 5 steps, journaled, and the next checkpoint rebuilds from there.
    for (int t = 0; t < 80; ++t) {
      v1::StepRequest step = RandomStep(made.vector_id(), make, t);
      v1::StepResponse reply;
      const Status status = first.Step(step, &reply);
      if (status.code() == StatusCode::kFailedPrecondition) break;  // DISABLED: finished
      ASSERT_TRUE(status.ok()) << status.ToString();
      journal.OnStep(step, reply);
      if (t % 7 != 6) continue;
      Replica second;
      v1::MakeResponse rebuilt;
      const Status s = second.Make(journal.Rebuild(), &rebuilt);
      ASSERT_TRUE(s.ok()) << "seed " << seed << " t " << t << ": " << s.ToString();
      for (int u = 0; u < 5; ++u) {
        const v1::StepRequest a_step = RandomStep(made.vector_id(), make, 1000 + t + u);
        v1::StepRequest b_step = a_step;
        b_step.set_vector_id(rebuilt.vector_id());
        v1::StepResponse a, b;
        const Status sa = first.Step(a_step, &a);
        const Status sb = second.Step(b_step, &b);
        ASSERT_EQ(sa.code(), sb.code()) << sa.ToString() << " / " << sb.ToString();
        if (!sa.ok()) break;
        ASSERT_TRUE(SameReply(a, b)) << "seed " << seed << " t " << t << " u " << u;
        journal.OnStep(a_step, a);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, RebuildTest,
                         ::testing::Combine(::testing::Values(v1::AUTORESET_MODE_NEXT_STEP,
                                                              v1::AUTORESET_MODE_SAME_STEP,
                                                              v1::AUTORESET_MODE_DISABLED),
                                            ::testing::Bool()));

// A vector made without journal carries no EpisodeStart entries.
TEST(RebuildTest, NoJournalNoEpisodeStarts) {
  Replica r;
  v1::MakeRequest make = MakeFor(v1::AUTORESET_MODE_SAME_STEP, false, 5);
  make.set_journal(false);
  v1::MakeResponse made;
  ASSERT_TRUE(r.Make(make, &made).ok());
  v1::ResetResponse reset;
  ASSERT_TRUE(r.Reset(made.vector_id(), &reset).ok());
  EXPECT_EQ(reset.episode_starts_size(), 0);
  for (int t = 0; t < 40; ++t) {
    v1::StepResponse reply;
    ASSERT_TRUE(r.Step(RandomStep(made.vector_id(), make, t), &reply).ok());
    EXPECT_EQ(reply.episode_starts_size(), 0);
  }
}

// The journal of a vector stepped a few times, for the refusal tests.
v1::MakeRequest JournaledRebuild(Replica* r, const v1::MakeRequest& make, int steps) {
  v1::MakeResponse made;
  EXPECT_TRUE(r->Make(make, &made).ok());
  Journal journal(make);
  v1::ResetResponse reset;
  EXPECT_TRUE(r->Reset(made.vector_id(), &reset).ok());
  journal.OnReset(reset);
  for (int t = 0; t < steps; ++t) {
    const v1::StepRequest step = RandomStep(made.vector_id(), make, t);
    v1::StepResponse reply;
    EXPECT_TRUE(r->Step(step, &reply).ok());
    journal.OnStep(step, reply);
  }
  return journal.Rebuild();
}

TEST(RebuildTest, EveryRefusalHasItsCodeAndLeavesNothing) {
  Replica source;
  const v1::MakeRequest make = MakeFor(v1::AUTORESET_MODE_NEXT_STEP, false, 9);
  const v1::MakeRequest good = JournaledRebuild(&source, make, 5);
  struct Case {
    const char* what;
    std::function<void(v1::MakeRequest*)> alter;
    StatusCode code;
  };
  const std::vector<Case> cases = {
      {"too few entries", [](v1::MakeRequest* m) { m->mutable_resume()->RemoveLast(); },
       StatusCode::kInvalidArgument},
      {"garbage bytes", [](v1::MakeRequest* m) { m->mutable_resume(1)->set_episode_start("xy"); },
       StatusCode::kInvalidArgument},
      {"other options", [](v1::MakeRequest* m) { m->mutable_options()->set_max_episode_steps(31); },
       StatusCode::kInvalidArgument},
      {"other mode",
       [](v1::MakeRequest* m) { m->set_autoreset_mode(v1::AUTORESET_MODE_SAME_STEP); },
       StatusCode::kInvalidArgument},
      {"too many actions",
       [](v1::MakeRequest* m) {
         for (int k = 0; k < 30; ++k) m->mutable_resume(2)->add_discrete_actions(0);
       },
       StatusCode::kInvalidArgument},
      {"bad action", [](v1::MakeRequest* m) { m->mutable_resume(0)->set_discrete_actions(0, 4); },
       StatusCode::kInvalidArgument},
      {"wrong action kind",
       [](v1::MakeRequest* m) { m->mutable_resume(0)->add_continuous_actions(0.5f); },
       StatusCode::kInvalidArgument},
      {"short observation",
       [](v1::MakeRequest* m) {
         m->mutable_resume(3)->mutable_expected_observation()->RemoveLast();
       },
       StatusCode::kInvalidArgument},
      {"diverged observation",
       [](v1::MakeRequest* m) {
         auto* obs = m->mutable_resume(3)->mutable_expected_observation();
         obs->Set(0, std::nextafter(obs->Get(0), 1.0f));
       },
       StatusCode::kFailedPrecondition},
      {"diverged actions",
       [](v1::MakeRequest* m) {
         auto* actions = m->mutable_resume(1)->mutable_discrete_actions();
         actions->Set(0, (actions->Get(0) + 1) % 4);
       },
       StatusCode::kFailedPrecondition},
  };
  Replica target;
  for (const Case& c : cases) {
    v1::MakeRequest request = good;
    c.alter(&request);
    v1::MakeResponse made;
    const Status status = target.Make(request, &made);
    EXPECT_EQ(status.code(), c.code) << c.what << ": " << status.ToString();
    if (c.code == StatusCode::kFailedPrecondition) {
      EXPECT_NE(status.message().find("another build or CPU; start new episodes"),
                std::string::npos)
          << status.message();
    }
    EXPECT_EQ(target.registry.envs_live(), 0) << c.what;
  }
  v1::MakeResponse made;
  ASSERT_TRUE(target.Make(good, &made).ok()) << "the unaltered journal must rebuild";
  EXPECT_EQ(target.registry.envs_live(), 4);
}

TEST(RebuildTest, RebuildsCountAgainstTheCallersQuota) {
  Replica source;
  const v1::MakeRequest make = MakeFor(v1::AUTORESET_MODE_NEXT_STEP, false, 3);
  const v1::MakeRequest rebuild = JournaledRebuild(&source, make, 3);
  Replica target;
  v1::MakeResponse made;
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(target.Make(rebuild, &made, "q").ok());
  EXPECT_EQ(target.Make(rebuild, &made, "q").code(), StatusCode::kResourceExhausted);
  EXPECT_TRUE(target.Make(rebuild, &made, "other").ok()) << "owned by the caller's identity";
  v1::StepResponse reply;
  v1::StepRequest step = RandomStep(made.vector_id(), make, 0);
  testing::RecordedCompletion done;
  target.runner.Step(Caller{.client_id = "q"}, step, &reply, &done);
  EXPECT_EQ(Await(&done).code(), StatusCode::kNotFound) << "another client's rebuilt vector";
}

TEST(RebuildTest, DrainingRefusesMakeWithUnavailable) {
  Replica r;
  r.runner.StartDraining();
  v1::MakeResponse made;
  const Status status = r.Make(MakeFor(v1::AUTORESET_MODE_NEXT_STEP, false, 1), &made);
  EXPECT_EQ(status.code(), StatusCode::kUnavailable);
  EXPECT_NE(status.message().find("draining"), std::string::npos);
  EXPECT_EQ(r.registry.envs_live(), 0);
}

}  // namespace
}  // namespace lander::server
