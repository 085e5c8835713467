// Copyright 2026 The Lunar Lander Service Authors.
//
// LocalVectorEnv / EnvBatch: seeding, Gymnasium 1.x autoreset modes, validation, and
// determinism when envs are stepped in parallel.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

#include "server/sim/local_vector_env.h"
#include "server/sim/lunar_lander.h"
#include "server/sim/numpy_random.h"

namespace lander {
namespace {

std::unique_ptr<LocalVectorEnv> Make(int n, AutoresetMode mode, WorkerPool* pool = nullptr,
                                     bool continuous = false) {
  VectorEnvSpec spec;
  spec.num_envs = n;
  spec.autoreset = mode;
  spec.options.continuous = continuous;
  std::unique_ptr<LocalVectorEnv> env;
  EXPECT_TRUE(LocalVectorEnv::Create(spec, pool, &env).ok());
  return env;
}

// A discrete NEXT_STEP vector of n envs whose spec carries `seed` (no reset yet).
std::unique_ptr<LocalVectorEnv> MakeSeeded(int n, uint64_t seed) {
  VectorEnvSpec spec;
  spec.num_envs = n;
  spec.seed = seed;
  std::unique_ptr<LocalVectorEnv> env;
  EXPECT_TRUE(LocalVectorEnv::Create(spec, nullptr, &env).ok());
  return env;
}

Observation Row(const std::vector<float>& obs, int i) {
  Observation o;
  for (int k = 0; k < kObservationSize; ++k) o[k] = obs[i * kObservationSize + k];
  return o;
}

TEST(VectorEnvTest, EnvIGetsSeedPlusI) {
  auto vec = Make(4, AutoresetMode::kNextStep);
  VectorStep out;
  ResetArgs args;
  args.seed = 100;
  ASSERT_TRUE(vec->Reset(args, &out).ok());
  for (int i = 0; i < 4; ++i) {
    LunarLander single(EnvOptions{});
    EXPECT_EQ(Row(out.observations, i), single.Reset(100 + i)) << i;
  }
  args.seed.reset();
  args.seeds = {7, 3, 9, 1};
  ASSERT_TRUE(vec->Reset(args, &out).ok());
  LunarLander single(EnvOptions{});
  EXPECT_EQ(Row(out.observations, 2), single.Reset(9));
}

TEST(VectorEnvTest, SpecSeedSeedsTheFirstUnseededReset) {
  auto vec = MakeSeeded(2, 40);
  ASSERT_TRUE(vec);
  VectorStep out;
  ASSERT_TRUE(vec->Reset({}, &out).ok());
  LunarLander single(EnvOptions{});
  EXPECT_EQ(Row(out.observations, 1), single.Reset(41));
}

// Found by fuzz_vector_env: a first reset whose mask left env 1 out used up the spec's seed,
// so env 1's own first reset drew OS entropy and two identical vectors diverged.
TEST(VectorEnvTest, SpecSeedSeedsEachEnvsFirstResetEvenAfterAMaskedOne) {
  auto vec = MakeSeeded(2, 40);
  ASSERT_TRUE(vec);
  VectorStep out;
  ResetArgs only_env_0;
  only_env_0.mask = {1, 0};
  ASSERT_TRUE(vec->Reset(only_env_0, &out).ok());
  ASSERT_TRUE(vec->Reset({}, &out).ok());  // env 1's first reset, env 0's second
  LunarLander single(EnvOptions{});
  EXPECT_EQ(Row(out.observations, 1), single.Reset(41));
}

TEST(VectorEnvTest, NextStepModeResetsOnTheFollowingStep) {
  auto vec = Make(2, AutoresetMode::kNextStep);
  LunarLander single(EnvOptions{});
  VectorStep out;
  ResetArgs args;
  args.seed = 0;
  ASSERT_TRUE(vec->Reset(args, &out).ok());
  single.Reset(0);
  const std::vector<int32_t> noop = {0, 0};
  StepResult r;
  int steps = 0;
  do {
    ASSERT_TRUE(vec->StepDiscrete(noop, &out).ok());
    ASSERT_TRUE(single.StepDiscrete(0, &r).ok());
    ASSERT_EQ(Row(out.observations, 0), r.observation);
    ASSERT_EQ(out.rewards[0], r.reward);
    ++steps;
  } while (!out.terminated[0] && steps < 1000);
  ASSERT_TRUE(out.terminated[0]);
  EXPECT_EQ(out.has_final[0], 0);

  // The next step resets env 0 (its action ignored): reward 0, flags clear, new first obs
  // from the continuing stream.
  const std::vector<int32_t> main_engine = {2, 0};
  ASSERT_TRUE(vec->StepDiscrete(main_engine, &out).ok());
  const Observation reset_obs = single.Reset();
  EXPECT_EQ(Row(out.observations, 0), reset_obs);
  EXPECT_EQ(out.rewards[0], 0.0);
  EXPECT_EQ(out.terminated[0], 0);
  EXPECT_EQ(out.truncated[0], 0);
}

TEST(VectorEnvTest, SameStepModeReturnsFinalAndNewObservationTogether) {
  auto vec = Make(1, AutoresetMode::kSameStep);
  LunarLander single(EnvOptions{});
  VectorStep out;
  ResetArgs args;
  args.seed = 0;
  ASSERT_TRUE(vec->Reset(args, &out).ok());
  single.Reset(0);
  StepResult r;
  int steps = 0;
  do {
    ASSERT_TRUE(vec->StepDiscrete(std::vector<int32_t>{0}, &out).ok());
    ASSERT_TRUE(single.StepDiscrete(0, &r).ok());
    ++steps;
  } while (!r.terminated && steps < 1000);
  ASSERT_TRUE(out.terminated[0]);
  EXPECT_EQ(out.rewards[0], -100.0);
  ASSERT_EQ(out.has_final[0], 1);
  EXPECT_EQ(Row(out.final_observations, 0), r.observation);
  EXPECT_EQ(Row(out.observations, 0), single.Reset()) << "the new episode's first observation";
  // The next step is an ordinary step of the new episode.
  ASSERT_TRUE(vec->StepDiscrete(std::vector<int32_t>{1}, &out).ok());
  ASSERT_TRUE(single.StepDiscrete(1, &r).ok());
  EXPECT_EQ(Row(out.observations, 0), r.observation);
  EXPECT_EQ(out.has_final[0], 0);
}

TEST(VectorEnvTest, DisabledModeRefusesToStepAFinishedEnvUntilMaskedReset) {
  auto vec = Make(2, AutoresetMode::kDisabled);
  VectorStep out;
  ResetArgs args;
  args.seed = 0;
  ASSERT_TRUE(vec->Reset(args, &out).ok());
  int steps = 0;
  do {
    ASSERT_TRUE(vec->StepDiscrete(std::vector<int32_t>{0, 2}, &out).ok());
    ++steps;
  } while (!out.terminated[0] && steps < 1000);
  ASSERT_TRUE(out.terminated[0]);
  const std::vector<float> before = out.observations;
  const Status s = vec->StepDiscrete(std::vector<int32_t>{0, 2}, &out);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("env 0"), std::string::npos) << s.message();

  ResetArgs masked;
  masked.mask = {1, 0};
  ASSERT_TRUE(vec->Reset(masked, &out).ok());
  EXPECT_NE(Row(out.observations, 0), Row(before, 0)) << "env 0 restarted";
  EXPECT_EQ(Row(out.observations, 1), Row(before, 1)) << "env 1 untouched by the masked reset";
  EXPECT_TRUE(vec->StepDiscrete(std::vector<int32_t>{0, 2}, &out).ok());
}

TEST(VectorEnvTest, RejectsMalformedRequestsWithoutSteppingAnything) {
  auto vec = Make(3, AutoresetMode::kNextStep);
  VectorStep out;
  EXPECT_EQ(vec->StepDiscrete(std::vector<int32_t>{0, 0, 0}, &out).code(),
            StatusCode::kFailedPrecondition);
  ResetArgs args;
  args.seed = 1;
  ASSERT_TRUE(vec->Reset(args, &out).ok());
  const std::vector<float> obs = out.observations;

  EXPECT_EQ(vec->StepDiscrete(std::vector<int32_t>{0, 0}, &out).code(),
            StatusCode::kInvalidArgument);
  const Status bad_value = vec->StepDiscrete(std::vector<int32_t>{0, 4, 0}, &out);
  EXPECT_EQ(bad_value.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad_value.message().find("env 1"), std::string::npos) << bad_value.message();
  EXPECT_EQ(vec->StepContinuous(std::vector<float>(6, 0.0f), &out).code(),
            StatusCode::kInvalidArgument);

  ResetArgs both;
  both.seed = 1;
  both.seeds = {1, 2, 3};
  EXPECT_EQ(vec->Reset(both, &out).code(), StatusCode::kInvalidArgument);
  ResetArgs short_seeds;
  short_seeds.seeds = {1, 2};
  EXPECT_EQ(vec->Reset(short_seeds, &out).code(), StatusCode::kInvalidArgument);
  ResetArgs short_mask;
  short_mask.mask = {1};
  EXPECT_EQ(vec->Reset(short_mask, &out).code(), StatusCode::kInvalidArgument);

  // None of the rejected requests moved an env: stepping now continues from `obs`.
  auto twin = Make(3, AutoresetMode::kNextStep);
  VectorStep twin_out;
  ASSERT_TRUE(twin->Reset(args, &twin_out).ok());
  ASSERT_EQ(twin_out.observations, obs);
  ASSERT_TRUE(vec->StepDiscrete(std::vector<int32_t>{1, 2, 3}, &out).ok());
  ASSERT_TRUE(twin->StepDiscrete(std::vector<int32_t>{1, 2, 3}, &twin_out).ok());
  EXPECT_EQ(out.observations, twin_out.observations);

  auto cont = Make(2, AutoresetMode::kNextStep, nullptr, /*continuous=*/true);
  ASSERT_TRUE(cont->Reset(args, &out).ok());
  EXPECT_EQ(cont->StepContinuous(std::vector<float>(3, 0.0f), &out).code(),
            StatusCode::kInvalidArgument);
  std::vector<float> nan_action(4, 0.0f);
  nan_action[3] = std::numeric_limits<float>::quiet_NaN();
  const Status nan_status = cont->StepContinuous(nan_action, &out);
  EXPECT_EQ(nan_status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(nan_status.message().find("env 1"), std::string::npos) << nan_status.message();
  EXPECT_EQ(cont->StepDiscrete(std::vector<int32_t>{0, 0}, &out).code(),
            StatusCode::kInvalidArgument);

  VectorEnvSpec empty;
  empty.num_envs = 0;
  std::unique_ptr<LocalVectorEnv> none;
  EXPECT_EQ(LocalVectorEnv::Create(empty, nullptr, &none).code(), StatusCode::kInvalidArgument);
}

TEST(VectorEnvTest, ParallelStepsAreBitIdenticalToSerialOnes) {
  WorkerPool pool(4);
  auto parallel = Make(19, AutoresetMode::kSameStep, &pool);
  auto serial = Make(19, AutoresetMode::kSameStep);
  VectorStep a, b;
  ResetArgs args;
  args.seed = 2024;
  ASSERT_TRUE(parallel->Reset(args, &a).ok());
  ASSERT_TRUE(serial->Reset(args, &b).ok());
  NumpyGenerator rng(1);
  std::vector<int32_t> actions(19);
  int finished = 0;
  for (int t = 0; t < 600; ++t) {
    for (int32_t& x : actions) x = static_cast<int32_t>(rng.Integers(0, 4));
    ASSERT_TRUE(parallel->StepDiscrete(actions, &a).ok());
    ASSERT_TRUE(serial->StepDiscrete(actions, &b).ok());
    ASSERT_EQ(a.observations, b.observations) << "step " << t;
    ASSERT_EQ(a.rewards, b.rewards);
    ASSERT_EQ(a.terminated, b.terminated);
    ASSERT_EQ(a.truncated, b.truncated);
    ASSERT_EQ(a.has_final, b.has_final);
    for (uint8_t f : a.has_final) finished += f;
  }
  EXPECT_GT(finished, 19) << "the run must cross autoresets";
}

TEST(VectorEnvTest, ManyVectorsInManyThreadsStayDeterministic) {
  // Eight threads, each with its own vector, all stepping at once; each must reproduce the
  // trace of the same vector run alone.
  auto trace = [](uint64_t seed) {
    auto vec = Make(3, AutoresetMode::kNextStep);
    VectorStep out;
    ResetArgs args;
    args.seed = seed;
    EXPECT_TRUE(vec->Reset(args, &out).ok());
    std::vector<float> all;
    NumpyGenerator rng(seed);
    std::vector<int32_t> actions(3);
    for (int t = 0; t < 300; ++t) {
      for (int32_t& x : actions) x = static_cast<int32_t>(rng.Integers(0, 4));
      EXPECT_TRUE(vec->StepDiscrete(actions, &out).ok());
      all.insert(all.end(), out.observations.begin(), out.observations.end());
    }
    return all;
  };
  std::vector<std::vector<float>> alone(8), together(8);
  for (int i = 0; i < 8; ++i) alone[i] = trace(i);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) threads.emplace_back([&, i] { together[i] = trace(i); });
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < 8; ++i) EXPECT_EQ(alone[i], together[i]) << i;
}

}  // namespace
}  // namespace lander
