// Copyright 2026 The Lunar Lander Service Authors.
//
// The single env: options, invalid input, determinism, termination and the time limit.

#include "server/sim/lunar_lander.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "server/sim/heuristic.h"
#include "server/sim/numpy_random.h"

namespace lander {
namespace {

struct Trace {
  std::vector<Observation> observations;
  std::vector<double> rewards;
  std::vector<uint8_t> terminated, truncated;
  bool operator==(const Trace&) const = default;
};

// Steps random discrete actions (from their own generator) until the episode ends.
Trace RandomEpisode(LunarLander& env, uint64_t action_seed, int max_steps = 2000) {
  NumpyGenerator actions(action_seed);
  Trace t;
  StepResult r;
  for (int i = 0; i < max_steps; ++i) {
    EXPECT_TRUE(env.StepDiscrete(static_cast<int>(actions.Integers(0, 4)), &r).ok());
    t.observations.push_back(r.observation);
    t.rewards.push_back(r.reward);
    t.terminated.push_back(r.terminated);
    t.truncated.push_back(r.truncated);
    if (r.terminated || r.truncated) break;
  }
  return t;
}

Trace HeuristicEpisode(LunarLander& env, Observation obs, double hover_offset = 0.0) {
  Trace t;
  StepResult r;
  for (;;) {
    Observation seen = obs;
    seen[1] -= static_cast<float>(hover_offset);
    if (env.options().continuous) {
      const auto a = HeuristicContinuousAction(seen);
      EXPECT_TRUE(env.StepContinuous(a[0], a[1], &r).ok());
    } else {
      EXPECT_TRUE(env.StepDiscrete(HeuristicDiscreteAction(seen), &r).ok());
    }
    obs = r.observation;
    t.observations.push_back(r.observation);
    t.rewards.push_back(r.reward);
    t.terminated.push_back(r.terminated);
    t.truncated.push_back(r.truncated);
    if (r.terminated || r.truncated) return t;
  }
}

TEST(EnvOptionsTest, AcceptsGymnasiumDefaults) { EXPECT_TRUE(ValidateOptions(EnvOptions{}).ok()); }

TEST(EnvOptionsTest, GravityMustLieStrictlyInsideMinus12AndZero) {
  for (double g : {-12.0, 0.0, 1.0, -20.0, std::numeric_limits<double>::quiet_NaN()}) {
    EnvOptions o;
    o.gravity = g;
    const Status s = ValidateOptions(o);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << g;
    EXPECT_NE(s.message().find("gravity"), std::string::npos) << s.message();
  }
  for (double g : {-11.99, -0.01, -5.0}) {
    EnvOptions o;
    o.gravity = g;
    EXPECT_TRUE(ValidateOptions(o).ok()) << g;
  }
}

TEST(EnvOptionsTest, PowersMustBeFiniteAndLimitPositive) {
  EnvOptions o;
  o.wind_power = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ValidateOptions(o).code(), StatusCode::kInvalidArgument);
  o = EnvOptions{};
  o.turbulence_power = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ValidateOptions(o).code(), StatusCode::kInvalidArgument);
  o = EnvOptions{};
  o.max_episode_steps = 0;
  EXPECT_EQ(ValidateOptions(o).code(), StatusCode::kInvalidArgument);
  // Gymnasium only warns outside the advised ranges; so do we (we accept them).
  o = EnvOptions{};
  o.wind_power = 40.0;
  o.turbulence_power = -1.0;
  EXPECT_TRUE(ValidateOptions(o).ok());
  // ... but not forces that overflow the physics (fuzz_vector_env: turbulence -6.9e307 gave
  // infinite observations).
  o.turbulence_power = -6.9e307;
  EXPECT_EQ(ValidateOptions(o).code(), StatusCode::kInvalidArgument);
  o.turbulence_power = 1.5;
  o.wind_power = 1001.0;
  EXPECT_EQ(ValidateOptions(o).code(), StatusCode::kInvalidArgument);
  o.wind_power = -1000.0;
  EXPECT_TRUE(ValidateOptions(o).ok());
  std::unique_ptr<LunarLander> env;
  o.gravity = 3.0;
  EXPECT_EQ(LunarLander::Create(o, &env).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(env, nullptr);
}

TEST(LunarLanderTest, StepBeforeResetIsAPreconditionFailure) {
  LunarLander env(EnvOptions{});
  StepResult r;
  EXPECT_EQ(env.StepDiscrete(0, &r).code(), StatusCode::kFailedPrecondition);
}

TEST(LunarLanderTest, RejectsInvalidActions) {
  LunarLander discrete(EnvOptions{});
  discrete.Reset(1);
  StepResult r;
  for (int a : {-1, 4, 100}) {
    const Status s = discrete.StepDiscrete(a, &r);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << a;
    EXPECT_NE(s.message().find("0..3"), std::string::npos) << s.message();
  }
  EXPECT_EQ(discrete.StepContinuous(0, 0, &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(discrete.elapsed_steps(), 0) << "a rejected action must not step the env";

  EnvOptions o;
  o.continuous = true;
  LunarLander continuous(o);
  continuous.Reset(1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(continuous.StepContinuous(nan, 0, &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(continuous.StepContinuous(0, -inf, &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(continuous.StepDiscrete(2, &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(continuous.elapsed_steps(), 0);
}

TEST(LunarLanderTest, FiniteContinuousActionsAreClipped) {
  EnvOptions o;
  o.continuous = true;
  LunarLander a(o), b(o);
  a.Reset(3);
  b.Reset(3);
  StepResult ra, rb;
  const double big[][2] = {{5.0, -7.0}, {1e30, 0.75}, {-3.0, 2.0}};
  const double clipped[][2] = {{1.0, -1.0}, {1.0, 0.75}, {-1.0, 1.0}};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(a.StepContinuous(big[i][0], big[i][1], &ra).ok());
    ASSERT_TRUE(b.StepContinuous(clipped[i][0], clipped[i][1], &rb).ok());
    EXPECT_EQ(ra.observation, rb.observation);
    EXPECT_EQ(ra.reward, rb.reward);
  }
}

TEST(LunarLanderTest, ContinuousEngineThresholdsFollowGymnasium) {
  // Main fires only for main > 0 and side only for |lateral| > 0.5; the fuel cost shows it.
  EnvOptions o;
  o.continuous = true;
  LunarLander off(o), on(o);
  off.Reset(9);
  on.Reset(9);
  StepResult r_off, r_on;
  ASSERT_TRUE(off.StepContinuous(0.0, 0.5, &r_off).ok());  // both engines exactly at the edge
  ASSERT_TRUE(on.StepContinuous(0.0, 0.0, &r_on).ok());
  EXPECT_EQ(r_off.observation, r_on.observation) << "main = 0 and |lateral| = 0.5 are both off";
}

TEST(LunarLanderTest, ObservationsAreWithinDeclaredBoundsAtReset) {
  LunarLander env(EnvOptions{});
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const Observation o = env.Reset(seed);
    EXPECT_NEAR(o[1], 1.41, 0.02) << "the lander starts at the top of the screen";
    EXPECT_LE(std::fabs(o[2]), 0.83f);
    EXPECT_EQ(o[6], 0.0f);
    EXPECT_EQ(o[7], 0.0f);
    for (int k = 0; k < kObservationSize; ++k) {
      EXPECT_GE(o[k], kObservationLow[k]);
      EXPECT_LE(o[k], kObservationHigh[k]);
    }
  }
}

TEST(LunarLanderTest, SameSeedGivesIdenticalEpisodesWhateverCameBefore) {
  LunarLander a(EnvOptions{}), b(EnvOptions{});
  a.Reset(11);
  RandomEpisode(a, 5);  // history that a fresh world per reset must wipe out
  RandomEpisode(a, 6);
  const Observation oa = a.Reset(21);
  const Observation ob = b.Reset(21);
  EXPECT_EQ(oa, ob);
  EXPECT_EQ(RandomEpisode(a, 77), RandomEpisode(b, 77));
}

TEST(LunarLanderTest, UnseededResetContinuesTheStream) {
  LunarLander a(EnvOptions{}), b(EnvOptions{});
  a.Reset(5);
  b.Reset(5);
  EXPECT_EQ(RandomEpisode(a, 1), RandomEpisode(b, 1));
  const Observation next_a = a.Reset();
  const Observation next_b = b.Reset();
  EXPECT_EQ(next_a, next_b) << "the stream after the same history must be the same";
  LunarLander c(EnvOptions{});
  EXPECT_NE(next_a, c.Reset(5)) << "an unseeded reset must not restart the seed";
}

TEST(LunarLanderTest, NoSeedEverDrawsFreshEntropy) {
  LunarLander a(EnvOptions{}), b(EnvOptions{});
  EXPECT_NE(a.Reset(), b.Reset());
}

TEST(LunarLanderTest, DifferentSeedsGiveDifferentTerrain) {
  LunarLander a(EnvOptions{}), b(EnvOptions{});
  a.Reset(1);
  b.Reset(2);
  EXPECT_NE(a.terrain_y(), b.terrain_y());
  // The pad is flat at 0.99 * helipad_y (Gymnasium's 0.33 smoothing factor).
  for (int i = 4; i <= 6; ++i) EXPECT_NEAR(a.terrain_y()[i], 3.3, 1e-12);
}

TEST(LunarLanderTest, CrashEndsWithMinus100AndStaysTerminated) {
  LunarLander env(EnvOptions{});
  env.Reset(0);
  StepResult r;
  int steps = 0;
  do {
    ASSERT_TRUE(env.StepDiscrete(0, &r).ok());  // free fall onto the moon
    ++steps;
  } while (!r.terminated && steps < 1000);
  ASSERT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
  EXPECT_EQ(env.last_outcome(), EpisodeOutcome::kCrashed);
  // Gymnasium lets a terminated env be stepped: game_over is sticky.
  ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
}

TEST(LunarLanderTest, HeuristicLandingEndsAsleepWithPlus100AndZeroVelocity) {
  LunarLander env(EnvOptions{});
  const Trace t = HeuristicEpisode(env, env.Reset(1));
  ASSERT_TRUE(t.terminated.back());
  EXPECT_EQ(t.rewards.back(), 100.0);
  EXPECT_EQ(env.last_outcome(), EpisodeOutcome::kLanded);
  const Observation& last = t.observations.back();
  EXPECT_EQ(last[2], 0.0f);
  EXPECT_EQ(last[3], 0.0f);
  EXPECT_EQ(last[5], 0.0f);
  double total = 0;
  for (double r : t.rewards) total += r;
  EXPECT_GT(total, 100.0) << "Gymnasium's own test: the heuristic with seed 1 scores > 100";
}

TEST(LunarLanderTest, FlyingOffScreenIsOutOfBounds) {
  LunarLander env(EnvOptions{});
  env.Reset(4);
  StepResult r;
  int steps = 0;
  do {  // fire the left-pushing engine until |x| >= 1 or a crash
    ASSERT_TRUE(env.StepDiscrete(steps % 3 == 0 ? 2 : 1, &r).ok());
    ++steps;
  } while (!r.terminated && steps < 1000);
  ASSERT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
  if (env.last_outcome() == EpisodeOutcome::kOutOfBounds) {
    EXPECT_GE(std::fabs(r.observation[0]), 1.0f);
  } else {
    EXPECT_EQ(env.last_outcome(), EpisodeOutcome::kCrashed);
  }
}

TEST(LunarLanderTest, TruncatesAtExactlyTheTimeLimit) {
  // Hovering (the heuristic told it is 0.6 lower than it is) runs into the 1000-step limit.
  int truncated_episodes = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    LunarLander env(EnvOptions{});
    const Trace t = HeuristicEpisode(env, env.Reset(seed), /*hover_offset=*/0.6);
    if (!t.truncated.back()) continue;
    ++truncated_episodes;
    EXPECT_EQ(t.truncated.size(), 1000u);
    for (size_t i = 0; i + 1 < t.truncated.size(); ++i) ASSERT_FALSE(t.truncated[i]) << i;
    EXPECT_EQ(env.last_outcome(), EpisodeOutcome::kTruncated);
  }
  EXPECT_GE(truncated_episodes, 1);

  EnvOptions short_limit;
  short_limit.max_episode_steps = 5;
  LunarLander env(short_limit);
  env.Reset(0);
  StepResult r;
  for (int i = 1; i <= 5; ++i) {
    ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
    EXPECT_EQ(r.truncated, i == 5) << i;
  }
}

TEST(LunarLanderTest, WindOffsetsAdvanceOncePerStepInFlight) {
  EnvOptions o;
  o.enable_wind = true;
  LunarLander env(o);
  env.Reset(0);
  const int64_t w = env.wind_idx(), t = env.torque_idx();
  StepResult r;
  ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
  EXPECT_EQ(env.wind_idx(), w + 1);
  EXPECT_EQ(env.torque_idx(), t + 1);

  LunarLander calm(EnvOptions{});
  EXPECT_NE(env.Reset(0), calm.Reset(0)) << "wind moves the lander even in the reset step";
}

TEST(LunarLanderTest, WindDrawsShiftTheDispersionStream) {
  // v3 draws the two wind offsets from the env RNG after the push: same terrain, same push,
  // but every later draw moves by one 64-bit output.
  EnvOptions windy;
  windy.enable_wind = true;
  windy.wind_power = 0.0;
  windy.turbulence_power = 0.0;
  LunarLander a(windy), b(EnvOptions{});
  EXPECT_EQ(a.Reset(8), b.Reset(8)) << "zero wind: the no-op reset step is the same";
  EXPECT_EQ(a.terrain_y(), b.terrain_y());
  StepResult ra, rb;
  ASSERT_TRUE(a.StepDiscrete(2, &ra).ok());
  ASSERT_TRUE(b.StepDiscrete(2, &rb).ok());
  EXPECT_NE(ra.observation, rb.observation) << "the main engine's dispersion must differ";
}

TEST(LunarLanderTest, GravityOptionChangesTheFall) {
  EnvOptions low;
  low.gravity = -5.0;
  LunarLander a(low), b(EnvOptions{});
  a.Reset(2);
  b.Reset(2);
  StepResult ra, rb;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(a.StepDiscrete(0, &ra).ok());
    ASSERT_TRUE(b.StepDiscrete(0, &rb).ok());
  }
  EXPECT_GT(ra.observation[3], rb.observation[3]) << "weaker gravity falls more slowly";
}

}  // namespace
}  // namespace lander
