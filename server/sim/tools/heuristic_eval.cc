// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/tools/heuristic_eval.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "server/sim/heuristic.h"
#include "server/sim/lunar_lander.h"

namespace lander {
namespace {

EpisodeRecord RunEpisode(LunarLander& env, uint64_t seed) {
  Observation obs = env.Reset(seed);
  EpisodeRecord record;
  StepResult step;
  for (;;) {
    if (env.options().continuous) {
      const std::array<double, 2> a = HeuristicContinuousAction(obs);
      (void)env.StepContinuous(a[0], a[1], &step);
    } else {
      (void)env.StepDiscrete(HeuristicDiscreteAction(obs), &step);
    }
    record.episode_return += step.reward;
    ++record.length;
    obs = step.observation;
    if (step.terminated || step.truncated) return record;
  }
}

// NumPy's default percentile: linear interpolation between closest ranks.
double Percentile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - static_cast<double>(lo));
}

}  // namespace

std::vector<EpisodeRecord> RunHeuristicEpisodes(const EnvOptions& options, uint64_t seed_begin,
                                                uint64_t seed_end, WorkerPool* pool) {
  const int n = static_cast<int>(seed_end - seed_begin);
  std::vector<EpisodeRecord> records(std::max(n, 0));
  auto body = [&](int begin, int end) {
    LunarLander env(options);
    for (int i = begin; i < end; ++i) records[i] = RunEpisode(env, seed_begin + i);
  };
  if (pool == nullptr) {
    body(0, n);
  } else {
    pool->RunParallel(n, 1, body);
  }
  return records;
}

ReturnStats Summarize(const std::vector<EpisodeRecord>& episodes) {
  ReturnStats s;
  s.n = static_cast<int>(episodes.size());
  if (s.n == 0) return s;
  std::vector<double> returns;
  returns.reserve(episodes.size());
  double length_sum = 0;
  int good = 0;
  for (const EpisodeRecord& e : episodes) {
    returns.push_back(e.episode_return);
    length_sum += e.length;
    if (e.episode_return >= kRewardThreshold) ++good;
  }
  double sum = 0;
  for (double r : returns) sum += r;
  s.mean = sum / s.n;
  double sq = 0;
  for (double r : returns) sq += (r - s.mean) * (r - s.mean);
  s.std = std::sqrt(sq / s.n);
  std::sort(returns.begin(), returns.end());
  s.median = Percentile(returns, 0.5);
  s.p10 = Percentile(returns, 0.1);
  s.frac_ge_200 = static_cast<double>(good) / s.n;
  s.mean_length = length_sum / s.n;
  return s;
}

}  // namespace lander
