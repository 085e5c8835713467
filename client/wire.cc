// Copyright 2026 The Lunar Lander Service Authors.

#include "client/wire.h"

#include <algorithm>
#include <string>

namespace lander::wire {
namespace {

Status ShapeError(const char* what, int got, int want) {
  return Status::Internal("server reply has " + std::to_string(got) + " " + what + ", expected " +
                          std::to_string(want) +
                          "; client and server disagree on the lander.v1 contract");
}

template <typename From, typename To>
void CopyInto(const google::protobuf::RepeatedField<From>& from, std::vector<To>* to) {
  std::copy(from.begin(), from.end(), to->begin());
}

}  // namespace

void ToProto(const EnvOptions& options, v1::EnvOptions* out) {
  out->set_continuous(options.continuous);
  out->set_gravity(options.gravity);
  out->set_enable_wind(options.enable_wind);
  out->set_wind_power(options.wind_power);
  out->set_turbulence_power(options.turbulence_power);
  out->set_render(options.render);
  out->set_max_episode_steps(options.max_episode_steps);
}

v1::AutoresetMode ToProto(AutoresetMode mode) {
  switch (mode) {
    case AutoresetMode::kNextStep:
      return v1::AUTORESET_MODE_NEXT_STEP;
    case AutoresetMode::kSameStep:
      return v1::AUTORESET_MODE_SAME_STEP;
    case AutoresetMode::kDisabled:
      return v1::AUTORESET_MODE_DISABLED;
  }
  return v1::AUTORESET_MODE_NEXT_STEP;
}

void ToProto(const VectorEnvSpec& spec, v1::MakeRequest* out) {
  ToProto(spec.options, out->mutable_options());
  out->set_num_envs(spec.num_envs);
  out->set_autoreset_mode(ToProto(spec.autoreset));
  if (spec.seed.has_value()) out->set_seed(*spec.seed);
}

void ToProto(uint64_t vector_id, const ResetArgs& args, v1::ResetRequest* out) {
  out->Clear();
  out->set_vector_id(vector_id);
  if (args.seed.has_value()) out->set_seed(*args.seed);
  out->mutable_seeds()->Add(args.seeds.begin(), args.seeds.end());
  for (uint8_t m : args.mask) out->add_mask(m != 0);
}

void SetDiscreteActions(std::span<const int32_t> actions, v1::StepRequest* out) {
  out->clear_continuous_actions();
  out->mutable_discrete_actions()->Assign(actions.begin(), actions.end());
}

void SetContinuousActions(std::span<const float> actions, v1::StepRequest* out) {
  out->clear_discrete_actions();
  out->mutable_continuous_actions()->Assign(actions.begin(), actions.end());
}

Status FromProto(const v1::ResetResponse& reply, int num_envs, VectorStep* out) {
  if (reply.observations_size() != num_envs * kObservationSize) {
    return ShapeError("observation floats", reply.observations_size(), num_envs * kObservationSize);
  }
  out->Resize(num_envs);
  CopyInto(reply.observations(), &out->observations);
  std::fill(out->rewards.begin(), out->rewards.end(), 0.0);
  std::fill(out->terminated.begin(), out->terminated.end(), 0);
  std::fill(out->truncated.begin(), out->truncated.end(), 0);
  std::fill(out->has_final.begin(), out->has_final.end(), 0);
  return Status::Ok();
}

Status FromProto(const v1::StepResponse& reply, int num_envs, VectorStep* out) {
  if (reply.observations_size() != num_envs * kObservationSize) {
    return ShapeError("observation floats", reply.observations_size(), num_envs * kObservationSize);
  }
  if (reply.rewards_size() != num_envs) {
    return ShapeError("rewards", reply.rewards_size(), num_envs);
  }
  if (reply.terminated_size() != num_envs || reply.truncated_size() != num_envs) {
    return ShapeError("terminated/truncated flags",
                      std::min(reply.terminated_size(), reply.truncated_size()), num_envs);
  }
  const bool has_finals = reply.has_final_observation_size() > 0;
  if (has_finals && reply.has_final_observation_size() != num_envs) {
    return ShapeError("final-observation flags", reply.has_final_observation_size(), num_envs);
  }
  out->Resize(num_envs);
  CopyInto(reply.observations(), &out->observations);
  CopyInto(reply.rewards(), &out->rewards);
  CopyInto(reply.terminated(), &out->terminated);
  CopyInto(reply.truncated(), &out->truncated);
  if (!has_finals) {
    std::fill(out->has_final.begin(), out->has_final.end(), 0);
    if (!reply.final_observations().empty()) {
      return ShapeError("final observation floats without flags", reply.final_observations_size(),
                        0);
    }
    return Status::Ok();
  }
  CopyInto(reply.has_final_observation(), &out->has_final);
  const int finished =
      static_cast<int>(std::count(out->has_final.begin(), out->has_final.end(), 1));
  if (reply.final_observations_size() != finished * kObservationSize) {
    return ShapeError("final observation floats", reply.final_observations_size(),
                      finished * kObservationSize);
  }
  const float* packed = reply.final_observations().data();
  for (int i = 0; i < num_envs; ++i) {
    if (out->has_final[i] == 0) continue;
    std::copy(packed, packed + kObservationSize,
              out->final_observations.begin() + static_cast<ptrdiff_t>(i) * kObservationSize);
    packed += kObservationSize;
  }
  return Status::Ok();
}

Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return Status::Ok();
  return Status(static_cast<StatusCode>(status.error_code()), status.error_message());
}

Status FromProto(const v1::Error& error) {
  const int code = error.code();
  if (code <= 0 || code > static_cast<int>(StatusCode::kUnauthenticated)) {
    return Status(StatusCode::kUnknown,
                  "server reported error code " + std::to_string(code) + ": " + error.message());
  }
  return Status(static_cast<StatusCode>(code), error.message());
}

}  // namespace lander::wire
