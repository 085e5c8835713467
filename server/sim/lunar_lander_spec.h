// Copyright 2026 The Lunar Lander Service Authors.
//
// The spec of Gymnasium's LunarLander-v3: the options an env is made with, their validation,
// and the spaces and constants a client can discover without making an env. Kept apart from
// the env itself (as EnvPool does) so the server can describe spaces and validate requests
// without touching Box2D.

#ifndef LANDER_SIM_LUNAR_LANDER_SPEC_H_
#define LANDER_SIM_LUNAR_LANDER_SPEC_H_

#include <array>
#include <cstdint>

#include "server/sim/status.h"

namespace lander {

// The keyword arguments of gymnasium.make("LunarLander-v3", ...), plus the TimeLimit.
struct EnvOptions {
  bool continuous = false;
  double gravity = -10.0;  // must lie strictly inside (-12, 0)
  bool enable_wind = false;
  double wind_power = 15.0;       // Gymnasium only warns outside [0, 20]; we require |x| <= 1000
  double turbulence_power = 1.5;  // Gymnasium only warns outside [0, 2]; we require |x| <= 1000
  int max_episode_steps = 1000;   // TimeLimit; must be >= 1
  bool render = false;            // simulate engine particles for frames (decoration only)
};

// Largest |wind_power| and |turbulence_power| accepted (Gymnasium advises 0..20 and 0..2).
inline constexpr double kMaxWindPower = 1000.0;
inline constexpr double kMaxTurbulencePower = 1000.0;

// OK, or INVALID_ARGUMENT naming the field, the value and the accepted range.
Status ValidateOptions(const EnvOptions& options);

inline constexpr int kObservationSize = 8;
inline constexpr int kNumDiscreteActions = 4;    // 0 noop, 1 left engine, 2 main, 3 right engine
inline constexpr int kContinuousActionSize = 2;  // [main, lateral], each in [-1, 1]
inline constexpr double kRewardThreshold = 200.0;

using Observation = std::array<float, kObservationSize>;

// Declarative v3 observation bounds (observations are never clipped).
inline constexpr Observation kObservationLow = {-2.5f,       -2.5f, -10.f, -10.f,
                                                -6.2831855f, -10.f, 0.f,   0.f};
inline constexpr Observation kObservationHigh = {2.5f,       2.5f, 10.f, 10.f,
                                                 6.2831855f, 10.f, 1.f,  1.f};

// One step's outcome, as Gymnasium's step() returns it (info is always empty).
struct StepResult {
  Observation observation{};
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
};

// Why an episode ended, for metrics and logs. kNone while it runs.
enum class EpisodeOutcome : uint8_t { kNone, kLanded, kCrashed, kOutOfBounds, kTruncated };

}  // namespace lander

#endif  // LANDER_SIM_LUNAR_LANDER_SPEC_H_
