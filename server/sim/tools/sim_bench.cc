// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/tools/sim_bench.h"

#include <box2d/box2d.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "server/sim/lunar_lander.h"
#include "server/sim/numpy_random.h"

namespace lander {
namespace {

using Clock = std::chrono::steady_clock;

// Random actions are drawn up front so that neither loop pays for the policy.
std::vector<int> ActionTable(uint64_t seed) {
  NumpyGenerator rng(seed);
  std::vector<int> table(4096);
  for (int& a : table) a = static_cast<int>(rng.Integers(0, kNumDiscreteActions));
  return table;
}

bool Touching(const b2Body* body) {
  for (const b2ContactEdge* e = body->GetContactList(); e != nullptr; e = e->next) {
    if (e->contact->IsTouching()) return true;
  }
  return false;
}

// (a): worlds built exactly as the env builds them, then stepped with engine-like impulses
// applied through Box2D alone, until the lander touches, sleeps or leaves the screen.
double BareWorldStepsPerSecond(double seconds) {
  const std::vector<int> actions = ActionTable(7);
  LunarLander env(EnvOptions{});
  const b2Vec2 main_impulse(0.0f, 13.0f * 4.0f / 30.0f);
  const b2Vec2 main_point(0.0f, -4.0f / 30.0f);
  const std::array<b2Vec2, 2> side_impulse = {b2Vec2(-0.6f * 0.4f, 0.0f), b2Vec2(0.6f * 0.4f, 0.0f)};
  const b2Vec2 side_point(0.0f, 14.0f / 30.0f);
  int64_t steps = 0;
  uint64_t seed = 0;
  size_t k = 0;
  const Clock::time_point deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  const Clock::time_point start = Clock::now();
  while (Clock::now() < deadline) {
    env.Reset(seed++);
    b2World* world = env.mutable_world();
    b2Body* body = env.mutable_lander_body();
    for (int t = 0; t < 1000; ++t) {
      const int a = actions[k++ & 4095];
      if (a == 2) {
        body->ApplyLinearImpulse(body->GetWorldVector(main_impulse), body->GetWorldPoint(main_point),
                                 true);
      } else if (a == 1 || a == 3) {
        body->ApplyLinearImpulse(body->GetWorldVector(side_impulse[a == 3]),
                                 body->GetWorldPoint(side_point), true);
      }
      world->Step(1.0f / 50.0f, 180, 60);
      ++steps;
      if (!body->IsAwake() || Touching(body) || std::fabs(body->GetPosition().x - 10.0f) >= 10.0f) {
        break;
      }
    }
  }
  return static_cast<double>(steps) / std::chrono::duration<double>(Clock::now() - start).count();
}

// (b) on one thread; `stop` ends it early when set (used by (c)).
int64_t EnvSteps(double seconds, uint64_t seed, double* elapsed) {
  const std::vector<int> actions = ActionTable(seed + 1000);
  LunarLander env(EnvOptions{});
  env.Reset(seed);
  StepResult r;
  int64_t steps = 0;
  size_t k = 0;
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  while (true) {
    for (int i = 0; i < 64; ++i) {
      (void)env.StepDiscrete(actions[k++ & 4095], &r);
      ++steps;
      if (r.terminated || r.truncated) env.Reset();
    }
    if (Clock::now() >= deadline) break;
  }
  *elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  return steps;
}

}  // namespace

SimBenchResult RunSimBench(double seconds, int threads) {
  SimBenchResult result;
  result.threads = threads;
  result.world_steps_per_second = BareWorldStepsPerSecond(seconds);
  double elapsed = 0;
  const int64_t steps = EnvSteps(seconds, 1, &elapsed);
  result.env_steps_per_second = static_cast<double>(steps) / elapsed;

  std::vector<std::thread> pool;
  std::vector<double> rates(threads);
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      double e = 0;
      const int64_t s = EnvSteps(seconds, 100 + t, &e);
      rates[t] = static_cast<double>(s) / e;
    });
  }
  for (std::thread& t : pool) t.join();
  for (double r : rates) result.threaded_steps_per_second += r;
  return result;
}

}  // namespace lander
