// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/vector_env.h"

namespace lander {

void VectorStep::Resize(int num_envs) {
  const size_t n = static_cast<size_t>(num_envs);
  observations.resize(n * kObservationSize);
  rewards.resize(n);
  terminated.resize(n);
  truncated.resize(n);
  has_final.resize(n);
  final_observations.resize(n * kObservationSize);
}

}  // namespace lander
