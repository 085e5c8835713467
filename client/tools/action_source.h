// Copyright 2026 The Lunar Lander Service Authors.
//
// ActionSource: random actions for benchmarks and load runs (lander-client bench, load).
// Thread-safety: one thread at a time.

#ifndef LANDER_CLIENT_TOOLS_ACTION_SOURCE_H_
#define LANDER_CLIENT_TOOLS_ACTION_SOURCE_H_

#include <cstdint>
#include <span>
#include <vector>

#include "server/sim/lunar_lander_spec.h"

namespace lander {

// A cheap deterministic action stream (xorshift64*), so remote and in-process runs step the
// same kind of episodes and action generation costs next to nothing.
class ActionSource {
 public:
  ActionSource(uint64_t seed, int num_envs, bool continuous)
      : state_(seed * 0x9E3779B97F4A7C15ull + 1),
        continuous_(continuous),
        discrete_(continuous ? 0 : num_envs),
        floats_(continuous ? num_envs * kContinuousActionSize : 0) {}

  void Next() {
    for (int32_t& a : discrete_) a = static_cast<int32_t>(Draw() >> 62);
    for (float& a : floats_) a = static_cast<float>(Draw() >> 40) / 8388608.0f - 1.0f;
  }
  bool continuous() const { return continuous_; }
  std::span<const int32_t> discrete() const { return discrete_; }
  std::span<const float> floats() const { return floats_; }

 private:
  uint64_t Draw() {
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    return state_ * 0x2545F4914F6CDD1Dull;
  }

  uint64_t state_;
  bool continuous_;
  std::vector<int32_t> discrete_;
  std::vector<float> floats_;
};

}  // namespace lander

#endif  // LANDER_CLIENT_TOOLS_ACTION_SOURCE_H_
