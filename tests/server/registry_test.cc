// Copyright 2026 The Lunar Lander Service Authors.
//
// EnvRegistry in-process: capacity, quotas, ownership, exclusive use, leases, sessions.

#include <gtest/gtest.h>

#include <set>

#include "server/env_registry.h"

namespace lander::server {
namespace {

VectorEnvSpec Spec(int n) {
  VectorEnvSpec spec;
  spec.num_envs = n;
  return spec;
}

ServerLimits Limits(int total, int per_client, int per_vector, double lease) {
  ServerLimits limits;
  limits.max_envs_total = total;
  limits.max_envs_per_client = per_client;
  limits.max_envs_per_vector = per_vector;
  limits.lease_timeout_seconds = lease;
  return limits;
}

TEST(EnvRegistryTest, EnforcesBatchQuotaAndCapacity) {
  EnvRegistry registry(Limits(10, 6, 4, 0), nullptr);
  std::shared_ptr<Vector> v;
  EXPECT_EQ(registry.Create("a", 0, Spec(0), &v).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(registry.Create("a", 0, Spec(5), &v).code(), StatusCode::kResourceExhausted);
  ASSERT_TRUE(registry.Create("a", 0, Spec(4), &v).ok());
  EXPECT_EQ(registry.Create("a", 0, Spec(3), &v).code(), StatusCode::kResourceExhausted);
  ASSERT_TRUE(registry.Create("a", 0, Spec(2), &v).ok());
  ASSERT_TRUE(registry.Create("b", 0, Spec(4), &v).ok());
  const Status full = registry.Create("c", 0, Spec(1), &v);
  EXPECT_EQ(full.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(full.message().find("10 of 10"), std::string::npos) << full.message();
  EXPECT_EQ(registry.envs_live(), 10);
  ASSERT_TRUE(registry.Close("b", v->id).ok());
  EXPECT_EQ(registry.envs_live(), 6);
  EXPECT_TRUE(registry.Create("c", 0, Spec(4), &v).ok());
}

TEST(EnvRegistryTest, BadOptionsAreRefusedBeforeAnythingIsAllocated) {
  EnvRegistry registry(Limits(10, 0, 10, 0), nullptr);
  VectorEnvSpec spec = Spec(2);
  spec.options.gravity = 1.0;
  std::shared_ptr<Vector> v;
  EXPECT_EQ(registry.Create("a", 0, spec, &v).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(registry.envs_live(), 0);
}

TEST(EnvRegistryTest, HandlesAreDistinctNonZeroAndPrivate) {
  EnvRegistry registry(Limits(1000, 0, 10, 0), nullptr);
  std::set<uint64_t> ids;
  for (int i = 0; i < 200; ++i) {
    std::shared_ptr<Vector> v;
    ASSERT_TRUE(registry.Create("a", 0, Spec(1), &v).ok());
    EXPECT_NE(v->id, 0u);
    ids.insert(v->id);
  }
  EXPECT_EQ(ids.size(), 200u);
  // Not sequential: handles must not be guessable from one another.
  int adjacent = 0;
  for (auto it = ids.begin(); std::next(it) != ids.end(); ++it)
    adjacent += *std::next(it) - *it < 1000;
  EXPECT_EQ(adjacent, 0);
  std::shared_ptr<Vector> held;
  EXPECT_EQ(registry.Acquire("b", *ids.begin(), &held).code(), StatusCode::kNotFound);
  EXPECT_EQ(registry.Close("b", *ids.begin()).code(), StatusCode::kNotFound);
  EXPECT_TRUE(registry.Acquire("a", *ids.begin(), &held).ok());
}

TEST(EnvRegistryTest, OneRequestAtATimePerVector) {
  EnvRegistry registry(Limits(10, 0, 10, 0), nullptr);
  std::shared_ptr<Vector> v;
  ASSERT_TRUE(registry.Create("a", 0, Spec(2), &v).ok());
  std::shared_ptr<Vector> first, second;
  ASSERT_TRUE(registry.Acquire("a", v->id, &first).ok());
  EXPECT_EQ(registry.Acquire("a", v->id, &second).code(), StatusCode::kAborted);
  EXPECT_EQ(registry.Close("a", v->id).code(), StatusCode::kAborted);
  registry.Release(first.get());
  EXPECT_TRUE(registry.Acquire("a", v->id, &second).ok());
  registry.Release(second.get());
  EXPECT_TRUE(registry.Close("a", v->id).ok());
}

TEST(EnvRegistryTest, LeaseReclaimsOnlyIdleUnaryVectors) {
  ServerMetrics metrics(100);
  EnvRegistry registry(Limits(100, 0, 10, 10.0), &metrics);
  std::shared_ptr<Vector> idle, held, session;
  ASSERT_TRUE(registry.Create("a", 0, Spec(3), &idle).ok());
  ASSERT_TRUE(registry.Create("a", 0, Spec(2), &held).ok());
  ASSERT_TRUE(registry.Create("a", 7, Spec(4), &session).ok());
  std::shared_ptr<Vector> in_use;
  ASSERT_TRUE(registry.Acquire("a", held->id, &in_use).ok());
  const auto now = EnvRegistry::Clock::now();
  EXPECT_EQ(registry.ReapExpired(now + std::chrono::seconds(5)), 0) << "not expired yet";
  EXPECT_EQ(registry.ReapExpired(now + std::chrono::seconds(11)), 3) << "only the idle vector";
  std::shared_ptr<Vector> again;
  EXPECT_EQ(registry.Acquire("a", idle->id, &again).code(), StatusCode::kNotFound);
  registry.Release(in_use.get());
  EXPECT_EQ(registry.ReapExpired(EnvRegistry::Clock::now() + std::chrono::seconds(11)), 2);
  EXPECT_EQ(registry.envs_live(), 4);
  EXPECT_EQ(registry.CloseSession(7), 4);
  EXPECT_EQ(registry.envs_live(), 0);
}

TEST(EnvRegistryTest, ClosingASessionSparesOtherVectorsAndHeldCopiesStayUsable) {
  EnvRegistry registry(Limits(100, 0, 10, 0), nullptr);
  std::shared_ptr<Vector> s1, s2, other;
  ASSERT_TRUE(registry.Create("a", 1, Spec(2), &s1).ok());
  ASSERT_TRUE(registry.Create("a", 2, Spec(3), &s2).ok());
  ASSERT_TRUE(registry.Create("a", 0, Spec(1), &other).ok());
  std::shared_ptr<Vector> in_use;
  ASSERT_TRUE(registry.Acquire("a", s1->id, &in_use).ok());
  EXPECT_EQ(registry.CloseSession(1), 2);
  EXPECT_EQ(registry.envs_live(), 4);
  // The request that held it finishes on its own reference, then releases harmlessly.
  EXPECT_EQ(in_use->batch->num_envs(), 2);
  registry.Release(in_use.get());
  std::shared_ptr<Vector> again;
  EXPECT_EQ(registry.Acquire("a", s1->id, &again).code(), StatusCode::kNotFound);
  EXPECT_TRUE(registry.Acquire("a", s2->id, &again).ok());
}

TEST(EnvRegistryTest, ClosedVectorsGoToTheDisposerOutsideTheLock) {
  EnvRegistry registry(Limits(100, 0, 10, 1.0), nullptr);
  std::vector<std::shared_ptr<Vector>> disposed;
  registry.SetDisposer([&](std::shared_ptr<Vector> v) {
    // The registry's lock is not held: calling back into it must not deadlock.
    EXPECT_GE(registry.envs_live(), 0);
    disposed.push_back(std::move(v));
  });
  std::shared_ptr<Vector> a, b, c;
  ASSERT_TRUE(registry.Create("x", 0, Spec(1), &a).ok());
  ASSERT_TRUE(registry.Create("x", 3, Spec(2), &b).ok());
  ASSERT_TRUE(registry.Create("x", 0, Spec(3), &c).ok());
  ASSERT_TRUE(registry.Close("x", a->id).ok());
  EXPECT_EQ(registry.CloseSession(3), 2);
  EXPECT_EQ(registry.ReapExpired(EnvRegistry::Clock::now() + std::chrono::seconds(2)), 3);
  ASSERT_EQ(disposed.size(), 3u);
  EXPECT_EQ(disposed[0]->id, a->id);
  EXPECT_EQ(disposed[1]->id, b->id);
  EXPECT_EQ(disposed[2]->id, c->id);
}

}  // namespace
}  // namespace lander::server
