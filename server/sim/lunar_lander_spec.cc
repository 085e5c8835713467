// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/lunar_lander_spec.h"

#include <cmath>
#include <string>

namespace lander {
namespace {

std::string Num(double v) {
  std::string s = std::to_string(v);
  return s;
}

}  // namespace

Status ValidateOptions(const EnvOptions& options) {
  // Gymnasium asserts -12 < gravity < 0; a NaN fails both comparisons and is refused too.
  if (!(options.gravity > -12.0 && options.gravity < 0.0)) {
    return Status::InvalidArgument("gravity = " + Num(options.gravity) +
                                   " is out of range: it must lie strictly between -12 and 0 "
                                   "(Gymnasium's default is -10)");
  }
  // Gymnasium only warns outside the advised ranges; we accept far more, but not forces so
  // large that the physics overflows to infinite observations (found by fuzz_vector_env).
  if (!(std::fabs(options.wind_power) <= kMaxWindPower)) {  // also refuses NaN
    return Status::InvalidArgument("wind_power = " + Num(options.wind_power) +
                                   " must be a number in -1000..1000 (default 15, advised 0..20)");
  }
  if (!(std::fabs(options.turbulence_power) <= kMaxTurbulencePower)) {
    return Status::InvalidArgument("turbulence_power = " + Num(options.turbulence_power) +
                                   " must be a number in -1000..1000 (default 1.5, advised 0..2)");
  }
  if (options.max_episode_steps < 1) {
    return Status::InvalidArgument(
        "max_episode_steps = " + std::to_string(options.max_episode_steps) +
        " must be at least 1 (LunarLander-v3 uses 1000)");
  }
  return Status::Ok();
}

}  // namespace lander
