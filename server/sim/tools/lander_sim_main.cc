// Copyright 2026 The Lunar Lander Service Authors.
//
// lander-sim: the simulator on its own, in-process. Subcommands:
//   replay     replay Gymnasium-recorded episodes and report how closely this port follows them
//   heuristic  run Gymnasium's heuristic controller over a seed range and summarise returns
//   bench      steps per second of the bare Box2D world, the env, and the env on W threads

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "server/sim/cli_checks.h"
#include "server/sim/tools/heuristic_eval.h"
#include "server/sim/tools/replay.h"
#include "server/sim/tools/sim_bench.h"
#include "server/sim/worker_pool.h"

namespace lander {
namespace {

std::string Step(int s) { return s < 0 ? std::string("never") : std::to_string(s); }

const char* Kind(bool terminated, bool truncated) {
  if (terminated && truncated) return "term+trunc";
  if (terminated) return "term";
  if (truncated) return "trunc";
  return "-";
}

// What the summary line reports over all replayed episodes.
struct ReplayTotals {
  int episodes = 0, terrain_mismatches = 0, wind_mismatches = 0, ends_agree = 0;
  int first_steps_sum = 0, first_steps_n = 0, never_over = 0;
  double max_reset = 0, max10 = 0, max50 = 0, max_reward10 = 0, abs_return_diff_sum = 0;

  void Add(const EpisodeReplay& r) {
    ++episodes;
    terrain_mismatches += !r.terrain_match;
    wind_mismatches += !r.wind_match;
    ends_agree += r.end_agrees;
    max_reset = std::max(max_reset, r.reset_obs_diff);
    max10 = std::max(max10, r.max_obs_diff_10);
    max50 = std::max(max50, r.max_obs_diff_50);
    max_reward10 = std::max(max_reward10, r.max_reward_diff_10);
    abs_return_diff_sum += std::fabs(r.our_return - r.ref_return);
    if (r.first_step_over_2e4 > 0) {
      first_steps_sum += r.first_step_over_2e4;
      ++first_steps_n;
    } else {
      ++never_over;
    }
  }
  double mean_first() const {
    return first_steps_n ? static_cast<double>(first_steps_sum) / first_steps_n : 0;
  }
  double mean_abs_return_diff() const { return abs_return_diff_sum / std::max(episodes, 1); }
};

void PrintReplayHeader() {
  std::printf("%-38s %2s %7s %6s %9s %9s %9s %6s %-12s %-12s %9s\n", "case", "ep", "terrain",
              "wind", "reset", "max@10", "max@50", ">2e-4", "end ref", "end ours", "dreturn");
}

nlohmann::json EpisodeJson(const std::string& label, size_t e, const EpisodeReplay& r) {
  return {{"case", label},
          {"episode", e},
          {"terrain_match", r.terrain_match},
          {"terrain_max_diff", r.terrain_max_diff},
          {"wind_match", r.wind_match},
          {"reset_obs_diff", r.reset_obs_diff},
          {"max_obs_diff_10", r.max_obs_diff_10},
          {"max_obs_diff_50", r.max_obs_diff_50},
          {"first_step_over_2e-4", r.first_step_over_2e4},
          {"ref_end", {r.ref_end_step, Kind(r.ref_terminated, r.ref_truncated)}},
          {"our_end", {r.our_end_step, Kind(r.our_terminated, r.our_truncated)}},
          {"end_agrees", r.end_agrees},
          {"ref_return", r.ref_return},
          {"our_return", r.our_return}};
}

void PrintEpisodeRow(const std::string& label, size_t e, const EpisodeReplay& r) {
  const std::string ref_end =
      std::to_string(r.ref_end_step) + " " + Kind(r.ref_terminated, r.ref_truncated);
  const std::string our_end = Step(r.our_end_step) + " " + Kind(r.our_terminated, r.our_truncated);
  std::printf("%-38s %2zu %7s %6s %9.2e %9.2e %9.2e %6s %-12s %-12s %+9.2f\n", label.c_str(), e,
              r.terrain_match ? "ok" : "MISMATCH", r.wind_match ? "ok" : "MISMATCH",
              r.reset_obs_diff, r.max_obs_diff_10, r.max_obs_diff_50,
              Step(r.first_step_over_2e4).c_str(), ref_end.c_str(), our_end.c_str(),
              r.our_return - r.ref_return);
}

void PrintReplayJson(const nlohmann::json& episodes, const ReplayTotals& t) {
  nlohmann::json summary = {{"episodes", t.episodes},
                            {"terrain_mismatches", t.terrain_mismatches},
                            {"wind_mismatches", t.wind_mismatches},
                            {"max_reset_obs_diff", t.max_reset},
                            {"max_obs_diff_10", t.max10},
                            {"max_obs_diff_50", t.max50},
                            {"max_reward_diff_10", t.max_reward10},
                            {"mean_first_step_over_2e-4", t.mean_first()},
                            {"episodes_never_over_2e-4", t.never_over},
                            {"ends_agree", t.ends_agree},
                            {"mean_abs_return_diff", t.mean_abs_return_diff()}};
  std::printf("%s\n",
              nlohmann::json({{"episodes", episodes}, {"summary", summary}}).dump(1).c_str());
}

void PrintReplayTotals(const ReplayTotals& t) {
  std::printf(
      "\nTOTAL %d episodes: terrain mismatches %d, wind-offset mismatches %d; max obs diff: "
      "reset %.2e, first 10 steps %.2e, first 50 steps %.2e; max reward diff, first 10 steps "
      "%.2e; first step > 2e-4: mean %.1f (%d episodes never); end step and kind agree in "
      "%d/%d; mean |return diff| %.2f\n",
      t.episodes, t.terrain_mismatches, t.wind_mismatches, t.max_reset, t.max10, t.max50,
      t.max_reward10, t.mean_first(), t.never_over, t.ends_agree, t.episodes,
      t.mean_abs_return_diff());
}

int Replay(const std::string& path, bool as_json) {
  std::vector<CaseReplay> cases;
  Status status = ReplayReferenceFile(path, &cases);
  if (!status.ok()) {
    std::fprintf(stderr, "lander-sim replay: %s\n", status.ToString().c_str());
    return 2;
  }
  ReplayTotals totals;
  nlohmann::json out = nlohmann::json::array();
  if (!as_json) PrintReplayHeader();
  for (const CaseReplay& c : cases) {
    for (size_t e = 0; e < c.episodes.size(); ++e) {
      const EpisodeReplay& r = c.episodes[e];
      totals.Add(r);
      if (as_json) {
        out.push_back(EpisodeJson(c.label, e, r));
      } else {
        PrintEpisodeRow(c.label, e, r);
      }
    }
  }
  if (as_json) {
    PrintReplayJson(out, totals);
  } else {
    PrintReplayTotals(totals);
  }
  return totals.terrain_mismatches + totals.wind_mismatches == 0 ? 0 : 1;
}

int Heuristic(const std::string& seeds, bool continuous, bool wind, double gravity, int threads,
              bool as_json) {
  uint64_t begin = 0, end = 0;
  if (std::sscanf(seeds.c_str(), "%lu:%lu", &begin, &end) != 2 || end <= begin ||
      end - begin > 10000000) {
    std::fprintf(stderr,
                 "lander-sim heuristic: --seeds wants A:B with A < B (B exclusive) and at "
                 "most 10000000 seeds, e.g. 1000:2000\n");
    return 2;
  }
  EnvOptions options;
  options.continuous = continuous;
  options.enable_wind = wind;
  options.gravity = gravity;
  if (Status s = ValidateOptions(options); !s.ok()) {
    std::fprintf(stderr, "lander-sim heuristic: %s\n", s.ToString().c_str());
    return 2;
  }
  WorkerPool pool(threads);
  const ReturnStats s = Summarize(RunHeuristicEpisodes(options, begin, end, &pool));
  if (as_json) {
    std::printf("%s\n", nlohmann::json({{"seeds", {begin, end}},
                                        {"n", s.n},
                                        {"mean", s.mean},
                                        {"std", s.std},
                                        {"median", s.median},
                                        {"p10", s.p10},
                                        {"frac_ge_200", s.frac_ge_200},
                                        {"mean_len", s.mean_length}})
                            .dump()
                            .c_str());
  } else {
    std::printf("heuristic %s%s gravity %.2f, seeds %lu..%lu (%d episodes)\n",
                continuous ? "continuous" : "discrete", wind ? " wind" : "", gravity, begin,
                end - 1, s.n);
    std::printf(
        "mean %.2f  std %.2f  median %.2f  p10 %.2f  fraction >= 200: %.3f  mean length %.1f\n",
        s.mean, s.std, s.median, s.p10, s.frac_ge_200, s.mean_length);
  }
  return 0;
}

int Bench(double seconds, int threads, bool as_json) {
  const SimBenchResult r = RunSimBench(seconds, threads);
  if (as_json) {
    std::printf("%s\n", nlohmann::json({{"world_steps_per_s", r.world_steps_per_second},
                                        {"env_steps_per_s", r.env_steps_per_second},
                                        {"threads", r.threads},
                                        {"threaded_steps_per_s", r.threaded_steps_per_second},
                                        {"cores", std::thread::hardware_concurrency()}})
                            .dump()
                            .c_str());
    return 0;
  }
  std::printf("(a) bare Box2D world step (env iterations):  %10.0f steps/s  (%.2f us/step)\n",
              r.world_steps_per_second, 1e6 / r.world_steps_per_second);
  std::printf("(b) full env step, random actions + resets:   %10.0f steps/s  (%.2f us/step)\n",
              r.env_steps_per_second, 1e6 / r.env_steps_per_second);
  std::printf("(c) env step on %d threads, one env each:      %10.0f steps/s\n", r.threads,
              r.threaded_steps_per_second);
  std::printf("ratio (b)/(a) = %.3f   scaling (c)/(b) = %.2f on %d threads (%u cores)\n",
              r.env_steps_per_second / r.world_steps_per_second,
              r.threaded_steps_per_second / r.env_steps_per_second, r.threads,
              std::thread::hardware_concurrency());
  return 0;
}

}  // namespace
}  // namespace lander

int main(int argc, char** argv) {
  CLI::App app{"lander-sim: Gymnasium's LunarLander-v3 on Box2D 2.4.1, in-process"};
  app.require_subcommand(1);

  std::string reference;
  bool json = false;
  auto* replay = app.add_subcommand("replay", "Replay Gymnasium-recorded episodes and compare");
  replay->add_option("--reference", reference, "JSONL file of recorded episodes")
      ->check(CLI::ExistingFile)
      ->required();
  replay->add_flag("--json", json, "Print JSON instead of a table");

  std::string seeds = "1000:2000";
  bool continuous = false, wind = false;
  double gravity = -10.0;
  int threads = static_cast<int>(std::thread::hardware_concurrency());
  auto* heuristic = app.add_subcommand("heuristic", "Heuristic controller over a seed range");
  heuristic->add_option("--seeds", seeds, "A:B, one episode per seed in [A, B)")
      ->capture_default_str();
  heuristic->add_flag("--continuous", continuous, "LunarLanderContinuous-v3");
  heuristic->add_flag("--wind", wind, "enable_wind (wind_power 15, turbulence_power 1.5)");
  heuristic->add_option("--gravity", gravity, "Gravity, in (-12, 0)")
      ->check(lander::cli::Between(-12.0, 0.0))
      ->capture_default_str();
  heuristic->add_option("--threads", threads, "Worker threads")
      ->check(lander::cli::Between(1, 1024))
      ->capture_default_str();
  heuristic->add_flag("--json", json, "Print JSON instead of text");

  double seconds = 3.0;
  auto* bench = app.add_subcommand("bench", "In-process steps per second");
  bench->add_option("--seconds", seconds, "Seconds per measurement")
      ->check(lander::cli::Between(0.01, 3600.0))
      ->capture_default_str();
  bench->add_option("--threads", threads, "Threads for (c)")
      ->check(lander::cli::Between(1, 1024))
      ->capture_default_str();
  bench->add_flag("--json", json, "Print JSON instead of text");

  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (*replay) return lander::Replay(reference, json);
  if (*heuristic) return lander::Heuristic(seeds, continuous, wind, gravity, threads, json);
  return lander::Bench(seconds, threads, json);
}
