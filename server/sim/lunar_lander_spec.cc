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
  if (!std::isfinite(options.wind_power)) {
    return Status::InvalidArgument(
        "wind_power must be a finite number (default 15, advised 0..20)");
  }
  if (!std::isfinite(options.turbulence_power)) {
    return Status::InvalidArgument(
        "turbulence_power must be a finite number (default 1.5, advised 0..2)");
  }
  if (options.max_episode_steps < 1) {
    return Status::InvalidArgument(
        "max_episode_steps = " + std::to_string(options.max_episode_steps) +
        " must be at least 1 (LunarLander-v3 uses 1000)");
  }
  return Status::Ok();
}

}  // namespace lander
