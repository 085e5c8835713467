// Copyright 2026 The Lunar Lander Service Authors.

#include "server/proto_convert.h"

#include <cstring>
#include <string>

#include "server/resume.h"

namespace lander::server {
namespace {

template <typename T, typename U>
void CopyInto(const std::vector<U>& from, google::protobuf::RepeatedField<T>* to) {
  to->Resize(static_cast<int>(from.size()), T{});
  T* data = to->mutable_data();
  for (size_t i = 0; i < from.size(); ++i) data[i] = static_cast<T>(from[i]);
}

void CopyFloats(const float* from, size_t n, google::protobuf::RepeatedField<float>* to) {
  to->Resize(static_cast<int>(n), 0.0f);
  if (n > 0) std::memcpy(to->mutable_data(), from, n * sizeof(float));
}

void FillBox(const float* low, const float* high, int n, v1::BoxSpace* box) {
  box->clear_shape();
  box->add_shape(n);
  box->mutable_low()->Assign(low, low + n);
  box->mutable_high()->Assign(high, high + n);
}

}  // namespace

grpc::Status ToGrpcStatus(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), status.message());
}

Status ToVectorEnvSpec(const v1::MakeRequest& request, VectorEnvSpec* spec) {
  const v1::EnvOptions& in = request.options();
  EnvOptions& options = spec->options;
  options = EnvOptions{};
  options.continuous = in.continuous();
  if (in.has_gravity()) options.gravity = in.gravity();
  options.enable_wind = in.enable_wind();
  if (in.has_wind_power()) options.wind_power = in.wind_power();
  if (in.has_turbulence_power()) options.turbulence_power = in.turbulence_power();
  options.render = in.render();
  if (in.has_max_episode_steps()) options.max_episode_steps = in.max_episode_steps();
  LANDER_RETURN_IF_ERROR(ValidateOptions(options));

  switch (request.autoreset_mode()) {
    case v1::AUTORESET_MODE_NEXT_STEP:
      spec->autoreset = AutoresetMode::kNextStep;
      break;
    case v1::AUTORESET_MODE_SAME_STEP:
      spec->autoreset = AutoresetMode::kSameStep;
      break;
    case v1::AUTORESET_MODE_DISABLED:
      spec->autoreset = AutoresetMode::kDisabled;
      break;
    default:
      return Status::InvalidArgument(
          "autoreset_mode = " + std::to_string(static_cast<int>(request.autoreset_mode())) +
          " is not a known mode: use NEXT_STEP (0), SAME_STEP (1) or DISABLED (2)");
  }
  spec->num_envs = request.num_envs();
  spec->seed.reset();
  if (request.has_seed()) spec->seed = request.seed();
  return Status::Ok();
}

Status ToResetArgs(const v1::ResetRequest& request, ResetArgs* args) {
  if (request.has_seed() && request.seeds_size() > 0) {
    return Status::InvalidArgument(
        "give either `seed` (env i gets seed + i) or `seeds` (one per env), not both");
  }
  args->seed.reset();
  if (request.has_seed()) args->seed = request.seed();
  args->seeds.assign(request.seeds().begin(), request.seeds().end());
  args->mask.resize(request.mask_size());
  for (int i = 0; i < request.mask_size(); ++i) args->mask[i] = request.mask(i) ? 1 : 0;
  return Status::Ok();
}

void ToResetResponse(const VectorStep& result, v1::ResetResponse* response) {
  CopyFloats(result.observations.data(), result.observations.size(),
             response->mutable_observations());
}

void ToStepResponse(const VectorStep& result, AutoresetMode mode, v1::StepResponse* response) {
  CopyFloats(result.observations.data(), result.observations.size(),
             response->mutable_observations());
  response->mutable_rewards()->Assign(result.rewards.begin(), result.rewards.end());
  CopyInto(result.terminated, response->mutable_terminated());
  CopyInto(result.truncated, response->mutable_truncated());
  if (mode != AutoresetMode::kSameStep) {
    response->clear_has_final_observation();
    response->clear_final_observations();
    return;
  }
  CopyInto(result.has_final, response->mutable_has_final_observation());
  // Only the rows of envs that finished, in env order.
  auto* finals = response->mutable_final_observations();
  finals->Clear();
  const int n = result.num_envs();
  for (int i = 0; i < n; ++i) {
    if (result.has_final[i] == 0) continue;
    const float* row = &result.final_observations[static_cast<size_t>(i) * kObservationSize];
    finals->Add(row, row + kObservationSize);
  }
}

void FillSpec(const ServerLimits& limits, v1::Spec* spec) {
  spec->set_server_version(std::string(kServerVersion));
  spec->set_env_id("LunarLander-v3");
  FillBox(kObservationLow.data(), kObservationHigh.data(), kObservationSize,
          spec->mutable_observation_space());
  spec->set_discrete_actions(kNumDiscreteActions);
  const float low[kContinuousActionSize] = {-1.0f, -1.0f};
  const float high[kContinuousActionSize] = {1.0f, 1.0f};
  FillBox(low, high, kContinuousActionSize, spec->mutable_continuous_action_space());
  spec->clear_capabilities();
  for (const char* c : {"session", "continuous", "wind", "autoreset_next_step",
                        "autoreset_same_step", "autoreset_disabled", "reset_mask", "per_env_seeds",
                        "lease", "render_png", "render_rgb", "resume"}) {
    spec->add_capabilities(c);
  }
  spec->set_max_envs_per_vector(limits.max_envs_per_vector);
  spec->set_max_envs_per_client(limits.max_envs_per_client);
  spec->set_max_envs_total(limits.max_envs_total);
  spec->set_lease_timeout_seconds(limits.lease_timeout_seconds > 0 ? limits.lease_timeout_seconds
                                                                   : 0.0);
  spec->set_reward_threshold(kRewardThreshold);
  spec->set_default_max_episode_steps(EnvOptions{}.max_episode_steps);
  spec->set_build_id(BuildId());
}

}  // namespace lander::server
