// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/env_batch.h"

#include <cmath>
#include <string>

namespace lander {
namespace {

std::string EnvName(int i) { return "env " + std::to_string(i); }

}  // namespace

EnvBatch::EnvBatch(const VectorEnvSpec& spec)
    : spec_(spec),
      needs_reset_(spec.num_envs, 0),
      episode_return_(spec.num_envs, 0.0),
      episode_length_(spec.num_envs, 0),
      last_obs_(spec.num_envs),
      began_(spec.num_envs, 0) {
  envs_.reserve(spec.num_envs);
  for (int i = 0; i < spec.num_envs; ++i) {
    envs_.push_back(std::make_unique<LunarLander>(spec.options));
  }
}

Status EnvBatch::Create(const VectorEnvSpec& spec, std::unique_ptr<EnvBatch>* out) {
  if (spec.num_envs < 1) {
    return Status::InvalidArgument("num_envs = " + std::to_string(spec.num_envs) +
                                   " must be at least 1");
  }
  LANDER_RETURN_IF_ERROR(ValidateOptions(spec.options));
  *out = std::make_unique<EnvBatch>(spec);
  return Status::Ok();
}

Status EnvBatch::PrepareReset(const ResetArgs& args) {
  const size_t n = static_cast<size_t>(num_envs());
  if (args.seed.has_value() && !args.seeds.empty()) {
    return Status::InvalidArgument(
        "give either one seed (env i gets seed + i) or one seed per "
        "env, not both");
  }
  if (!args.seeds.empty() && args.seeds.size() != n) {
    return Status::InvalidArgument("got " + std::to_string(args.seeds.size()) +
                                   " seeds for a vector of " + std::to_string(n) +
                                   " envs: send exactly one per env, or a single seed");
  }
  if (!args.mask.empty() && args.mask.size() != n) {
    return Status::InvalidArgument("got a reset mask of " + std::to_string(args.mask.size()) +
                                   " flags for a vector of " + std::to_string(n) +
                                   " envs: send one flag per env, or none to reset all");
  }
  reset_args_ = args;
  return Status::Ok();
}

void EnvBatch::ResetRange(int begin, int end, VectorStep* out) {
  for (int i = begin; i < end; ++i) {
    if (reset_args_.mask.empty() || reset_args_.mask[i] != 0) {
      std::optional<uint64_t> seed;
      if (reset_args_.seed.has_value()) seed = *reset_args_.seed + static_cast<uint64_t>(i);
      if (!reset_args_.seeds.empty()) seed = reset_args_.seeds[i];
      // The spec's seed belongs to each env's own first reset, which need not be the
      // vector's first one: a masked reset may leave some envs for later.
      if (!seed.has_value() && !envs_[i]->has_reset() && spec_.seed.has_value()) {
        seed = *spec_.seed + static_cast<uint64_t>(i);
      }
      BeginEpisode(i, envs_[i]->Reset(seed));
    } else {
      began_[i] = 0;
    }
    WriteObservation(last_obs_[i], &out->observations[static_cast<size_t>(i) * kObservationSize]);
    out->rewards[i] = 0.0;
    out->terminated[i] = 0;
    out->truncated[i] = 0;
    out->has_final[i] = 0;
  }
}

Status EnvBatch::PrepareStepDiscrete(std::span<const int32_t> actions) {
  if (spec_.options.continuous) {
    return Status::InvalidArgument("this vector is continuous: send " +
                                   std::to_string(num_envs() * kContinuousActionSize) +
                                   " continuous actions ([main, lateral] per env), not discrete "
                                   "ones");
  }
  if (actions.size() != static_cast<size_t>(num_envs())) {
    return Status::InvalidArgument("got " + std::to_string(actions.size()) +
                                   " discrete actions for a vector of " +
                                   std::to_string(num_envs()) + " envs: send exactly one per env");
  }
  for (int i = 0; i < num_envs(); ++i) {
    if (actions[i] < 0 || actions[i] >= kNumDiscreteActions) {
      return Status::InvalidArgument("action of " + EnvName(i) + " is " +
                                     std::to_string(actions[i]) +
                                     ", outside the discrete action space 0..3");
    }
  }
  LANDER_RETURN_IF_ERROR(CheckSteppable());
  discrete_actions_ = actions;
  return Status::Ok();
}

Status EnvBatch::PrepareStepContinuous(std::span<const float> actions) {
  if (!spec_.options.continuous) {
    return Status::InvalidArgument("this vector is discrete: send " + std::to_string(num_envs()) +
                                   " discrete actions in 0..3, not continuous ones");
  }
  const size_t want = static_cast<size_t>(num_envs()) * kContinuousActionSize;
  if (actions.size() != want) {
    return Status::InvalidArgument("got " + std::to_string(actions.size()) +
                                   " continuous action values for a vector of " +
                                   std::to_string(num_envs()) + " envs: send " +
                                   std::to_string(want) + " ([main, lateral] per env)");
  }
  for (size_t k = 0; k < actions.size(); ++k) {
    if (!std::isfinite(actions[k])) {
      return Status::InvalidArgument(
          "action of " + EnvName(static_cast<int>(k / kContinuousActionSize)) + " has a " +
          (k % 2 == 0 ? "main" : "lateral") +
          " value that is not finite; send values in [-1, 1] (finite values outside are clipped)");
    }
  }
  LANDER_RETURN_IF_ERROR(CheckSteppable());
  continuous_actions_ = actions;
  return Status::Ok();
}

Status EnvBatch::CheckSteppable() const {
  for (int i = 0; i < num_envs(); ++i) {
    if (!envs_[i]->has_reset()) {
      return Status::FailedPrecondition(EnvName(i) +
                                        " has not been reset yet: call Reset before Step");
    }
    if (spec_.autoreset == AutoresetMode::kDisabled && needs_reset_[i]) {
      return Status::FailedPrecondition(
          EnvName(i) +
          " has finished its episode and autoreset is DISABLED: reset it (with a "
          "mask selecting it) before stepping again");
    }
  }
  return Status::Ok();
}

void EnvBatch::StepRange(int begin, int end, VectorStep* out, std::vector<EpisodeEnd>* ends) {
  for (int i = begin; i < end; ++i) StepOne(i, out, ends);
}

void EnvBatch::StepOne(int i, VectorStep* out, std::vector<EpisodeEnd>* ends) {
  float* obs_row = &out->observations[static_cast<size_t>(i) * kObservationSize];
  out->has_final[i] = 0;
  if (ends != nullptr) (*ends)[i] = EpisodeEnd{};

  LunarLander& env = *envs_[i];
  began_[i] = 0;
  if (spec_.autoreset == AutoresetMode::kNextStep && needs_reset_[i]) {
    // Gymnasium's NEXT_STEP: this step only resets; the action is ignored.
    BeginEpisode(i, env.Reset(std::nullopt));
    WriteObservation(last_obs_[i], obs_row);
    out->rewards[i] = 0.0;
    out->terminated[i] = 0;
    out->truncated[i] = 0;
    return;
  }

  StepResult result;
  // Prepare* validated the actions, so these cannot fail.
  if (spec_.options.continuous) {
    (void)env.StepContinuous(continuous_actions_[2 * i], continuous_actions_[2 * i + 1], &result);
  } else {
    (void)env.StepDiscrete(discrete_actions_[i], &result);
  }
  episode_return_[i] += result.reward;
  ++episode_length_[i];
  out->rewards[i] = result.reward;
  out->terminated[i] = result.terminated;
  out->truncated[i] = result.truncated;
  last_obs_[i] = result.observation;

  if (!(result.terminated || result.truncated)) {
    WriteObservation(result.observation, obs_row);
    return;
  }
  if (ends != nullptr) {
    EpisodeOutcome outcome = env.last_outcome();
    (*ends)[i] = EpisodeEnd{outcome, episode_return_[i], episode_length_[i]};
  }
  if (spec_.autoreset == AutoresetMode::kSameStep) {
    out->has_final[i] = 1;
    WriteObservation(result.observation,
                     &out->final_observations[static_cast<size_t>(i) * kObservationSize]);
    BeginEpisode(i, env.Reset(std::nullopt));
    WriteObservation(last_obs_[i], obs_row);
  } else {
    needs_reset_[i] = 1;
    WriteObservation(result.observation, obs_row);
  }
}

void EnvBatch::BeginEpisode(int i, const Observation& first) {
  last_obs_[i] = first;
  needs_reset_[i] = 0;
  episode_return_[i] = 0.0;
  episode_length_[i] = 0;
  began_[i] = 1;
}

void EnvBatch::ReplayStep(int i, const ReplayLog& log, size_t t, StepResult* out) {
  // The same calls, with the same float-to-double conversions, as StepOne makes.
  if (spec_.options.continuous) {
    (void)envs_[i]->StepContinuous(log.continuous[2 * t], log.continuous[2 * t + 1], out);
  } else {
    (void)envs_[i]->StepDiscrete(log.discrete[t], out);
  }
}

Status EnvBatch::ReplayEnv(int i, const Pcg64State& start, const ReplayLog& log,
                           Observation* reached) {
  BeginEpisode(i, envs_[i]->ResetFrom(start));
  const size_t steps = spec_.options.continuous ? log.continuous.size() / kContinuousActionSize
                                                : log.discrete.size();
  for (size_t t = 0; t < steps; ++t) {
    if (needs_reset_[i]) {
      return Status::FailedPrecondition(EnvName(i) + "'s episode ended after " + std::to_string(t) +
                                        " of its " + std::to_string(steps) + " replayed actions");
    }
    StepResult result;
    ReplayStep(i, log, t, &result);
    episode_return_[i] += result.reward;
    ++episode_length_[i];
    last_obs_[i] = result.observation;
    if (result.terminated || result.truncated) needs_reset_[i] = 1;
  }
  if (needs_reset_[i] && spec_.autoreset == AutoresetMode::kSameStep) {
    return Status::FailedPrecondition(EnvName(i) +
                                      "'s episode ended at its last replayed action, which in "
                                      "SAME_STEP mode would have begun a new episode");
  }
  *reached = last_obs_[i];
  return Status::Ok();
}

void EnvBatch::WriteObservation(const Observation& obs, float* row) const {
  for (int k = 0; k < kObservationSize; ++k) row[k] = obs[k];
}

}  // namespace lander
