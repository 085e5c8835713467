// Copyright 2026 The Lunar Lander Service Authors.
//
// Engine particles (spec §4.4-4.6, §9): created only when rendering, one per engine firing,
// aged by frames, removed from the front; and rendering never changes a trajectory.

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "server/render/frame_renderer.h"
#include "server/sim/heuristic.h"
#include "server/sim/lunar_lander.h"

namespace lander {
namespace {

enum class Policy { kHeuristic, kRandom };

// Runs the same seed and actions on an env without rendering and one with it (drawing a frame
// every second step, which ages and removes particles) and requires identical bits.
void ExpectSameTrajectories(bool continuous, Policy policy, uint64_t seed) {
  EnvOptions plain_options;
  plain_options.continuous = continuous;
  EnvOptions render_options = plain_options;
  render_options.render = true;
  LunarLander plain(plain_options);
  LunarLander rendered(render_options);
  render::FrameRenderer renderer;
  render::RgbFrame frame;
  std::mt19937 actions_rng(static_cast<uint32_t>(seed));
  size_t max_particles = 0;

  for (int episode = 0; episode < 2; ++episode) {
    // The second episode resets without a seed: the RNG stream carries on in both envs.
    const std::optional<uint64_t> reset_seed =
        episode == 0 ? std::optional<uint64_t>(seed) : std::nullopt;
    Observation a = plain.Reset(reset_seed);
    const Observation b = rendered.Reset(reset_seed);
    ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof a), 0) << "seed " << seed;
    for (int t = 0; t < 1000; ++t) {
      StepResult ra, rb;
      if (continuous) {
        std::array<double, 2> act = HeuristicContinuousAction(a);
        if (policy == Policy::kRandom) {
          std::uniform_real_distribution<double> u(-1.0, 1.0);
          act = {u(actions_rng), u(actions_rng)};
        }
        ASSERT_TRUE(plain.StepContinuous(act[0], act[1], &ra).ok());
        ASSERT_TRUE(rendered.StepContinuous(act[0], act[1], &rb).ok());
      } else {
        int act = HeuristicDiscreteAction(a);
        if (policy == Policy::kRandom) act = std::uniform_int_distribution<int>(0, 3)(actions_rng);
        ASSERT_TRUE(plain.StepDiscrete(act, &ra).ok());
        ASSERT_TRUE(rendered.StepDiscrete(act, &rb).ok());
      }
      if (t % 2 == 0) {
        ASSERT_TRUE(renderer.Render(&rendered, &frame).ok());
      }
      max_particles = std::max(max_particles, rendered.particles().size());
      ASSERT_EQ(std::memcmp(ra.observation.data(), rb.observation.data(), sizeof ra.observation), 0)
          << "seed " << seed << " episode " << episode << " step " << t;
      ASSERT_EQ(std::memcmp(&ra.reward, &rb.reward, sizeof ra.reward), 0)
          << "seed " << seed << " step " << t << ": " << ra.reward << " vs " << rb.reward;
      ASSERT_EQ(ra.terminated, rb.terminated) << "seed " << seed << " step " << t;
      ASSERT_EQ(ra.truncated, rb.truncated) << "seed " << seed << " step " << t;
      ASSERT_EQ(plain.last_outcome(), rendered.last_outcome());
      ASSERT_TRUE(plain.particles().empty());
      a = ra.observation;
      if (ra.terminated || ra.truncated) break;
    }
  }
  EXPECT_GT(max_particles, 0u) << "the rendered env never fired an engine";
}

// Gymnasium puts particles in the lander's world; on Box2D 2.4.1 that changed the bits of 10 in
// 400 heuristic episodes (seeds 0-199, both variants) through the broad phase's pair order, which
// is why they have a world of their own here. These seeds include some of those ten.
TEST(RenderInvarianceTest, DiscreteHeuristic) {
  for (uint64_t seed : {0, 1, 2, 14, 38, 39, 66, 72, 85}) {
    ExpectSameTrajectories(false, Policy::kHeuristic, seed);
  }
}

TEST(RenderInvarianceTest, ContinuousHeuristic) {
  for (uint64_t seed : {0, 1, 17, 112}) ExpectSameTrajectories(true, Policy::kHeuristic, seed);
}

TEST(RenderInvarianceTest, RandomActions) {
  for (uint64_t seed : {3, 4, 5}) {
    ExpectSameTrajectories(false, Policy::kRandom, seed);
    ExpectSameTrajectories(true, Policy::kRandom, seed);
  }
}

LunarLander MakeRendered(bool continuous) {
  EnvOptions options;
  options.continuous = continuous;
  options.render = true;
  return LunarLander(options);
}

TEST(ParticlesTest, NoneWithoutRendering) {
  EnvOptions options;
  LunarLander env(options);
  env.Reset(7);
  StepResult r;
  for (int action : {2, 1, 3, 2}) ASSERT_TRUE(env.StepDiscrete(action, &r).ok());
  EXPECT_TRUE(env.particles().empty());
}

TEST(ParticlesTest, OnePerEngineFiringWithTheEnginePowerAsTtl) {
  LunarLander env = MakeRendered(false);
  env.Reset(7);
  EXPECT_TRUE(env.particles().empty()) << "the internal reset step is a no-op";
  StepResult r;
  ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
  EXPECT_EQ(env.particles().size(), 0u);
  for (int action : {2, 1, 3}) ASSERT_TRUE(env.StepDiscrete(action, &r).ok());
  ASSERT_EQ(env.particles().size(), 3u);
  for (const auto& p : env.particles()) EXPECT_EQ(p.ttl, 1.0);

  // Continuous: main first, then side, each with its own power (m: (0.5 + 1) / 2, s: 0.8).
  LunarLander cont = MakeRendered(true);
  cont.Reset(7);
  ASSERT_TRUE(cont.StepContinuous(0.5, -0.8, &r).ok());
  ASSERT_EQ(cont.particles().size(), 2u);
  EXPECT_EQ(cont.particles()[0].ttl, 0.75);
  EXPECT_EQ(cont.particles()[1].ttl, 0.8);
  EXPECT_GT(cont.particles()[0].body->GetMass(), cont.particles()[1].body->GetMass())
      << "main-engine particles are denser (3.5 against 0.7)";
  ASSERT_TRUE(cont.StepContinuous(0.0, 0.5, &r).ok());  // both engines off (strict thresholds)
  EXPECT_EQ(cont.particles().size(), 2u);
}

TEST(ParticlesTest, MainEngineParticleIsThrownDownAndFalls) {
  LunarLander env = MakeRendered(false);
  env.Reset(3);
  StepResult r;
  ASSERT_TRUE(env.StepDiscrete(2, &r).ok());
  ASSERT_EQ(env.particles().size(), 1u);
  const b2Body* particle = env.particles().front().body;
  // The particle got the opposite of the lander's impulse, below the lander.
  EXPECT_LT(particle->GetLinearVelocity().y, env.lander_body()->GetLinearVelocity().y - 10);
  const float y0 = particle->GetPosition().y;
  ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
  EXPECT_LT(particle->GetPosition().y, y0);
}

TEST(ParticlesTest, AgeByFramesAndLeaveFromTheFront) {
  LunarLander env = MakeRendered(true);
  env.Reset(11);
  StepResult r;
  ASSERT_TRUE(env.StepContinuous(1.0, 0.0, &r).ok());  // ttl 1.0
  ASSERT_TRUE(env.StepContinuous(0.1, 0.0, &r).ok());  // ttl 0.55
  ASSERT_EQ(env.particles().size(), 2u);
  for (int i = 0; i < 4; ++i) env.AgeParticles();
  // 1.0 - 0.6 = 0.4 and 0.55 - 0.6 < 0: the expired one stays behind a live one, as in
  // Gymnasium, which only looks at the front.
  ASSERT_EQ(env.particles().size(), 2u);
  EXPECT_NEAR(env.particles()[0].ttl, 0.4, 1e-12);
  EXPECT_NEAR(env.particles()[1].ttl, -0.05, 1e-12);
  for (int i = 0; i < 3; ++i) env.AgeParticles();
  EXPECT_TRUE(env.particles().empty());

  // Steps do not age them, frames do: six frames keep a fresh particle, the seventh expires it.
  ASSERT_TRUE(env.StepContinuous(1.0, 0.0, &r).ok());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(env.StepContinuous(-1.0, 0.0, &r).ok());
  ASSERT_EQ(env.particles().size(), 1u);
  EXPECT_EQ(env.particles()[0].ttl, 1.0);
  for (int i = 0; i < 6; ++i) env.AgeParticles();
  ASSERT_EQ(env.particles().size(), 1u);
  env.AgeParticles();
  EXPECT_TRUE(env.particles().empty());
}

TEST(ParticlesTest, ResetClearsThem) {
  LunarLander env = MakeRendered(false);
  env.Reset(5);
  StepResult r;
  ASSERT_TRUE(env.StepDiscrete(2, &r).ok());
  ASSERT_FALSE(env.particles().empty());
  env.Reset(5);
  EXPECT_TRUE(env.particles().empty());
}

}  // namespace
}  // namespace lander
