// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/local_vector_env.h"

namespace lander {

Status LocalVectorEnv::Create(const VectorEnvSpec& spec, WorkerPool* pool,
                              std::unique_ptr<LocalVectorEnv>* out) {
  std::unique_ptr<EnvBatch> batch;
  LANDER_RETURN_IF_ERROR(EnvBatch::Create(spec, &batch));
  *out = std::make_unique<LocalVectorEnv>(std::move(batch), pool);
  return Status::Ok();
}

Status LocalVectorEnv::Reset(const ResetArgs& args, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(batch_->PrepareReset(args));
  Run(out, /*reset=*/true);
  return Status::Ok();
}

Status LocalVectorEnv::StepDiscrete(std::span<const int32_t> actions, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(batch_->PrepareStepDiscrete(actions));
  Run(out, /*reset=*/false);
  return Status::Ok();
}

Status LocalVectorEnv::StepContinuous(std::span<const float> actions, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(batch_->PrepareStepContinuous(actions));
  Run(out, /*reset=*/false);
  return Status::Ok();
}

void LocalVectorEnv::Run(VectorStep* out, bool reset) {
  if (out->num_envs() != num_envs()) out->Resize(num_envs());
  auto body = [this, out, reset](int begin, int end) {
    if (reset) {
      batch_->ResetRange(begin, end, out);
    } else {
      batch_->StepRange(begin, end, out, nullptr);
    }
  };
  if (pool_ == nullptr) {
    body(0, num_envs());
  } else {
    pool_->RunParallel(num_envs(), kMinEnvsPerChunk, body);
  }
}

}  // namespace lander
