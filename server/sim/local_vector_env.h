// Copyright 2026 The Lunar Lander Service Authors.
//
// LocalVectorEnv: the VectorEnv interface in-process, its envs stepped in parallel on a
// WorkerPool (the same pool type and chunking the server uses, so in-process and remote
// figures compare like with like).
//
// Thread-safety: as VectorEnv (one caller at a time). The pool may be shared.

#ifndef LANDER_SIM_LOCAL_VECTOR_ENV_H_
#define LANDER_SIM_LOCAL_VECTOR_ENV_H_

#include <memory>

#include "server/sim/env_batch.h"
#include "server/sim/vector_env.h"
#include "server/sim/worker_pool.h"

namespace lander {

class LocalVectorEnv final : public VectorEnv {
 public:
  // `pool` may be null (step on the calling thread); otherwise it must outlive the env.
  static Status Create(const VectorEnvSpec& spec, WorkerPool* pool,
                       std::unique_ptr<LocalVectorEnv>* out);
  LocalVectorEnv(std::unique_ptr<EnvBatch> batch, WorkerPool* pool)
      : batch_(std::move(batch)), pool_(pool) {}

  const VectorEnvSpec& spec() const override { return batch_->spec(); }
  Status Reset(const ResetArgs& args, VectorStep* out) override;
  Status StepDiscrete(std::span<const int32_t> actions, VectorStep* out) override;
  Status StepContinuous(std::span<const float> actions, VectorStep* out) override;

 private:
  void Run(VectorStep* out, bool reset);

  std::unique_ptr<EnvBatch> batch_;
  WorkerPool* pool_;
};

// Envs per chunk below which splitting a batch across workers costs more than it saves.
inline constexpr int kMinEnvsPerChunk = 4;

}  // namespace lander

#endif  // LANDER_SIM_LOCAL_VECTOR_ENV_H_
