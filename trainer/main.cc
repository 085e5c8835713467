// Copyright 2026 The Lunar Lander Service Authors.
//
// lander-train: trains a PPO agent on LunarLander-v3 against lander-server (or in-process),
// and evaluates checkpoints. `lander-train --help` and `lander-train train --help` list the
// flags; docs/trainer.md explains them.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "client/security_flags.h"
#include "server/sim/cli_checks.h"
#include "trainer/checkpoint.h"
#include "trainer/evaluate.h"
#include "trainer/ppo_flags.h"
#include "trainer/push.h"
#include "trainer/train.h"

namespace {

using lander::Status;
using namespace lander::trainer;

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void OnSignal(int) { g_stop.store(true); }

// First Ctrl-C asks for a clean stop (checkpoint, CSV, plot); a second one kills at once.
void InstallStopHandlers() {
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

struct EnvSourceFlags {
  std::vector<std::string> servers;
  int streams = 0;
  bool round_robin = false;
  bool no_resume = false;
  double reply_timeout_seconds = 60;
  bool local = false;
  int local_threads = 0;
  lander::SecurityFiles security;

  void Add(CLI::App* app) {
    app->add_option("--server", servers,
                    "lander-server address (host:port, dns:///name:port, unix:///path); repeat "
                    "for several servers")
        ->check(lander::cli::GrpcTarget())
        ->default_str("127.0.0.1:50051");
    app->add_option("--streams", streams,
                    "session streams to spread the envs over (0 = one per --server)")
        ->check(lander::cli::Between(0, 10000));
    app->add_flag("--round-robin", round_robin,
                  "spread the streams of each --server over every address its name resolves to");
    app->add_flag("--no-resume", no_resume,
                  "do not journal the remote envs: a server fault costs the rollout in progress "
                  "(the envs are re-made) instead of a rebuild on the same or another server");
    app->add_option("--reply-timeout", reply_timeout_seconds,
                    "seconds to wait for a server's reply before the stream counts as broken (a "
                    "frozen host: rebuilt elsewhere with resume on); 0 = wait for ever")
        ->check(lander::cli::Between(0.0, 86400.0))
        ->capture_default_str();
    app->add_flag("--local", local, "simulate in-process instead of using a server");
    app->add_option("--local-threads", local_threads, "threads for --local (0 = one per core)")
        ->check(lander::cli::Between(0, 1024));
    lander::AddSecurityFlags(app, &security);
  }

  Status Make(std::unique_ptr<EnvFactory>* out) const {
    if (local) {
      *out = MakeLocalEnvFactory(local_threads);
      return Status::Ok();
    }
    RemoteEnvConfig config;
    LANDER_RETURN_IF_ERROR(lander::LoadChannelSecurity(security, &config.security));
    if (!servers.empty()) config.servers = servers;
    config.streams = streams;
    config.round_robin = round_robin;
    config.resume = !no_resume;
    config.reply_timeout_seconds = reply_timeout_seconds;
    *out = MakeRemoteEnvFactory(config);
    return Status::Ok();
  }
};

// --pushgateway and its companions: the run's metrics pushed while training and at the end.
struct PushFlags {
  PushOptions options;

  void Add(CLI::App* app) {
    app->add_option("--pushgateway", options.url,
                    "also push the metrics to this Prometheus Pushgateway, e.g. "
                    "http://127.0.0.1:9091 (job lander-train), periodically and at the end");
    app->add_option("--push-every", options.every_seconds,
                    "seconds between pushes while training (0 = only the final push)")
        ->check(lander::cli::Between(0.0, 86400.0))
        ->capture_default_str();
    app->add_option("--push-instance", options.instance,
                    "the pushed group's instance label (default HOSTNAME-PID)");
  }
};

int Fail(const Status& status) {
  spdlog::error("{}", status.ToString());
  return 1;
}

// The train subcommand's own flags, in the order --help lists them.
void AddBudgetFlags(CLI::App* app, TrainOptions* options) {
  app->add_option("--preset", options->preset, "fast (modern PPO) or article (the article's PPO)")
      ->check(CLI::IsMember({kPresetFast, kPresetArticle}))
      ->capture_default_str();
  app->add_option("--seed", options->seed, "seed of the networks, sampling and env i (seed + i)")
      ->check(lander::cli::Unsigned())
      ->capture_default_str();
  app->add_option("--steps", options->max_env_steps,
                  "budget in env steps, all envs (default: fast 1000000, article none; 0 = none)")
      ->check(lander::cli::Between<int64_t>(0, 1000000000000000));
  app->add_option("--episodes", options->max_episodes,
                  "budget in episodes (default: fast none, article 3000; 0 = none)")
      ->check(lander::cli::Between<int64_t>(0, 1000000000000));
  app->add_flag("--stop-when-solved,!--no-stop-when-solved", options->stop_when_solved,
                "stop once the mean of the last 100 returns reaches --solved-threshold")
      ->capture_default_str();
  app->add_option("--solved-threshold", options->solved_threshold, "the solve rule's mean return")
      ->check(lander::cli::Between(-1000.0, 1000.0))
      ->capture_default_str();
}

void AddSelectionFlags(CLI::App* app, TrainOptions* options) {
  app->add_option("--select-steps", options->select_steps,
                  "env steps trained after the solve, validating the policy and keeping the "
                  "best in best.bin (default: fast " +
                      std::to_string(kFastSelectSteps) + ", --continuous " +
                      std::to_string(kFastSelectStepsContinuous) +
                      ", article 0; 0 = stop at the solve)")
      ->check(lander::cli::Between<int64_t>(0, 1000000000000000));
  app->add_option("--select-until-score", options->select_until_score,
                  "once --select-steps are done, if no validation has scored at least this, go "
                  "on training and validating for at most as long again: with "
                  "--anneal-over-selection (the default) the learning rate's cycles once more, "
                  "else until a validation scores it (default: " +
                      std::to_string(static_cast<int>(kSelectUntilScoreAnnealed)) +
                      "; without --anneal-over-selection " +
                      std::to_string(static_cast<int>(kSelectUntilScore)) + "; 0 = off)")
      ->check(lander::cli::Between(0.0, 0.0) | lander::cli::Between(200.0, 400.0));
  app->add_option("--validate-every", options->validate_every,
                  "updates between validations (default: 10, --continuous 3)")
      ->check(lander::cli::Between(1, 1000000));
  app->add_option("--validate-episodes", options->validate_episodes,
                  "deterministic episodes (envs) per validation")
      ->check(lander::cli::Between(1, 1024))
      ->capture_default_str();
  app->add_option("--validate-sampled", options->validate_sampled_episodes,
                  "sampled episodes (envs) per validation, ranked with the deterministic ones "
                  "(0 = deterministic only)")
      ->check(lander::cli::Between(0, 1024))
      ->capture_default_str();
  app->add_option("--exam-candidates", options->exam_candidates,
                  "best-validated policies that sit a final exam when the selection phase "
                  "ends; the exam's best becomes best.bin (default: 3, --continuous 0; 0 = "
                  "none: the best-validated)")
      ->check(lander::cli::Between(0, 16));
  app->add_option("--exam-episodes", options->exam_episodes,
                  "deterministic and as many sampled episodes per exam candidate")
      ->check(lander::cli::Between(1, 1000))
      ->capture_default_str();
}

void AddEnvFlags(CLI::App* app, TrainOptions* options) {
  app->add_flag("--continuous", options->env.continuous,
                "LunarLanderContinuous-v3 (2 throttles; fast preset)");
  app->add_option("--gravity", options->env.gravity, "in (-12, 0)")
      ->check(lander::cli::Between(-12.0, 0.0))
      ->capture_default_str();
  app->add_flag("--wind", options->env.enable_wind, "enable wind and turbulence");
  app->add_option("--wind-power", options->env.wind_power)
      ->check(lander::cli::Between(-lander::kMaxWindPower, lander::kMaxWindPower))
      ->capture_default_str();
  app->add_option("--turbulence-power", options->env.turbulence_power)
      ->check(lander::cli::Between(-lander::kMaxTurbulencePower, lander::kMaxTurbulencePower))
      ->capture_default_str();
  app->add_option("--max-episode-steps", options->env.max_episode_steps, "the time limit")
      ->check(lander::cli::Between(1, 10000000))
      ->capture_default_str();
}

void AddOutputFlags(CLI::App* app, TrainOptions* options, std::string* metrics_address) {
  app->add_option("--output", options->output_dir,
                  "folder for checkpoint.bin, episodes.csv, updates.csv, training.png "
                  "(default runs/<preset>-seed<seed>)")
      ->check(lander::cli::OutputDirectory());
  app->add_option("--metrics", *metrics_address,
                  "Prometheus endpoint host:port (port 0 picks one; 'off' disables)")
      ->check(CLI::IsMember({"off"}) | lander::cli::ListenAddress())
      ->capture_default_str();
  app->add_option("--resume", options->resume_from,
                  "continue from this checkpoint (settings come from it); without a value, "
                  "from <output>/checkpoint.bin")
      ->check(CLI::ExistingFile)
      ->expected(0, 1);
  app->add_option("--checkpoint-every", options->checkpoint_every,
                  "updates between checkpoints (0 = only at the end)")
      ->check(lander::cli::Between(0, 1000000))
      ->capture_default_str();
  app->add_option("--log-every", options->log_every,
                  "episodes between 'Epoch:' lines (default: article 10, fast 100; 0 = none)")
      ->check(lander::cli::Between(0, 1000000000));
  app->add_option("--progress-every", options->progress_every_seconds,
                  "seconds between progress lines")
      ->check(lander::cli::Between(0.0, 86400.0))
      ->capture_default_str();
  app->add_option("--retry-timeout", options->retry_timeout_seconds,
                  "seconds to keep re-making envs after the server went away")
      ->check(lander::cli::Between(0.0, 604800.0))
      ->capture_default_str();
}

// Everything `lander-train train` reads from its command line.
struct TrainFlags {
  TrainOptions options;
  EnvSourceFlags source;
  PushFlags push;
  std::string metrics_address = "127.0.0.1:9465";
  bool no_plot = false;
  FastPpoFlags fast;

  void Add(CLI::App* app) {
    source.Add(app);
    push.Add(app);
    AddBudgetFlags(app, &options);
    AddSelectionFlags(app, &options);
    AddEnvFlags(app, &options);
    AddOutputFlags(app, &options, &metrics_address);
    app->add_flag("--no-plot", no_plot, "skip the gnuplot PNG");
    // Fast-preset hyperparameters, --envs among them; defaults per variant (--continuous).
    fast.Add(app);
  }
};

// Everything `lander-train eval` reads from its command line.
struct EvalFlags {
  EvalOptions options;
  EnvSourceFlags source;

  void Add(CLI::App* app) {
    source.Add(app);
    app->add_option("--checkpoint", options.checkpoint, "checkpoint file")
        ->check(CLI::ExistingFile)
        ->required();
    app->add_option("--episodes", options.episodes, "test episodes")
        ->check(lander::cli::Between(1, 1000000))
        ->capture_default_str();
    app->add_flag("--deterministic", options.deterministic,
                  "take the most likely action instead of sampling");
    app->add_option("--temperature", options.temperature,
                    "sample at this temperature (1 = the network's own distribution; default: "
                    "the checkpoint's --eval-temperature, 1 for the article preset)")
        ->check(lander::cli::Between(kMinTemperature, kMaxTemperature));
    app->add_option("--seed", options.seed, "env and sampling seed")
        ->check(lander::cli::Unsigned())
        ->capture_default_str();
    app->add_flag("--summary-only", options.summary_only,
                  "print only the summary line, not one line per episode");
    app->add_option("--record", options.record,
                    "write an animated GIF of the first 3 episodes to this file (every second "
                    "frame, real time)")
        ->check(lander::cli::OutputFile());
  }
};

// Fills in --resume's paths: without a file, <output>/checkpoint.bin; with one and no
// --output, the checkpoint's folder (the run carries on writing next to it). An exit code, or
// nullopt to go on.
std::optional<int> ResolveResumePaths(CLI::App* cmd, TrainOptions* options) {
  if (cmd->count("--resume") == 0) return std::nullopt;
  if (options->resume_from.empty()) {
    if (options->output_dir.empty()) {
      spdlog::error("--resume without a file needs --output (the folder of checkpoint.bin)");
      return 2;
    }
    options->resume_from =
        (std::filesystem::path(options->output_dir) / kCheckpointFileName).string();
  } else if (options->output_dir.empty()) {
    const std::filesystem::path parent = std::filesystem::path(options->resume_from).parent_path();
    options->output_dir = parent.empty() ? "." : parent.string();
  }
  return std::nullopt;
}

// With --resume the checkpoint decides the preset, its settings and the env; flags that
// contradict it are an error rather than silently ignored. An exit code, or nullopt to go on.
std::optional<int> CheckResumeFlags(const TrainOptions& options, CLI::App* cmd) {
  if (options.resume_from.empty()) return std::nullopt;
  lander::trainer::Checkpoint checkpoint;
  Status s = ReadCheckpoint(options.resume_from, &checkpoint);
  if (!s.ok()) return Fail(s);
  TrainOptions saved;
  s = SettingsFromCheckpoint(checkpoint, &saved);
  if (!s.ok()) return Fail(s);
  auto conflict = [&](const char* flag, const std::string& given, const std::string& stored) {
    if (cmd->count(flag) > 0 && given != stored) {
      spdlog::error("{} {} contradicts the checkpoint ({}); drop the flag to resume", flag, given,
                    stored);
      return true;
    }
    return false;
  };
  if (conflict("--preset", options.preset, saved.preset) ||
      conflict("--continuous", options.env.continuous ? "on" : "off",
               saved.env.continuous ? "on" : "off") ||
      conflict("--envs", std::to_string(options.fast.num_envs),
               std::to_string(saved.fast.num_envs)) ||
      conflict("--seed", std::to_string(options.seed), std::to_string(saved.seed))) {
    return 2;
  }
  return std::nullopt;
}

// The metrics endpoint (or, with --metrics off, metrics nobody serves) and the Pushgateway
// pusher if --pushgateway asks for one. An exit code, or nullopt to go on.
std::optional<int> StartMetrics(const TrainFlags& flags, std::unique_ptr<TrainerMetrics>* metrics,
                                std::unique_ptr<MetricsPusher>* pusher) {
  const std::string& preset = flags.options.preset;
  if (!flags.metrics_address.empty() && flags.metrics_address != "off") {
    if (Status s = TrainerMetrics::Serve(flags.metrics_address, preset, metrics); !s.ok()) {
      return Fail(s);
    }
  } else {
    *metrics = std::make_unique<TrainerMetrics>(preset);
  }
  if (flags.push.options.url.empty()) return std::nullopt;
  const Status s = MetricsPusher::Start(flags.push.options, (*metrics)->shared_registry(), pusher);
  if (!s.ok()) {
    spdlog::error("{}", s.message());
    return 2;
  }
  spdlog::info("pushing metrics to {}", (*pusher)->group_url());
  return std::nullopt;
}

// summary.txt: the run's figures as key=value pairs on one line, for scripts.
void WriteSummary(const TrainResult& result, const std::string& output_dir) {
  std::ostringstream summary;
  summary << "solved=" << (result.solved ? 1 : 0) << " interrupted=" << (result.interrupted ? 1 : 0)
          << " episodes=" << result.episodes << " env_steps=" << result.env_steps
          << " updates=" << result.updates << " solved_at_episode=" << result.solved_at_episode
          << " solved_at_env_steps=" << result.solved_at_env_steps
          << " solved_at_wall_seconds=" << result.solved_at_wall_seconds
          << " wall_seconds=" << result.wall_seconds << " mean100=" << result.mean100
          << " env_failures=" << result.env_failures << " env_rebuilds=" << result.recovery.rebuilds
          << " env_rebuild_moves=" << result.recovery.moves
          << " env_rebuild_failures=" << result.recovery.failures
          << " env_replayed_steps=" << result.recovery.replayed_steps
          << " validation_env_steps=" << result.validation_env_steps;
  if (const lander::trainer::ValidationRow* best = result.history.BestValidation()) {
    summary << " best_validation=" << best->score() << " best_at_env_steps=" << best->env_steps;
  }
  if (!result.best_path.empty()) summary << " kept_at_env_steps=" << result.kept_env_steps;
  if (result.examined) summary << " exam_score=" << result.exam_score;
  std::ofstream(std::filesystem::path(output_dir) / "summary.txt") << summary.str() << '\n';
}

// The lines a person reads at the end: solved or not, the best validation and the kept
// policy, and where the files are.
void PrintOutcome(const TrainResult& result, const std::string& output_dir) {
  char line[256];
  if (result.solved) {
    std::snprintf(line, sizeof(line),
                  "Solved at episode %lld (%lld env steps, %.1f s); mean of last 100 = %.1f after "
                  "%lld episodes, %lld env steps, %.1f s",
                  static_cast<long long>(result.solved_at_episode),
                  static_cast<long long>(result.solved_at_env_steps), result.solved_at_wall_seconds,
                  result.mean100, static_cast<long long>(result.episodes),
                  static_cast<long long>(result.env_steps), result.wall_seconds);
  } else {
    std::snprintf(line, sizeof(line),
                  "%s after %lld episodes (%lld env steps, %.1f s); mean of last 100 = %.1f",
                  result.interrupted ? "Interrupted" : "Not solved: budget spent",
                  static_cast<long long>(result.episodes), static_cast<long long>(result.env_steps),
                  result.wall_seconds, result.mean100);
  }
  std::cout << line << std::endl;
  if (const lander::trainer::ValidationRow* best = result.history.BestValidation()) {
    std::snprintf(line, sizeof(line),
                  "Best validation: %.1f at %lld env steps (%zu validations, %lld env steps)",
                  best->score(), static_cast<long long>(best->env_steps),
                  result.history.validations().size(),
                  static_cast<long long>(result.validation_env_steps));
    std::cout << line;
    if (result.examined) {
      std::snprintf(line, sizeof(line), "; the final exam kept the policy of %lld env steps",
                    static_cast<long long>(result.kept_env_steps));
      std::cout << line;
    }
    std::cout << (result.best_path.empty() ? "" : "; policy: " + result.best_path) << std::endl;
  }
  if (!result.checkpoint_path.empty()) {
    std::cout << "Checkpoint: " << result.checkpoint_path << "  History: " << output_dir
              << "/{episodes,updates}.csv  Plot: " << output_dir << "/training.png" << std::endl;
  }
}

// Settings the flags cannot check one by one. An exit code, or nullopt to go on.
std::optional<int> ResolveTrainFlags(CLI::App* cmd, TrainFlags* flags) {
  TrainOptions& options = flags->options;
  options.plot = !flags->no_plot;
  if (const Status s = flags->fast.Resolve(options.env.continuous, &options.fast); !s.ok()) {
    spdlog::error("{}", s.message());
    return 2;
  }
  if (options.preset == kPresetArticle && cmd->count("--envs") > 0 && options.fast.num_envs != 1) {
    spdlog::error("the article preset runs one env; drop --envs");
    return 2;
  }
  if (const auto exit_code = ResolveResumePaths(cmd, &options)) return exit_code;
  if (const auto exit_code = CheckResumeFlags(options, cmd)) return exit_code;
  if (options.output_dir.empty()) {
    options.output_dir = "runs/" + options.preset + "-seed" + std::to_string(options.seed);
  }
  return std::nullopt;
}

int RunTrain(CLI::App* cmd, TrainFlags* flags) {
  if (const auto exit_code = ResolveTrainFlags(cmd, flags)) return *exit_code;
  const TrainOptions& options = flags->options;
  std::unique_ptr<TrainerMetrics> metrics;
  std::unique_ptr<MetricsPusher> pusher;
  if (const auto exit_code = StartMetrics(*flags, &metrics, &pusher)) return *exit_code;
  std::unique_ptr<EnvFactory> envs;
  if (Status s = flags->source.Make(&envs); !s.ok()) return Fail(s);
  spdlog::info("lander-train {} preset, seed {}, envs on {}, output {}, metrics {}", options.preset,
               options.seed, envs->Describe(), options.output_dir,
               metrics->address().empty() ? "off" : "http://" + metrics->address() + "/metrics");

  InstallStopHandlers();
  TrainResult result;
  const Status status = Train(options, envs.get(), metrics.get(), &g_stop, &result);
  WriteSummary(result, options.output_dir);
  if (pusher != nullptr && !result.ran) {
    pusher->Stop();
  } else if (pusher != nullptr && pusher->Finish()) {
    spdlog::info("final metrics pushed to {}", pusher->group_url());
  }
  if (!status.ok()) return Fail(status);
  PrintOutcome(result, options.output_dir);
  return 0;
}

int RunEval(const EvalFlags& flags) {
  std::unique_ptr<EnvFactory> envs;
  if (Status s = flags.source.Make(&envs); !s.ok()) return Fail(s);
  EvalResult result;
  const Status status = Evaluate(flags.options, envs.get(), &result);
  return status.ok() ? 0 : Fail(status);
}

int RunCompare(const std::string& a, const std::string& b) {
  lander::trainer::Checkpoint ca, cb;
  if (Status s = lander::trainer::ReadCheckpoint(a, &ca); !s.ok()) return Fail(s);
  if (Status s = lander::trainer::ReadCheckpoint(b, &cb); !s.ok()) return Fail(s);
  if (Status s = lander::trainer::CompareCheckpoints(ca, cb); !s.ok()) {
    std::cout << a << " and " << b << " differ: " << s.message() << "\n";
    return 1;
  }
  std::cout << a << " and " << b << " match\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("lander-train"));
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ lander-train: %v");

  CLI::App app{"lander-train: PPO for LunarLander-v3 against lander-server"};
  app.require_subcommand(1);
  CLI::App* train = app.add_subcommand("train", "train an agent until solved or out of budget");
  TrainFlags train_flags;
  train_flags.Add(train);
  CLI::App* eval = app.add_subcommand("eval", "run a checkpoint's policy for some episodes");
  EvalFlags eval_flags;
  eval_flags.Add(eval);
  CLI::App* compare = app.add_subcommand(
      "compare",
      "exit 0 iff two checkpoints hold the same networks, optimiser state, settings, counters "
      "and history (wall-clock fields aside); 1 naming the first difference");
  std::string compare_a, compare_b;
  compare->add_option("a", compare_a, "checkpoint")->check(CLI::ExistingFile)->required();
  compare->add_option("b", compare_b, "checkpoint")->check(CLI::ExistingFile)->required();

  // A flag the parser refuses exits 2 like every other bad flag (docs/trainer.md, "Exit codes").
  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (compare->parsed()) return RunCompare(compare_a, compare_b);
  if (train->parsed()) return RunTrain(train, &train_flags);
  return RunEval(eval_flags);
}
