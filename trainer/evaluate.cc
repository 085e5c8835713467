// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/evaluate.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "server/render/recording.h"
#include "trainer/checkpoint.h"
#include "trainer/policy.h"
#include "trainer/state_io.h"
#include "trainer/train.h"

namespace lander::trainer {

Status Evaluate(const EvalOptions& options, EnvFactory* envs, EvalResult* result) {
  *result = EvalResult();
  std::ostream& out = options.out != nullptr ? *options.out : std::cout;
  if (options.episodes < 1) return Status::InvalidArgument("--episodes must be >= 1");
  Checkpoint checkpoint;
  LANDER_RETURN_IF_ERROR(ReadCheckpoint(options.checkpoint, &checkpoint));
  TrainOptions settings;
  LANDER_RETURN_IF_ERROR(SettingsFromCheckpoint(checkpoint, &settings));
  PolicySpec spec;
  try {
    spec = checkpoint.header.at("policy").get<PolicySpec>();
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss("checkpoint " + options.checkpoint +
                            " has no usable network description: " + e.what());
  }
  ActorCritic agent(spec);
  LANDER_RETURN_IF_ERROR(RestoreAgent(checkpoint, &agent));

  std::unique_ptr<VectorEnv> env;
  LANDER_RETURN_IF_ERROR(envs->Make(settings.env, 1, &env));
  VectorStep step;
  ResetArgs reset;
  reset.seed = options.seed;
  LANDER_RETURN_IF_ERROR(env->Reset(reset, &step));
  std::unique_ptr<render::ReplayRecorder> recorder;
  if (!options.record.empty()) {
    LANDER_RETURN_IF_ERROR(render::ReplayRecorder::Open(
        options.record, settings.env, env->spec().autoreset, render::RecordingPolicy{}, &recorder));
    LANDER_RETURN_IF_ERROR(recorder->OnReset(options.seed, step.observations));
  }

  nn::Rng rng(options.seed);
  ActionBatch act;
  Matrix<float> raw, obs;
  for (int episode = 1; episode <= options.episodes; ++episode) {
    double total = 0;
    while (true) {
      raw = Eigen::Map<const Matrix<float>>(step.observations.data(), kObservationSize, 1);
      agent.PrepareObservations(raw, &obs);
      agent.Act(obs, nn::Mode::kEval, options.deterministic, /*with_value=*/false, &rng, &act);
      LANDER_RETURN_IF_ERROR(agent.continuous() ? env->StepContinuous(act.clipped, &step)
                                                : env->StepDiscrete(act.discrete, &step));
      if (recorder != nullptr) {
        LANDER_RETURN_IF_ERROR(agent.continuous()
                                   ? recorder->OnStepContinuous(act.clipped, step)
                                   : recorder->OnStepDiscrete(act.discrete[0], step));
      }
      total += step.rewards[0];
      // SAME_STEP autoreset: the next episode's first observation is already in `step`.
      if (step.terminated[0] || step.truncated[0]) break;
    }
    result->returns.push_back(total);
    char buf[96];
    std::snprintf(buf, sizeof(buf), "Test Episode %d, Total Reward: %.2f", episode, total);
    out << buf << std::endl;
  }
  if (recorder != nullptr) {
    LANDER_RETURN_IF_ERROR(recorder->Close());
    out << "Recorded " << recorder->episodes_recorded() << " episode(s), " << recorder->frames()
        << " frames, to " << options.record << std::endl;
  }
  const auto& r = result->returns;
  double sum = 0;
  for (double x : r) sum += x;
  result->mean = sum / static_cast<double>(r.size());
  double var = 0;
  for (double x : r) var += (x - result->mean) * (x - result->mean);
  result->stddev = std::sqrt(var / static_cast<double>(r.size()));
  result->min = *std::min_element(r.begin(), r.end());
  result->max = *std::max_element(r.begin(), r.end());
  const int solved = static_cast<int>(
      std::count_if(r.begin(), r.end(), [](double x) { return x >= kRewardThreshold; }));
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "Mean reward over %d %s episodes: %.2f +- %.2f (min %.2f, max %.2f, %d of %d >= "
                "%.0f)",
                options.episodes, options.deterministic ? "deterministic" : "stochastic",
                result->mean, result->stddev, result->min, result->max, solved, options.episodes,
                kRewardThreshold);
  out << buf << std::endl;
  return Status::Ok();
}

}  // namespace lander::trainer
