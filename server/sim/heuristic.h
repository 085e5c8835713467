// Copyright 2026 The Lunar Lander Service Authors.
//
// Gymnasium's reference controller for LunarLander (gymnasium.envs.box2d.lunar_lander.heuristic),
// a pure function of the observation. Computed in double from the float32 observation, as
// NumPy 1.x promotes float32 scalars combined with Python floats.

#ifndef LANDER_SIM_HEURISTIC_H_
#define LANDER_SIM_HEURISTIC_H_

#include <array>

#include "server/sim/lunar_lander_spec.h"

namespace lander {

int HeuristicDiscreteAction(const Observation& s);
std::array<double, 2> HeuristicContinuousAction(const Observation& s);

}  // namespace lander

#endif  // LANDER_SIM_HEURISTIC_H_
