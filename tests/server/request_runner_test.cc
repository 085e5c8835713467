// Copyright 2026 The Lunar Lander Service Authors.
//
// RequestRunner driven from many threads at once, the way Session streams and unary handlers
// drive it in the server: sessions of two clients making, resetting, stepping (inline and on
// the worker pool), rendering and closing their own vectors, while other threads end sessions
// and the lease reaper runs. The TSan stage of scripts/test.sh runs these, so the server's own
// request path (runner, registry, pool, completions) is checked for races without the gRPC
// reactor around it (Debian's gRPC is not built with ThreadSanitizer).

#include "server/request_runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/env_registry.h"
#include "server/sim/worker_pool.h"
#include "tests/support/recorded_completion.h"

namespace lander::server {
namespace {

// One request's completion, which must come exactly once.
class Waiter {
 public:
  Completion* completion() { return &recorded_; }
  Status Wait() {
    EXPECT_TRUE(recorded_.WaitFor(std::chrono::seconds(60))) << "a request never completed";
    EXPECT_EQ(recorded_.calls(), 1) << "a request completed more than once";
    return recorded_.status();
  }

 private:
  testing::RecordedCompletion recorded_;
};

class Hash {
 public:
  void Add(uint64_t v) { h_ = (h_ ^ v) * 1099511628211ull; }
  void AddFloats(const google::protobuf::RepeatedField<float>& values) {
    for (float f : values) Add(std::bit_cast<uint32_t>(f));
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 14695981039346656037ull;
};

struct Fixture {
  explicit Fixture(const ServerLimits& limits)
      : registry(limits, nullptr),
        // Small tasks so that a 6-env batch is split over both workers; 1-env batches inline.
        runner(limits, &registry, &pool, nullptr,
               Scheduling{.max_envs_per_task = 2, .inline_max_envs = 1}) {}
  WorkerPool pool{2};
  EnvRegistry registry;
  RequestRunner runner;
};

// One session's life: Make (seeded; with render, frames on), Reset, `steps` Steps with
// actions that follow from the seed, a Render if asked, Close. Returns a hash of everything the
// replies held.
uint64_t RunSession(RequestRunner* runner, const Caller& caller, int num_envs, uint64_t seed,
                    int steps, bool render) {
  Hash hash;
  v1::MakeRequest make;
  make.set_num_envs(num_envs);
  make.set_seed(seed);
  make.mutable_options()->set_render(render);
  v1::MakeResponse made;
  Waiter make_done;
  runner->Make(caller, make, &made, make_done.completion());
  const Status made_status = make_done.Wait();
  EXPECT_TRUE(made_status.ok()) << made_status.ToString();
  v1::ResetRequest reset;
  reset.set_vector_id(made.vector_id());
  v1::ResetResponse reset_reply;
  Waiter reset_done;
  runner->Reset(caller, reset, &reset_reply, reset_done.completion());
  EXPECT_TRUE(reset_done.Wait().ok());
  hash.AddFloats(reset_reply.observations());
  for (int t = 0; t < steps; ++t) {
    v1::StepRequest step;
    step.set_vector_id(made.vector_id());
    for (int i = 0; i < num_envs; ++i) step.add_discrete_actions((seed * 31 + t * 7 + i) % 4);
    v1::StepResponse reply;
    Waiter done;
    runner->Step(caller, step, &reply, done.completion());
    const Status status = done.Wait();
    EXPECT_TRUE(status.ok()) << status.ToString();
    hash.AddFloats(reply.observations());
    for (double r : reply.rewards()) hash.Add(std::bit_cast<uint64_t>(r));
    for (bool b : reply.terminated()) hash.Add(b);
    for (bool b : reply.truncated()) hash.Add(b);
  }
  if (render) {
    v1::RenderRequest request;
    request.set_vector_id(made.vector_id());
    request.set_format(v1::IMAGE_FORMAT_RGB);
    v1::RenderResponse frame;
    Waiter done;
    runner->Render(caller, request, &frame, done.completion());
    const Status status = done.Wait();
    EXPECT_TRUE(status.ok()) << status.ToString();
    EXPECT_EQ(frame.data().size(), static_cast<size_t>(frame.width()) * frame.height() * 3);
  }
  v1::CloseRequest close;
  close.set_vector_id(made.vector_id());
  EXPECT_TRUE(runner->Close(caller, close).ok());
  return hash.value();
}

ServerLimits Limits(double lease_seconds) {
  return ServerLimits{.max_envs_total = 256,
                      .max_envs_per_client = 128,
                      .max_envs_per_vector = 16,
                      .lease_timeout_seconds = lease_seconds};
}

TEST(RequestRunnerConcurrencyTest, ParallelSessionsGetTheRepliesOfASessionAlone) {
  Fixture f(Limits(0));
  const std::string clients[2] = {"alice", "bob"};
  constexpr int kThreads = 8;
  constexpr int kSteps = 40;
  // Thread t: 1 env (inline) or 6 envs (three pool tasks), seed t % 4, a frame at the end of
  // each session for threads 0 and 1.
  auto envs_of = [](int t) { return t % 2 == 0 ? 6 : 1; };
  auto renders = [](int t) { return t < 2; };
  std::vector<uint64_t> alone(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    alone[t] = RunSession(&f.runner, Caller{.client_id = clients[t % 2]}, envs_of(t), t % 4, kSteps,
                          renders(t));
  }
  EXPECT_NE(alone[0], alone[2]) << "seeds 0 and 2 gave the same replies: the hash sees nothing";
  std::vector<std::vector<uint64_t>> together(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 3; ++round) {
        const Caller caller{.client_id = clients[t % 2],
                            .session_id = static_cast<uint64_t>(100 * t + round + 1)};
        together[t].push_back(RunSession(&f.runner, caller, envs_of(t), t % 4, kSteps, renders(t)));
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < kThreads; ++t) {
    for (uint64_t h : together[t]) EXPECT_EQ(h, alone[t]) << "thread " << t;
  }
  EXPECT_EQ(f.registry.envs_live(), 0);
}

// A step on a vector that another thread may close at any moment: it either runs or is
// refused with the registry's status; it never completes twice or with a server fault.
void StepUntilRefused(RequestRunner* runner, const Caller& caller, uint64_t vector_id, int num_envs,
                      std::atomic<int>* refused) {
  auto refuse = [&](const Status& status) {
    EXPECT_TRUE(status.code() == StatusCode::kNotFound ||
                status.code() == StatusCode::kFailedPrecondition)
        << status.ToString();
    refused->fetch_add(1);
  };
  v1::ResetRequest reset;
  reset.set_vector_id(vector_id);
  v1::ResetResponse reset_reply;
  Waiter reset_done;
  runner->Reset(caller, reset, &reset_reply, reset_done.completion());
  if (const Status status = reset_done.Wait(); !status.ok()) return refuse(status);
  for (int t = 0; t < 200; ++t) {
    v1::StepRequest step;
    step.set_vector_id(vector_id);
    for (int i = 0; i < num_envs; ++i) step.add_discrete_actions(t % 4);
    v1::StepResponse reply;
    Waiter done;
    runner->Step(caller, step, &reply, done.completion());
    const Status status = done.Wait();
    if (!status.ok()) return refuse(status);
  }
}

TEST(RequestRunnerConcurrencyTest, SessionEndsAndTheReaperRaceWithRequests) {
  Fixture f(Limits(/*lease_seconds=*/0.02));
  f.registry.StartReaper();
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> newest_session{0};
  std::atomic<int> refused{0};
  // Ends sessions while their requests run, as a stream that breaks does.
  std::thread ender([&] {
    while (!stop.load()) {
      f.runner.CloseSession(newest_session.load());
      std::this_thread::yield();
    }
  });
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      const std::string client = t % 2 == 0 ? "alice" : "bob";
      for (int round = 0; round < 15; ++round) {
        // Odd threads make unary vectors (session 0), which only the lease reaper reclaims.
        const uint64_t session = t % 2 == 0 ? 1000 * (t + 1) + round : 0;
        if (session != 0) newest_session.store(session);
        const Caller caller{.client_id = client, .session_id = session};
        v1::MakeRequest make;
        make.set_num_envs(t < 2 ? 4 : 1);
        v1::MakeResponse made;
        Waiter make_done;
        f.runner.Make(caller, make, &made, make_done.completion());
        ASSERT_TRUE(make_done.Wait().ok());
        StepUntilRefused(&f.runner, caller, made.vector_id(), make.num_envs(), &refused);
        if (session != 0) f.runner.CloseSession(session);
        if (session == 0) std::this_thread::sleep_for(std::chrono::milliseconds(30));
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  stop.store(true);
  ender.join();
  // Every unary vector has been idle for longer than its lease by now, or will be shortly.
  for (int i = 0; i < 200 && f.registry.envs_live() > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(f.registry.envs_live(), 0);
  EXPECT_GT(refused.load(), 0) << "no request raced with a session end or the reaper";
}

}  // namespace
}  // namespace lander::server
