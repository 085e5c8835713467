// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "server/render/recording.h"
#include "trainer/checkpoint.h"
#include "trainer/policy.h"
#include "trainer/state_io.h"
#include "trainer/train.h"

namespace lander::trainer {

namespace {

// --temperature, or else the checkpoint's; an out-of-range one is the flag's fault
// (INVALID_ARGUMENT) or the checkpoint's (DATA_LOSS), whichever it came from.
Status EvalActionChoice(const EvalOptions& options, const TrainOptions& settings,
                        ActionChoice* choice) {
  *choice = {.deterministic = options.deterministic,
             .temperature = options.temperature > 0 ? options.temperature
                                                    : CheckpointEvalTemperature(settings)};
  if (!(choice->temperature >= kMinTemperature && choice->temperature <= kMaxTemperature)) {
    char range[64];
    std::snprintf(range, sizeof(range), "%g outside [%g, %g]", choice->temperature, kMinTemperature,
                  kMaxTemperature);
    if (options.temperature > 0)
      return Status::InvalidArgument(std::string("temperature ") + range);
    return Status::DataLoss("checkpoint " + options.checkpoint + " has an eval temperature " +
                            range + "; give eval --temperature");
  }
  return Status::Ok();
}

// The first reset, which the recorder (if --record) must see to replay the episodes.
Status ResetAndRecord(const EvalOptions& options, const TrainOptions& settings, VectorEnv* env,
                      VectorStep* step, std::unique_ptr<render::ReplayRecorder>* recorder) {
  ResetArgs reset;
  reset.seed = options.seed;
  LANDER_RETURN_IF_ERROR(env->Reset(reset, step));
  if (options.record.empty()) return Status::Ok();
  LANDER_RETURN_IF_ERROR(render::ReplayRecorder::Open(
      options.record, settings.env, env->spec().autoreset, render::RecordingPolicy{}, recorder));
  return (*recorder)->OnReset(options.seed, step->observations);
}

// Plays the agent on env 0 episode after episode. The sampling stream and the buffers live
// for the whole run: one stream makes later episodes carry on the seed's, and reused
// buffers keep steps after the first from allocating.
class EvalPlayer {
 public:
  EvalPlayer(ActorCritic* agent, const ActionChoice& choice, uint64_t seed, VectorEnv* env,
             render::ReplayRecorder* recorder)
      : agent_(agent), choice_(choice), env_(env), recorder_(recorder), rng_(seed) {}

  // Steps from the observation in `step` to the end of its episode; the episode's return.
  Status PlayEpisode(VectorStep* step, double* episode_return) {
    double total = 0;
    while (true) {
      raw_ = Eigen::Map<const Matrix<float>>(step->observations.data(), kObservationSize, 1);
      agent_->PrepareObservations(raw_, &obs_);
      agent_->Act(obs_, nn::Mode::kEval, choice_, /*with_value=*/false, &rng_, &act_);
      LANDER_RETURN_IF_ERROR(agent_->continuous() ? env_->StepContinuous(act_.env_actions, step)
                                                  : env_->StepDiscrete(act_.discrete, step));
      if (recorder_ != nullptr) {
        LANDER_RETURN_IF_ERROR(agent_->continuous()
                                   ? recorder_->OnStepContinuous(act_.env_actions, *step)
                                   : recorder_->OnStepDiscrete(act_.discrete[0], *step));
      }
      total += step->rewards[0];
      // SAME_STEP autoreset: the next episode's first observation is already in `step`.
      if (step->terminated[0] || step->truncated[0]) break;
    }
    *episode_return = total;
    return Status::Ok();
  }

 private:
  ActorCritic* const agent_;
  const ActionChoice choice_;
  VectorEnv* const env_;
  render::ReplayRecorder* const recorder_;
  nn::Rng rng_;
  ActionBatch act_;
  Matrix<float> raw_, obs_;
};

void PrintEpisodeReturn(int episode, double total, std::ostream& out) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "Test Episode %d, Total Reward: %.2f", episode, total);
  out << buf << std::endl;
}

}  // namespace

ReturnStats SummarizeReturns(const std::vector<double>& returns) {
  ReturnStats s;
  double sum = 0;
  for (double x : returns) sum += x;
  s.mean = sum / static_cast<double>(returns.size());
  double var = 0;
  for (double x : returns) var += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(var / static_cast<double>(returns.size()));
  s.min = *std::min_element(returns.begin(), returns.end());
  s.max = *std::max_element(returns.begin(), returns.end());
  return s;
}

std::string EvalSummaryLine(const std::vector<double>& returns, const ActionChoice& choice) {
  const ReturnStats s = SummarizeReturns(returns);
  const auto landed =
      std::count_if(returns.begin(), returns.end(), [](double x) { return x >= kRewardThreshold; });
  char temperature[40] = "";
  if (!choice.deterministic && choice.temperature != 1) {
    std::snprintf(temperature, sizeof(temperature), " (temperature %g)", choice.temperature);
  }
  char buf[240];
  std::snprintf(buf, sizeof(buf),
                "Mean reward over %zu %s episodes%s: %.2f +- %.2f (min %.2f, max %.2f, %td of %zu "
                ">= %.0f)",
                returns.size(), choice.deterministic ? "deterministic" : "stochastic", temperature,
                s.mean, s.stddev, s.min, s.max, landed, returns.size(), kRewardThreshold);
  return buf;
}

double CheckpointEvalTemperature(const TrainOptions& settings) {
  return settings.preset == kPresetFast ? settings.fast.eval_temperature : 1.0;
}

Status LoadAgent(const Checkpoint& checkpoint, const std::string& path,
                 std::unique_ptr<ActorCritic>* agent) {
  PolicySpec spec;
  try {
    spec = checkpoint.header.at("policy").get<PolicySpec>();
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss("checkpoint " + path +
                            " has no usable network description: " + e.what());
  }
  if (const Status valid = ValidatePolicySpec(spec); !valid.ok()) {
    return Status::DataLoss("checkpoint " + path +
                            " describes networks that cannot be built: " + valid.message());
  }
  auto loaded = std::make_unique<ActorCritic>(spec);
  try {
    LANDER_RETURN_IF_ERROR(RestoreAgent(checkpoint, loaded.get()));
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss("checkpoint " + path +
                            ": its network state does not read back: " + e.what());
  }
  *agent = std::move(loaded);
  return Status::Ok();
}

Status Evaluate(const EvalOptions& options, EnvFactory* envs, EvalResult* result) {
  *result = EvalResult();
  std::ostream& out = options.out != nullptr ? *options.out : std::cout;
  if (options.episodes < 1) return Status::InvalidArgument("--episodes must be >= 1");
  Checkpoint checkpoint;
  LANDER_RETURN_IF_ERROR(ReadCheckpoint(options.checkpoint, &checkpoint));
  TrainOptions settings;
  LANDER_RETURN_IF_ERROR(SettingsFromCheckpoint(checkpoint, &settings));
  std::unique_ptr<ActorCritic> agent;
  LANDER_RETURN_IF_ERROR(LoadAgent(checkpoint, options.checkpoint, &agent));
  ActionChoice choice;
  LANDER_RETURN_IF_ERROR(EvalActionChoice(options, settings, &choice));

  std::unique_ptr<VectorEnv> env;
  LANDER_RETURN_IF_ERROR(envs->Make(settings.env, 1, &env));
  VectorStep step;
  std::unique_ptr<render::ReplayRecorder> recorder;
  LANDER_RETURN_IF_ERROR(ResetAndRecord(options, settings, env.get(), &step, &recorder));

  EvalPlayer player(agent.get(), choice, options.seed, env.get(), recorder.get());
  for (int episode = 1; episode <= options.episodes; ++episode) {
    double total = 0;
    LANDER_RETURN_IF_ERROR(player.PlayEpisode(&step, &total));
    result->returns.push_back(total);
    if (!options.summary_only) PrintEpisodeReturn(episode, total, out);
  }
  if (recorder != nullptr) {
    LANDER_RETURN_IF_ERROR(recorder->Close());
    out << "Recorded " << recorder->episodes_recorded() << " episode(s), " << recorder->frames()
        << " frames, to " << options.record << std::endl;
  }
  static_cast<ReturnStats&>(*result) = SummarizeReturns(result->returns);
  out << EvalSummaryLine(result->returns, choice) << std::endl;
  return Status::Ok();
}

Status Validate(ActorCritic& agent, uint64_t seed, bool deterministic, int episodes, VectorEnv* env,
                ValidationResult* result) {
  *result = ValidationResult();
  const int n = env->num_envs();
  VectorStep step;
  ResetArgs reset;
  reset.seed = seed;
  LANDER_RETURN_IF_ERROR(env->Reset(reset, &step));
  std::vector<std::vector<double>> returns_of(n);  // per env, in the order they finished
  std::vector<double> running(n, 0.0);
  std::vector<int> left(n);  // episodes env e still has to finish
  for (int e = 0; e < n; ++e) left[e] = episodes / n + (e < episodes % n ? 1 : 0);
  int remaining = episodes;
  nn::Rng rng(seed);  // the same sampling noise for every validation; unused if deterministic
  ActionBatch act;
  Matrix<float> obs;
  while (remaining > 0) {
    agent.PrepareObservations(
        Eigen::Map<const Matrix<float>>(step.observations.data(), kObservationSize, n), &obs);
    agent.Act(obs, nn::Mode::kEval, {.deterministic = deterministic}, /*with_value=*/false, &rng,
              &act);
    LANDER_RETURN_IF_ERROR(agent.continuous() ? env->StepContinuous(act.env_actions, &step)
                                              : env->StepDiscrete(act.discrete, &step));
    result->env_steps += n;
    for (int e = 0; e < n; ++e) {
      if (left[e] == 0) continue;
      running[e] += step.rewards[e];
      if (step.terminated[e] || step.truncated[e]) {
        returns_of[e].push_back(running[e]);
        running[e] = 0;
        --left[e];
        --remaining;
      }
    }
  }
  std::vector<double> returns;  // env by env: one fixed order (with one episode each, env order)
  returns.reserve(episodes);
  for (const std::vector<double>& r : returns_of) returns.insert(returns.end(), r.begin(), r.end());
  static_cast<ReturnStats&>(*result) = SummarizeReturns(returns);
  result->landed = static_cast<int>(std::count_if(returns.begin(), returns.end(),
                                                  [](double x) { return x >= kRewardThreshold; }));
  return Status::Ok();
}

}  // namespace lander::trainer
