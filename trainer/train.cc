// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/train.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "trainer/evaluate.h"
#include "trainer/state_io.h"

namespace lander::trainer {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Env seeds of the g-th set of envs of a run: the first gets `seed` (env i: seed + i); sets
// made after a fault or a resume get fresh streams far from the first set's.
uint64_t ResetSeed(uint64_t seed, int64_t generation) {
  return seed + static_cast<uint64_t>(generation) * 100003u;
}

std::unique_ptr<Algorithm> MakeAlgorithm(const TrainOptions& o) {
  if (o.preset == kPresetArticle) return std::make_unique<ArticlePpo>(o.article, o.seed);
  return std::make_unique<FastPpo>(o.fast, o.env.continuous, o.seed);
}

Status Validate(const TrainOptions& o) {
  if (o.preset != kPresetFast && o.preset != kPresetArticle) {
    return Status::InvalidArgument("unknown preset '" + o.preset + "' (fast or article)");
  }
  if (o.preset == kPresetFast) LANDER_RETURN_IF_ERROR(ValidatePpoConfig(o.fast));
  if (o.preset == kPresetArticle && o.env.continuous) {
    return Status::InvalidArgument(
        "the article preset has a softmax policy over the 4 discrete actions; use the fast "
        "preset for --continuous");
  }
  LANDER_RETURN_IF_ERROR(ValidateOptions(o.env));
  if (o.validate_every < 1) return Status::InvalidArgument("--validate-every must be >= 1");
  if (o.validate_episodes < 1 || o.validate_episodes > 1024) {
    return Status::InvalidArgument("--validate-episodes must be in [1, 1024]");
  }
  return Status::Ok();
}

// Sleeps up to `seconds`, waking early for a stop request.
void SleepUnlessStopped(double seconds, const std::atomic<bool>* stop) {
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < until) {
    if (stop != nullptr && stop->load()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string FormatRate(double steps_per_second) {
  char buf[32];
  if (steps_per_second >= 1000) {
    std::snprintf(buf, sizeof(buf), "%.1fk", steps_per_second / 1000);
  } else {
    std::snprintf(buf, sizeof(buf), "%.0f", steps_per_second);
  }
  return buf;
}

}  // namespace

nlohmann::json EnvOptionsToJson(const EnvOptions& e) {
  return {{"continuous", e.continuous},
          {"gravity", e.gravity},
          {"enable_wind", e.enable_wind},
          {"wind_power", e.wind_power},
          {"turbulence_power", e.turbulence_power},
          {"max_episode_steps", e.max_episode_steps}};
}

EnvOptions EnvOptionsFromJson(const nlohmann::json& j) {
  EnvOptions e;
  e.continuous = j.value("continuous", e.continuous);
  e.gravity = j.value("gravity", e.gravity);
  e.enable_wind = j.value("enable_wind", e.enable_wind);
  e.wind_power = j.value("wind_power", e.wind_power);
  e.turbulence_power = j.value("turbulence_power", e.turbulence_power);
  e.max_episode_steps = j.value("max_episode_steps", e.max_episode_steps);
  return e;
}

Status SettingsFromCheckpoint(const Checkpoint& checkpoint, TrainOptions* options) {
  const nlohmann::json& h = checkpoint.header;
  try {
    options->preset = h.at("preset").get<std::string>();
    options->fast = h.at("fast").get<PpoConfig>();
    options->article = h.at("article").get<ArticleConfig>();
    options->env = EnvOptionsFromJson(h.at("env"));
    options->seed = h.at("seed").get<uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss(std::string("checkpoint header lacks its training settings: ") +
                            e.what());
  }
  return Status::Ok();
}

int64_t SelectSteps(const TrainOptions& options) {
  if (options.select_steps >= 0) return options.select_steps;
  if (options.preset == kPresetArticle) return 0;
  return options.env.continuous ? kFastSelectStepsContinuous : kFastSelectSteps;
}

Status Train(const TrainOptions& requested, EnvFactory* envs, TrainerMetrics* metrics,
             const std::atomic<bool>* stop, TrainResult* result) {
  *result = TrainResult();
  TrainOptions o = requested;
  std::ostream& out = o.out != nullptr ? *o.out : std::cout;

  // Fresh or resumed state.
  Checkpoint resumed;
  int64_t env_steps = 0, updates = 0, generation = 0;
  double previous_wall = 0;
  History& history = result->history;
  if (!o.resume_from.empty()) {
    LANDER_RETURN_IF_ERROR(ReadCheckpoint(o.resume_from, &resumed));
    LANDER_RETURN_IF_ERROR(SettingsFromCheckpoint(resumed, &o));
  }
  LANDER_RETURN_IF_ERROR(Validate(o));
  const bool article = o.preset == kPresetArticle;
  const int64_t max_steps = o.max_env_steps >= 0 ? o.max_env_steps : (article ? 0 : 1000000);
  const int64_t max_episodes = o.max_episodes >= 0 ? o.max_episodes : (article ? 3000 : 0);
  const int log_every = o.log_every >= 0 ? o.log_every : (article ? 10 : 100);
  const int64_t select_steps = SelectSteps(o);

  std::unique_ptr<Algorithm> algorithm = MakeAlgorithm(o);
  if (!o.resume_from.empty()) {
    LANDER_RETURN_IF_ERROR(algorithm->Restore(resumed));
    const nlohmann::json& counters = resumed.header["counters"];
    env_steps = counters.value("env_steps", int64_t{0});
    updates = counters.value("updates", int64_t{0});
    generation = counters.value("generation", int64_t{0});
    previous_wall = counters.value("wall_seconds", 0.0);
    result->solved_at_episode = counters.value("solved_at_episode", int64_t{0});
    result->solved_at_env_steps = counters.value("solved_at_env_steps", int64_t{0});
    result->solved_at_wall_seconds = counters.value("solved_at_wall_seconds", 0.0);
    result->solved = result->solved_at_episode > 0;
    result->validation_env_steps = counters.value("validation_env_steps", int64_t{0});
    LANDER_RETURN_IF_ERROR(history.FromJson(resumed.header["history"]));
    spdlog::info("resuming {} from {}: {} episodes, {} env steps, {} updates", o.preset,
                 o.resume_from, history.episodes().size(), env_steps, updates);
  }
  if (metrics != nullptr) {
    metrics->Restore(env_steps, static_cast<int64_t>(history.episodes().size()), updates);
    if (result->solved) metrics->OnSolved();
  }
  if (!o.output_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.output_dir, ec);
    if (ec) return Status::Internal("cannot create " + o.output_dir + ": " + ec.message());
    result->checkpoint_path = (std::filesystem::path(o.output_dir) / kCheckpointFileName).string();
    if (history.BestValidation() != nullptr) {
      result->best_path = (std::filesystem::path(o.output_dir) / kBestCheckpointFileName).string();
    }
  }

  auto solved_now = [&] {
    if (history.episodes().size() < 100) return false;
    const double mean = history.MeanOfLast(100);
    return article ? mean > o.solved_threshold : mean >= o.solved_threshold;
  };
  // The budget, or the selection phase that follows the solve, is spent.
  auto finished = [&] {
    if (o.stop_when_solved && result->solved &&
        env_steps >= result->solved_at_env_steps + select_steps) {
      return true;
    }
    if (max_steps > 0 && env_steps >= max_steps) return true;
    return max_episodes > 0 && static_cast<int64_t>(history.episodes().size()) >= max_episodes;
  };
  auto save_to = [&](const std::string& path) -> Status {
    if (path.empty()) return Status::Ok();
    Checkpoint c;
    c.header["format"] = "lander-train checkpoint";
    c.header["preset"] = o.preset;
    c.header["fast"] = o.fast;
    c.header["article"] = o.article;
    c.header["env"] = EnvOptionsToJson(o.env);
    c.header["seed"] = o.seed;
    c.header["counters"] = {{"env_steps", env_steps},
                            {"episodes", history.episodes().size()},
                            {"updates", updates},
                            {"generation", generation},
                            {"wall_seconds", previous_wall + result->wall_seconds},
                            {"solved_at_episode", result->solved_at_episode},
                            {"solved_at_env_steps", result->solved_at_env_steps},
                            {"solved_at_wall_seconds", result->solved_at_wall_seconds},
                            {"validation_env_steps", result->validation_env_steps}};
    c.header["history"] = history.ToJson();
    algorithm->Save(&c);
    LANDER_RETURN_IF_ERROR(WriteCheckpoint(path, c));
    if (metrics != nullptr) metrics->OnCheckpoint();
    return Status::Ok();
  };
  auto save = [&] { return save_to(result->checkpoint_path); };

  // Validates the current policy, and writes it to best.bin if it beats every earlier one.
  // The envs live for one validation only: between validations (seconds to minutes) the
  // trainer holds no more of a shared server's capacity than its training envs. Errors are
  // the envs'; a best.bin that cannot be written is warned about, as checkpoints are.
  // Updates at the last try, whether or not it worked (a resumed run carries on its schedule).
  int64_t last_validation_attempt =
      history.validations().empty() ? -1 : history.validations().back().updates;
  bool validation_off = false;  // after an error retrying cannot cure
  auto validate = [&]() -> Status {
    std::unique_ptr<VectorEnv> validation_env;
    LANDER_RETURN_IF_ERROR(envs->Make(o.env, o.validate_episodes, &validation_env));
    ValidationResult v;
    LANDER_RETURN_IF_ERROR(Validate(algorithm->agent(), o.validate_seed, validation_env.get(), &v));
    validation_env.reset();
    result->validation_env_steps += v.env_steps;
    const ValidationRow* before = history.BestValidation();
    const bool best = before == nullptr || v.mean > before->mean;
    history.AddValidation({.env_steps = env_steps,
                           .updates = updates,
                           .mean = v.mean,
                           .stddev = v.stddev,
                           .min = v.min});
    const double best_mean = history.BestValidation()->mean;
    if (metrics != nullptr) metrics->OnValidation(v.mean, best_mean);
    bool written = false;
    if (best && !o.output_dir.empty()) {
      const std::string path =
          (std::filesystem::path(o.output_dir) / kBestCheckpointFileName).string();
      const Status saved = save_to(path);
      if (saved.ok()) {
        result->best_path = path;
        written = true;
      } else {
        spdlog::warn("{} not written: {}", kBestCheckpointFileName, saved.ToString());
      }
    }
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "Validation at %lld env steps: %.1f +- %.1f (min %.1f) over %d deterministic "
                  "episodes%s",
                  static_cast<long long>(env_steps), v.mean, v.stddev, v.min, o.validate_episodes,
                  best ? (written ? ", the best so far: best.bin" : ", the best so far") : "");
    out << buf << std::endl;
    return Status::Ok();
  };

  const Clock::time_point start = Clock::now();
  Clock::time_point last_progress = start;
  UpdateStats last_update;
  bool have_update = false;
  auto progress_line = [&](double steps_per_second) {
    char buf[320];
    std::snprintf(
        buf, sizeof(buf),
        "[%s] episodes %zu | steps %lld | mean100 %.1f | %s steps/s | policy %.4f "
        "value %.4f entropy %.3f kl %.4f",
        o.preset.c_str(), history.episodes().size(), static_cast<long long>(env_steps),
        history.MeanOfLast(100), FormatRate(steps_per_second).c_str(),
        have_update ? last_update.policy_loss : 0.0, have_update ? last_update.value_loss : 0.0,
        have_update ? last_update.entropy : 0.0, have_update ? last_update.approx_kl : 0.0);
    out << buf << std::endl;
  };

  std::unique_ptr<VectorEnv> env;
  VectorStep first;
  Status failure;  // a fatal error, returned after the final checkpoint
  int64_t iterations = 0;
  while (true) {
    result->wall_seconds = SecondsSince(start);
    if (stop != nullptr && stop->load()) {
      result->interrupted = true;
      break;
    }
    if (finished()) break;

    if (env == nullptr) {
      // (Re-)make the envs, backing off while the server is unreachable.
      double backoff = 0.1;
      const Clock::time_point first_attempt = Clock::now();
      bool announced = false;
      while (true) {
        Status s = envs->Make(o.env, algorithm->num_envs(), &env);
        if (s.ok()) {
          ResetArgs reset;
          reset.seed = ResetSeed(o.seed, generation);
          s = env->Reset(reset, &first);
        }
        if (s.ok()) break;
        env.reset();
        if (!IsRetryable(s)) {
          failure = s;
          break;
        }
        if (SecondsSince(first_attempt) > o.retry_timeout_seconds) {
          failure =
              Status::Unavailable("gave up making envs on " + envs->Describe() + " after " +
                                  std::to_string(o.retry_timeout_seconds) + " s: " + s.ToString());
          break;
        }
        if (!announced && generation == 0 && iterations == 0) {
          spdlog::warn("cannot make envs on {} ({}); retrying with backoff for up to {} s",
                       envs->Describe(), s.ToString(), o.retry_timeout_seconds);
        }
        announced = true;
        SleepUnlessStopped(backoff, stop);
        if (stop != nullptr && stop->load()) break;
        backoff = std::min(backoff * 2, 5.0);
      }
      if (!failure.ok()) break;
      if (env == nullptr) continue;  // stopped while backing off
      ++generation;
      algorithm->Begin(first);
    }

    double fraction = 0;
    if (max_steps > 0) fraction = static_cast<double>(env_steps) / static_cast<double>(max_steps);
    if (max_episodes > 0) {
      fraction = std::max(fraction, static_cast<double>(history.episodes().size()) /
                                        static_cast<double>(max_episodes));
    }
    algorithm->set_progress(fraction);

    IterationResult r;
    const Clock::time_point iteration_start = Clock::now();
    const Status s = algorithm->Iterate(env.get(), &r);
    if (!s.ok()) {
      env.reset();
      if (!IsRetryable(s)) {
        failure = s;
        break;
      }
      ++result->env_failures;
      if (metrics != nullptr) metrics->OnEnvFailure();
      spdlog::warn(
          "env failure on {} ({}): discarded the partial {} of {} env steps; re-making "
          "the envs with backoff",
          envs->Describe(), s.ToString(), article ? "episode" : "rollout", r.env_steps);
      continue;
    }
    ++iterations;
    const double iteration_seconds = SecondsSince(iteration_start);
    const double steps_per_second =
        iteration_seconds > 0 ? static_cast<double>(r.env_steps) / iteration_seconds : 0;
    const int64_t steps_before = env_steps;
    env_steps += r.env_steps;
    if (metrics != nullptr) metrics->OnIteration(r.env_steps, steps_per_second);
    for (const FinishedEpisode& e : r.episodes) {
      history.AddEpisode(steps_before + e.iteration_steps, e);
      const EpisodeRow& row = history.episodes().back();
      if (metrics != nullptr) metrics->OnEpisode(row.episode_return, row.mean100);
      if (log_every > 0 && row.episode % log_every == 0) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "Epoch: %lld, Reward: %.1f, Mean of last 100: %.1f",
                      static_cast<long long>(row.episode), row.episode_return, row.mean100);
        out << buf << std::endl;
      }
      if (!result->solved && solved_now()) {
        result->solved = true;
        result->solved_at_episode = row.episode;
        result->solved_at_env_steps = row.env_steps;
        result->solved_at_wall_seconds = previous_wall + SecondsSince(start);
        if (metrics != nullptr) metrics->OnSolved();
      }
    }
    if (r.updated) {
      ++updates;
      last_update = r.update;
      have_update = true;
      history.AddUpdate(env_steps, r.update);
      if (metrics != nullptr) metrics->OnUpdate(r.update);
    }
    if (select_steps > 0 && result->solved && !validation_off) {
      // From the solve on: at once, every validate_every updates, and at the very end. A
      // failed validation costs the run its score, not its training.
      const int64_t last = last_validation_attempt;  // -1: none yet
      if (last < 0 || updates - last >= o.validate_every || (finished() && last != updates)) {
        last_validation_attempt = updates;
        const Status v = validate();
        if (!v.ok() && IsRetryable(v)) {
          spdlog::warn("validation at {} env steps skipped ({}); the next one is due in {} updates",
                       env_steps, v.ToString(), o.validate_every);
        } else if (!v.ok()) {
          validation_off = true;
          spdlog::error("validation failed ({}); training goes on without validating{}",
                        v.ToString(),
                        result->best_path.empty() ? ", so no best.bin is written"
                                                  : "; best.bin keeps the best so far");
        }
      }
    }
    if (SecondsSince(last_progress) >= o.progress_every_seconds) {
      progress_line(steps_per_second);
      last_progress = Clock::now();
    }
    if (o.checkpoint_every > 0 && iterations % o.checkpoint_every == 0) {
      const Status saved = save();
      if (!saved.ok()) spdlog::warn("checkpoint not written: {}", saved.ToString());
    }
  }

  result->wall_seconds = SecondsSince(start);
  result->env_steps = env_steps;
  result->episodes = static_cast<int64_t>(history.episodes().size());
  result->updates = updates;
  result->mean100 = history.MeanOfLast(100);
  progress_line(result->wall_seconds > 0 ? static_cast<double>(env_steps) / result->wall_seconds
                                         : 0);
  const Status saved = save();
  if (!saved.ok()) {
    spdlog::error("final checkpoint not written: {}", saved.ToString());
    if (failure.ok()) failure = saved;
  }
  if (!o.output_dir.empty()) {
    const Status csv = history.WriteCsv(o.output_dir);
    if (!csv.ok()) spdlog::error("history not written: {}", csv.ToString());
    if (o.plot && csv.ok()) {
      const Status plot = PlotHistory(
          o.output_dir, "lander-train, " + o.preset + " preset, seed " + std::to_string(o.seed),
          o.solved_threshold);
      if (!plot.ok()) spdlog::warn("plot not drawn: {}", plot.ToString());
    }
  }
  if (result->interrupted) {
    spdlog::info("interrupted after {} env steps; checkpoint {}", env_steps,
                 result->checkpoint_path.empty() ? "not written (no output folder)"
                                                 : result->checkpoint_path);
  }
  return failure;
}

}  // namespace lander::trainer
