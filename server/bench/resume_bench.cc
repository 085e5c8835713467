// Copyright 2026 The Lunar Lander Service Authors.
//
// lander_resume_bench: the server-side costs of resumable envs (issue 17), in process through
// RequestRunner and its worker pool, without gRPC:
//  (1) time to rebuild a 16-env continuous vector whose episodes are 1,000 steps deep (Make
//      with resume: validation, decoding, 16 replays of 1,000 steps on the pool, the
//      bit-equality check), from the call to its completion, alternated with the time the
//      same 1,000 steps take as Step requests on a fresh vector (the physics floor of a
//      replay on this machine and pool);
//  (2) the journal's cost on Step throughput: the same workload with journal off and on,
//      alternated round by round so both see the same machine load, at batch 64 and 1.
// The 1,000-step episodes hover: Gymnasium's heuristic aimed 0.8 above its landing target
// never touches the ground, and the bench checks that no episode ended (limit 1,200).

#include <spdlog/spdlog.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <future>
#include <string>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/env_registry.h"
#include "server/request_runner.h"
#include "server/sim/cli_checks.h"
#include "server/sim/heuristic.h"
#include "server/sim/worker_pool.h"

namespace lander::server {
namespace {

using Clock = std::chrono::steady_clock;

// CPU seconds of the whole process (every pool worker included): on a machine other
// processes share, the work done, which waiting for a core does not inflate.
double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

class Blocking final : public Completion {
 public:
  void OnComplete(const Status& status) override { promise_.set_value(status); }
  Status Wait() { return promise_.get_future().get(); }

 private:
  std::promise<Status> promise_;
};

const Caller kCaller{.client_id = "bench"};

Status Make(RequestRunner* runner, const v1::MakeRequest& request, v1::MakeResponse* made) {
  Blocking done;
  runner->Make(kCaller, request, made, &done);
  return done.Wait();
}

void Close(RequestRunner* runner, uint64_t id) {
  v1::CloseRequest close;
  close.set_vector_id(id);
  (void)runner->Close(kCaller, close);
}

Status Reset(RequestRunner* runner, uint64_t id, v1::ResetResponse* out) {
  v1::ResetRequest request;
  request.set_vector_id(id);
  Blocking done;
  runner->Reset(kCaller, request, out, &done);
  return done.Wait();
}

Status Step(RequestRunner* runner, const v1::StepRequest& request, v1::StepResponse* out) {
  Blocking done;
  runner->Step(kCaller, request, out, &done);
  return done.Wait();
}

// The hover controller's actions for every env of `obs` (num_envs x 8).
void HoverActions(const google::protobuf::RepeatedField<float>& obs, v1::StepRequest* step) {
  step->clear_continuous_actions();
  for (int i = 0; i < obs.size() / kObservationSize; ++i) {
    Observation s;
    std::copy_n(obs.begin() + i * kObservationSize, kObservationSize, s.begin());
    s[1] -= 0.8f;  // the heuristic steers to height 0 above its target: raise the target
    const auto a = HeuristicContinuousAction(s);
    step->add_continuous_actions(static_cast<float>(a[0]));
    step->add_continuous_actions(static_cast<float>(a[1]));
  }
}

// Runs num_envs envs `depth` hovering steps deep; returns the Make that rebuilds them (empty if an
// episode ended, which would make the figure not the one asked for).
v1::MakeRequest JournalDeepEpisodes(RequestRunner* runner, int num_envs, int depth) {
  v1::MakeRequest make;
  make.set_num_envs(num_envs);
  make.set_seed(2026);
  make.set_journal(true);
  make.mutable_options()->set_continuous(true);
  make.mutable_options()->set_max_episode_steps(depth + 200);
  v1::MakeResponse made;
  v1::ResetResponse reset;
  if (!Make(runner, make, &made).ok() || !Reset(runner, made.vector_id(), &reset).ok()) return {};
  v1::MakeRequest rebuild = make;
  for (const v1::EpisodeStart& start : reset.episode_starts()) {
    rebuild.add_resume()->set_episode_start(start.state());
  }
  v1::StepRequest step;
  step.set_vector_id(made.vector_id());
  v1::StepResponse reply;
  google::protobuf::RepeatedField<float> obs = reset.observations();
  for (int t = 0; t < depth; ++t) {
    HoverActions(obs, &step);
    if (!Step(runner, step, &reply).ok() || reply.episode_starts_size() > 0) return {};
    for (int i = 0; i < num_envs; ++i) {
      if (reply.terminated(i) || reply.truncated(i)) return {};
      auto* actions = rebuild.mutable_resume(i)->mutable_continuous_actions();
      actions->Add(step.continuous_actions(2 * i));
      actions->Add(step.continuous_actions(2 * i + 1));
    }
    obs = reply.observations();
  }
  for (int i = 0; i < num_envs; ++i) {
    rebuild.mutable_resume(i)->mutable_expected_observation()->Add(
        obs.begin() + i * kObservationSize, obs.begin() + (i + 1) * kObservationSize);
  }
  Close(runner, made.vector_id());
  return rebuild;
}

// CPU seconds for the rebuild's actions sent as Step requests of a fresh, reset vector.
double TimeAsSteps(RequestRunner* runner, const v1::MakeRequest& rebuild) {
  v1::MakeRequest make = rebuild;
  make.clear_resume();
  v1::MakeResponse made;
  v1::ResetResponse reset;
  if (!Make(runner, make, &made).ok() || !Reset(runner, made.vector_id(), &reset).ok()) return 0;
  v1::StepRequest step;
  step.set_vector_id(made.vector_id());
  v1::StepResponse reply;
  const int n = rebuild.resume_size();
  const int depth = rebuild.resume(0).continuous_actions_size() / kContinuousActionSize;
  const double start = CpuSeconds();
  for (int t = 0; t < depth; ++t) {
    step.clear_continuous_actions();
    for (int i = 0; i < n; ++i) {
      step.add_continuous_actions(rebuild.resume(i).continuous_actions(2 * t));
      step.add_continuous_actions(rebuild.resume(i).continuous_actions(2 * t + 1));
    }
    (void)Step(runner, step, &reply);
  }
  const double seconds = CpuSeconds() - start;
  Close(runner, made.vector_id());
  return seconds;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int BenchRebuild(RequestRunner* runner, int envs, int repeats) {
  constexpr int kDepth = 1000;
  const v1::MakeRequest rebuild = JournalDeepEpisodes(runner, envs, kDepth);
  if (rebuild.resume_size() != envs) {
    std::fprintf(stderr, "an episode ended before %d steps: no rebuild to time\n", kDepth);
    return 1;
  }
  std::vector<double> ms, cpu_ms, as_steps_ms;
  for (int r = 0; r < repeats; ++r) {
    v1::MakeResponse made;
    const auto start = Clock::now();
    const double cpu_start = CpuSeconds();
    const Status status = Make(runner, rebuild, &made);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    cpu_ms.push_back(1e3 * (CpuSeconds() - cpu_start));
    if (!status.ok()) {
      std::fprintf(stderr, "rebuild failed: %s\n", status.ToString().c_str());
      return 1;
    }
    Close(runner, made.vector_id());
    as_steps_ms.push_back(1e3 * TimeAsSteps(runner, rebuild));
  }
  std::printf(
      "rebuild of %d envs x %d steps: wall median %.1f ms (min %.1f, max %.1f, %d runs), CPU "
      "median %.1f ms; the same steps as %d Step requests: CPU median %.1f ms; rebuild/steps "
      "CPU %.2f\n",
      envs, kDepth, Median(ms), *std::min_element(ms.begin(), ms.end()),
      *std::max_element(ms.begin(), ms.end()), repeats, Median(cpu_ms), kDepth, Median(as_steps_ms),
      Median(cpu_ms) / Median(as_steps_ms));
  return 0;
}

// CPU seconds for `steps` random discrete Steps of a fresh vector of `num_envs`.
double TimeSteps(RequestRunner* runner, int num_envs, bool journal, int steps) {
  v1::MakeRequest make;
  make.set_num_envs(num_envs);
  make.set_seed(7);
  make.set_journal(journal);
  v1::MakeResponse made;
  v1::ResetResponse reset;
  if (!Make(runner, make, &made).ok() || !Reset(runner, made.vector_id(), &reset).ok()) return 0;
  v1::StepRequest step;
  step.set_vector_id(made.vector_id());
  for (int i = 0; i < num_envs; ++i) step.add_discrete_actions(0);
  v1::StepResponse reply;
  uint32_t x = 12345;
  const double start = CpuSeconds();
  for (int t = 0; t < steps; ++t) {
    for (int i = 0; i < num_envs; ++i) {
      x = x * 1664525u + 1013904223u;
      step.set_discrete_actions(i, static_cast<int32_t>(x >> 30));
    }
    (void)Step(runner, step, &reply);
  }
  const double seconds = CpuSeconds() - start;
  Close(runner, made.vector_id());
  return seconds;
}

void BenchJournal(RequestRunner* runner, int num_envs, int steps, int rounds) {
  double off = 0, on = 0;
  for (int r = 0; r < rounds; ++r) {
    // Each round in the other order, so that whatever one run leaves to the next (the
    // disposal of its vector on the pool, the heap) falls on both sides alike.
    if (r % 2 == 0) off += TimeSteps(runner, num_envs, false, steps);
    on += TimeSteps(runner, num_envs, true, steps);
    if (r % 2 == 1) off += TimeSteps(runner, num_envs, false, steps);
  }
  const double env_steps = static_cast<double>(num_envs) * steps * rounds;
  std::printf("batch %d: journal off %.0f env steps per CPU s, on %.0f, on/off %.3f\n", num_envs,
              env_steps / off, env_steps / on, off / on);
}

}  // namespace
}  // namespace lander::server

int main(int argc, char** argv) {
  int workers = 2;
  int envs = 16;
  int repeats = 10;
  int rounds = 20;
  CLI::App app{"lander_resume_bench: rebuild time and journal overhead (issue 17)"};
  app.add_option("--workers", workers, "Worker pool threads")
      ->capture_default_str()
      ->check(lander::cli::Between(1, 256));
  // Fewer envs than 16 on fewer workers time one worker's share of a 16-env rebuild on a
  // machine with more free cores (e.g. --envs 4 --workers 1: a 4-core machine's share).
  app.add_option("--envs", envs, "Envs in the rebuilt vector")
      ->capture_default_str()
      ->check(lander::cli::Between(1, 256));
  app.add_option("--repeats", repeats, "Rebuilds to time")
      ->capture_default_str()
      ->check(lander::cli::Between(1, 10000));
  app.add_option("--rounds", rounds, "Alternating off/on rounds per batch size")
      ->capture_default_str()
      ->check(lander::cli::Between(1, 10000));
  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  spdlog::set_level(spdlog::level::warn);
  const lander::server::ServerLimits limits{.lease_timeout_seconds = 0};
  lander::WorkerPool pool(workers);
  lander::server::EnvRegistry registry(limits, nullptr);
  lander::server::RequestRunner runner(limits, &registry, &pool, nullptr);
  if (const int rc = lander::server::BenchRebuild(&runner, envs, repeats); rc != 0) return rc;
  lander::server::BenchJournal(&runner, 64, 100, rounds);
  lander::server::BenchJournal(&runner, 1, 2000, rounds);
  return 0;
}
