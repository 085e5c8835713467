// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/heuristic.h"

#include <algorithm>
#include <cmath>

namespace lander {
namespace {

struct Todo {
  double angle;
  double hover;
};

Todo Targets(const Observation& s) {
  double angle_targ = s[0] * 0.5 + s[2] * 1.0;     // angle should point towards centre
  angle_targ = std::clamp(angle_targ, -0.4, 0.4);  // more than 0.4 radians (22 degrees) is bad
  const double hover_targ = 0.55 * std::fabs(static_cast<double>(s[0]));  // target y
  double angle_todo = (angle_targ - s[4]) * 0.5 - s[5] * 1.0;
  double hover_todo = (hover_targ - s[1]) * 0.5 - s[3] * 0.5;
  if (s[6] != 0.0f || s[7] != 0.0f) {  // legs have contact
    angle_todo = 0.0;
    hover_todo = -s[3] * 0.5;  // override to reduce fall speed, that's all we need after contact
  }
  return {angle_todo, hover_todo};
}

}  // namespace

int HeuristicDiscreteAction(const Observation& s) {
  const Todo t = Targets(s);
  if (t.hover > std::fabs(t.angle) && t.hover > 0.05) return 2;
  if (t.angle < -0.05) return 3;
  if (t.angle > +0.05) return 1;
  return 0;
}

std::array<double, 2> HeuristicContinuousAction(const Observation& s) {
  const Todo t = Targets(s);
  return {std::clamp(t.hover * 20 - 1, -1.0, 1.0), std::clamp(-t.angle * 20, -1.0, 1.0)};
}

}  // namespace lander
