// Copyright 2026 The Lunar Lander Service Authors.
//
// Shared bits of the client integration tests: a reproducible action stream and a bitwise
// comparison of two VectorSteps.

#ifndef LANDER_TESTS_CLIENT_TEST_UTIL_H_
#define LANDER_TESTS_CLIENT_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "server/sim/vector_env.h"

namespace lander::testing {

// Actions for `num_envs` envs from a fixed seed; the same seed gives the same stream.
class TestActions {
 public:
  TestActions(int num_envs, uint32_t seed) : num_envs_(num_envs), rng_(seed) {}
  std::vector<int32_t> Discrete() {
    std::uniform_int_distribution<int32_t> d(0, kNumDiscreteActions - 1);
    std::vector<int32_t> a(num_envs_);
    for (int32_t& x : a) x = d(rng_);
    return a;
  }
  std::vector<float> Continuous() {
    std::uniform_real_distribution<float> d(-1.0f, 1.0f);
    std::vector<float> a(num_envs_ * kContinuousActionSize);
    for (float& x : a) x = d(rng_);
    return a;
  }

 private:
  int num_envs_;
  std::mt19937 rng_;
};

// Bitwise equality of everything a step reports (final observations only where flagged).
inline ::testing::AssertionResult SameStep(const VectorStep& remote, const VectorStep& local) {
  const int n = local.num_envs();
  if (remote.num_envs() != n) {
    return ::testing::AssertionFailure() << "num_envs " << remote.num_envs() << " vs " << n;
  }
  auto same_bits = [](const auto& a, const auto& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
  };
  if (!same_bits(remote.observations, local.observations)) {
    for (size_t i = 0; i < local.observations.size(); ++i) {
      if (std::memcmp(&remote.observations[i], &local.observations[i], sizeof(float)) != 0) {
        return ::testing::AssertionFailure()
               << "observation " << i << " (env " << i / kObservationSize << "): remote "
               << remote.observations[i] << " local " << local.observations[i];
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (std::memcmp(&remote.rewards[i], &local.rewards[i], sizeof(double)) != 0) {
      return ::testing::AssertionFailure() << "reward of env " << i << ": remote "
                                           << remote.rewards[i] << " local " << local.rewards[i];
    }
  }
  if (remote.terminated != local.terminated) return ::testing::AssertionFailure() << "terminated";
  if (remote.truncated != local.truncated) return ::testing::AssertionFailure() << "truncated";
  if (remote.has_final != local.has_final) return ::testing::AssertionFailure() << "has_final";
  for (int i = 0; i < n; ++i) {
    if (local.has_final[i] == 0) continue;
    if (std::memcmp(&remote.final_observations[i * kObservationSize],
                    &local.final_observations[i * kObservationSize],
                    kObservationSize * sizeof(float)) != 0) {
      return ::testing::AssertionFailure() << "final observation of env " << i;
    }
  }
  return ::testing::AssertionSuccess();
}

inline int CountFinished(const VectorStep& step) {
  int finished = 0;
  for (int i = 0; i < step.num_envs(); ++i) {
    finished += (step.terminated[i] != 0 || step.truncated[i] != 0) ? 1 : 0;
  }
  return finished;
}

}  // namespace lander::testing

#endif  // LANDER_TESTS_CLIENT_TEST_UTIL_H_
