// Copyright 2026 The Lunar Lander Service Authors.
//
// GAE, discounted returns, normalisation and explained variance against hand-computed values.

#include "trainer/rollout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace lander::trainer {
namespace {

TEST(GaeTest, MatchesHandComputedValuesAndCutsAtEpisodeEnds) {
  // One env, gamma 0.9, lambda 0.5; the episode ends at t = 1.
  const std::vector<float> rewards = {1, 2, 3}, values = {0.5, 1.0, 1.5}, last = {2};
  const std::vector<uint8_t> end = {0, 1, 0};
  std::vector<float> adv(3), ret(3);
  ComputeGae(3, 1, 0.9, 0.5, rewards, values, end, last, adv, ret);
  // t2: 3 + 0.9 * 2 - 1.5 = 3.3. t1: 2 - 1 = 1 (no bootstrap past the end).
  // t0: delta = 1 + 0.9 * 1 - 0.5 = 1.4; A = 1.4 + 0.9 * 0.5 * 1 = 1.85.
  EXPECT_NEAR(adv[2], 3.3, 1e-6);
  EXPECT_NEAR(adv[1], 1.0, 1e-6);
  EXPECT_NEAR(adv[0], 1.85, 1e-6);
  EXPECT_NEAR(ret[0], 2.35, 1e-6);
  EXPECT_NEAR(ret[2], 4.8, 1e-6);
}

TEST(GaeTest, EnvsAreInterleavedByStep) {
  // Two envs with different rewards; sample t * 2 + e.
  const std::vector<float> rewards = {1, 10, 1, 10}, values = {0, 0, 0, 0}, last = {0, 0};
  const std::vector<uint8_t> end = {0, 0, 0, 0};
  std::vector<float> adv(4), ret(4);
  ComputeGae(2, 2, 1.0, 1.0, rewards, values, end, last, adv, ret);
  EXPECT_NEAR(adv[0], 2, 1e-6);   // env 0: 1 + 1
  EXPECT_NEAR(adv[1], 20, 1e-6);  // env 1: 10 + 10
  EXPECT_NEAR(adv[2], 1, 1e-6);
  EXPECT_NEAR(adv[3], 10, 1e-6);
}

TEST(GaeTest, LambdaOneGivesBootstrappedMonteCarloAndLambdaZeroTd) {
  const std::vector<float> rewards = {1, -2, 0.5, 4}, values = {0.3, -0.1, 0.7, 0.2}, last = {1.5};
  const std::vector<uint8_t> end = {0, 0, 0, 0};
  const double gamma = 0.95;
  std::vector<float> adv(4), ret(4);
  ComputeGae(4, 1, gamma, 1.0, rewards, values, end, last, adv, ret);
  double g = last[0];
  for (int t = 3; t >= 0; --t) {
    g = rewards[t] + gamma * g;
    EXPECT_NEAR(ret[t], g, 1e-5) << t;
  }
  ComputeGae(4, 1, gamma, 0.0, rewards, values, end, last, adv, ret);
  for (int t = 0; t < 4; ++t) {
    const double next = t == 3 ? last[0] : values[t + 1];
    EXPECT_NEAR(adv[t], rewards[t] + gamma * next - values[t], 1e-6) << t;
  }
}

TEST(ReturnsTest, DiscountedReturnsOfOneEpisode) {
  const std::vector<float> rewards = {1, 0, 2};
  std::vector<float> ret(3);
  DiscountedReturns(0.5, rewards, ret);
  EXPECT_NEAR(ret[2], 2, 1e-7);
  EXPECT_NEAR(ret[1], 1, 1e-7);
  EXPECT_NEAR(ret[0], 1.5, 1e-7);
}

TEST(NormalizeTest, ZeroMeanUnitSampleStd) {
  std::vector<float> x = {1, 2, 3, 4};
  Normalize(x);
  // mean 2.5, sample std sqrt(5/3).
  EXPECT_NEAR(x[0], -1.5 / std::sqrt(5.0 / 3.0), 1e-6);
  double sum = 0;
  for (float v : x) sum += v;
  EXPECT_NEAR(sum, 0, 1e-6);
  std::vector<float> one = {7};
  Normalize(one);
  EXPECT_EQ(one[0], 0);
}

TEST(ExplainedVarianceTest, PerfectConstantAndWorse) {
  const std::vector<float> returns = {1, 2, 3, 4};
  EXPECT_NEAR(ExplainedVariance(returns, returns), 1.0, 1e-12);
  const std::vector<float> constant = {9, 9, 9, 9};
  EXPECT_NEAR(ExplainedVariance(constant, returns), 0.0, 1e-12);
  const std::vector<float> reversed = {4, 3, 2, 1};
  EXPECT_LT(ExplainedVariance(reversed, returns), 0.0);
}

}  // namespace
}  // namespace lander::trainer
