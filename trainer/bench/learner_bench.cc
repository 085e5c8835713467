// Copyright 2026 The Lunar Lander Service Authors.
//
// Learner throughput of the fast preset's PPO update: the epochs of shuffled minibatch steps
// (gather, actor and critic forward, losses, backward, gradient clipping, Adam) over one
// rollout, on the calling thread only. Prints sample-gradients per second, i.e. samples times
// epochs divided by the update's wall-clock time; the rollout is filled with random data of
// the right shapes, since the arithmetic does not depend on the values.
//
//   learner_bench [--updates 30] [--continuous] [lander-train's fast-preset flags: --envs 16
//                 --rollout-steps 64 --epochs 10 --minibatches 8 --hidden 64,64 ...]

#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "server/sim/cli_checks.h"
#include "trainer/ppo.h"
#include "trainer/ppo_flags.h"

namespace {

// CPU time of this thread: unlike wall-clock time it does not count the time other processes
// on a shared machine hold the core.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Random data of the right shapes: an update's arithmetic does not depend on the values.
void FillRollout(bool continuous, lander::trainer::Rollout* ro) {
  std::mt19937_64 rng(2);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_int_distribution<int> action(0, 3);
  for (int i = 0; i < ro->observations.size(); ++i) ro->observations.data()[i] = normal(rng);
  for (int32_t& a : ro->discrete) a = action(rng);
  for (int i = 0; i < ro->continuous.size(); ++i) ro->continuous.data()[i] = normal(rng);
  for (int i = 0; i < ro->size(); ++i) {
    ro->log_probs[i] = continuous ? -2.0f : -1.386f;  // about the initial policy's
    ro->advantages[i] = normal(rng);
    ro->returns[i] = normal(rng);
    ro->values[i] = normal(rng);
  }
}

struct UpdateTimes {
  double median = 0, best = 0, cpu_median = 0;  // seconds
};

// Times `updates` updates after 2 warm-up ones. REQUIRES: updates >= 1.
UpdateTimes TimeUpdates(lander::trainer::FastPpo* ppo, int updates) {
  for (int i = 0; i < 2; ++i) ppo->Update();
  std::vector<double> seconds, cpu;
  for (int i = 0; i < updates; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = ThreadCpuSeconds();
    ppo->Update();
    cpu.push_back(ThreadCpuSeconds() - cpu_start);
    seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(seconds.begin(), seconds.end());
  std::sort(cpu.begin(), cpu.end());
  return {.median = seconds[seconds.size() / 2],
          .best = seconds.front(),
          .cpu_median = cpu[cpu.size() / 2]};
}

void PrintTimes(const lander::trainer::PpoConfig& config, bool continuous, int samples, int updates,
                const UpdateTimes& t) {
  const std::string hidden = lander::trainer::WidthList(config.hidden);
  const double sample_gradients = static_cast<double>(samples) * config.epochs;
  std::printf(
      "PPO update, %s MLP %s (actor + critic), %d samples x %d epochs, minibatch %d, "
      "1 thread\n",
      continuous ? "continuous" : "discrete", hidden.c_str(), samples, config.epochs,
      samples / config.minibatches);
  std::printf("  update time: median %.2f ms, best %.2f ms (%d updates)\n", t.median * 1e3,
              t.best * 1e3, updates);
  std::printf("  throughput: %.2fM sample-gradients/s (median), %.2fM (best)\n",
              sample_gradients / t.median / 1e6, sample_gradients / t.best / 1e6);
  std::printf(
      "  per CPU-second of this thread: %.2fM sample-gradients/s (median update %.2f ms "
      "of CPU)\n",
      sample_gradients / t.cpu_median / 1e6, t.cpu_median * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  int updates = 30;
  bool continuous = false;
  CLI::App app{"PPO learner throughput (one thread)"};
  lander::trainer::FastPpoFlags ppo_flags;  // lander-train's own flags and defaults
  ppo_flags.Add(&app);
  app.add_option("--updates", updates, "timed updates (after 2 warm-up ones)")
      ->capture_default_str()
      ->check(lander::cli::Between(1, 100000));
  app.add_flag("--continuous", continuous, "the continuous lander's networks and defaults");
  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  lander::trainer::PpoConfig config;
  lander::Status s = ppo_flags.Resolve(continuous, &config);
  if (s.ok()) s = lander::trainer::ValidatePpoConfig(config);
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 2;
  }
  lander::trainer::FastPpo ppo(config, continuous, 1);
  FillRollout(continuous, ppo.mutable_rollout());
  const UpdateTimes times = TimeUpdates(&ppo, updates);
  PrintTimes(config, continuous, ppo.rollout().size(), updates, times);
  return 0;
}
