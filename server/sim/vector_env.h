// Copyright 2026 The Lunar Lander Service Authors.
//
// VectorEnv is the one environment interface of the project: N landers made together, reset
// and stepped together, with Gymnasium 1.x's autoreset modes. LocalVectorEnv implements it
// in-process; the client library's remote vector env implements it over a gRPC session, so
// trainers and benchmarks run unchanged against either.
//
// Layout: every per-env array is indexed by env; observations are row-major [num_envs x 8].
//
// Thread-safety: a VectorEnv is used by one thread at a time.

#ifndef LANDER_SIM_VECTOR_ENV_H_
#define LANDER_SIM_VECTOR_ENV_H_

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "server/sim/lunar_lander_spec.h"
#include "server/sim/status.h"

namespace lander {

// Gymnasium 1.x's gymnasium.vector.AutoresetMode.
enum class AutoresetMode : uint8_t {
  // The step after an env finished resets it (its action is ignored) and returns the new
  // first observation with reward 0, terminated = truncated = false.
  kNextStep = 0,
  // An env that finishes is reset in the same step: the step returns the new first
  // observation, the final step's reward and flags, and the final observation beside them.
  kSameStep = 1,
  // Envs are never reset implicitly; the caller resets finished envs with a mask. Stepping a
  // finished env is a FAILED_PRECONDITION.
  kDisabled = 2,
};

struct VectorEnvSpec {
  EnvOptions options;
  int num_envs = 1;
  AutoresetMode autoreset = AutoresetMode::kNextStep;
  // Seed of each env's first reset when that reset carries none (env i gets seed + i), also
  // when a masked reset leaves env i to a later one.
  std::optional<uint64_t> seed;
};

// How to reset. At most one of `seed` and `seeds` is set; empty `mask` means every env.
struct ResetArgs {
  std::optional<uint64_t> seed;  // env i is seeded with seed + i (Gymnasium's vector envs)
  std::vector<uint64_t> seeds;   // one seed per env
  std::vector<uint8_t> mask;     // 1 = reset this env (DISABLED mode's explicit resets)
};

// The results of one Reset or Step, reused across calls to avoid allocation.
struct VectorStep {
  std::vector<float> observations;  // num_envs * kObservationSize
  std::vector<double> rewards;      // num_envs
  std::vector<uint8_t> terminated;  // num_envs
  std::vector<uint8_t> truncated;   // num_envs
  // SAME_STEP only: has_final[i] = 1 where env i finished in this step; then
  // final_observations row i holds its last observation before the reset.
  std::vector<uint8_t> has_final;         // num_envs
  std::vector<float> final_observations;  // num_envs * kObservationSize

  void Resize(int num_envs);
  int num_envs() const { return static_cast<int>(rewards.size()); }
};

class VectorEnv {
 public:
  virtual ~VectorEnv() = default;

  virtual const VectorEnvSpec& spec() const = 0;
  int num_envs() const { return spec().num_envs; }

  // Resets the envs that args select. Rows of envs not reset keep their last observation,
  // with reward 0 and cleared flags.
  virtual Status Reset(const ResetArgs& args, VectorStep* out) = 0;

  // One action per env: `actions` holds num_envs ints (discrete) or num_envs * 2 floats
  // (continuous, [main, lateral] per env). INVALID_ARGUMENT on the wrong count or a bad
  // value (naming the env index); FAILED_PRECONDITION before the first reset, or in DISABLED
  // mode for a finished env. On error no env has been stepped.
  virtual Status StepDiscrete(std::span<const int32_t> actions, VectorStep* out) = 0;
  virtual Status StepContinuous(std::span<const float> actions, VectorStep* out) = 0;
};

}  // namespace lander

#endif  // LANDER_SIM_VECTOR_ENV_H_
