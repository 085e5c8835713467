// Copyright 2026 The Lunar Lander Service Authors.
//
// The in-process reference for the Python client's bit-identity test: runs a LocalVectorEnv
// (the simulator lander-server hosts, without gRPC) on the calling thread and prints every
// result exactly, so the test can compare the remote envs with it bit for bit.
//
// Usage: lander_local_trajectory NUM_ENVS SEED AUTORESET(next|same|disabled) CONTINUOUS(0|1)
// Then one line per step on stdin: NUM_ENVS ints (discrete) or 2 * NUM_ENVS floats. Prints
// one line for the reset and one per step: "obs ... | rewards ... | terminated ... |
// truncated ... | has_final ... | final ..." with floats as %.9g and doubles as %.17g
// (both round-trip exactly).

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "server/sim/local_vector_env.h"

namespace {

void Print(const lander::VectorStep& step) {
  const int n = step.num_envs();
  for (int i = 0; i < n * lander::kObservationSize; ++i) std::printf("%.9g ", step.observations[i]);
  std::printf("| ");
  for (int i = 0; i < n; ++i) std::printf("%.17g ", step.rewards[i]);
  std::printf("| ");
  for (int i = 0; i < n; ++i) std::printf("%d ", step.terminated[i]);
  std::printf("| ");
  for (int i = 0; i < n; ++i) std::printf("%d ", step.truncated[i]);
  std::printf("| ");
  for (int i = 0; i < n; ++i) std::printf("%d ", step.has_final[i]);
  std::printf("| ");
  for (int i = 0; i < n; ++i) {
    if (!step.has_final[i]) continue;
    for (int k = 0; k < lander::kObservationSize; ++k) {
      std::printf("%.9g ", step.final_observations[i * lander::kObservationSize + k]);
    }
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s NUM_ENVS SEED next|same|disabled CONTINUOUS(0|1)\n", argv[0]);
    return 2;
  }
  lander::VectorEnvSpec spec;
  spec.num_envs = std::atoi(argv[1]);
  const uint64_t seed = std::strtoull(argv[2], nullptr, 10);
  const std::string mode = argv[3];
  spec.autoreset = mode == "same"       ? lander::AutoresetMode::kSameStep
                   : mode == "disabled" ? lander::AutoresetMode::kDisabled
                                        : lander::AutoresetMode::kNextStep;
  spec.options.continuous = std::strcmp(argv[4], "1") == 0;
  std::unique_ptr<lander::LocalVectorEnv> env;
  if (lander::Status s = lander::LocalVectorEnv::Create(spec, nullptr, &env); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 2;
  }
  lander::VectorStep step;
  lander::ResetArgs reset;
  reset.seed = seed;
  if (lander::Status s = env->Reset(reset, &step); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  Print(step);
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream in(line);
    lander::Status s;
    if (spec.options.continuous) {
      std::vector<float> actions((std::istream_iterator<float>(in)), {});
      s = env->StepContinuous(actions, &step);
    } else {
      std::vector<int32_t> actions((std::istream_iterator<int32_t>(in)), {});
      s = env->StepDiscrete(actions, &step);
    }
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return 1;
    }
    Print(step);
  }
  return 0;
}
