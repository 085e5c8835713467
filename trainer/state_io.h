// Copyright 2026 The Lunar Lander Service Authors.
//
// Moving networks, Adam moments and RNG state into and out of a Checkpoint, shared by both
// presets and by evaluation.
//
// Thread-safety: plain functions.

#ifndef LANDER_TRAINER_STATE_IO_H_
#define LANDER_TRAINER_STATE_IO_H_

#include <nlohmann/json.hpp>
#include <string>

#include "trainer/checkpoint.h"
#include "trainer/nn/optim.h"
#include "trainer/policy.h"

namespace lander::trainer {

void to_json(nlohmann::json& j, const PolicySpec& spec);
void from_json(const nlohmann::json& j, PolicySpec& spec);

// header["policy"] and the agent's parameters.
void SaveAgent(ActorCritic& agent, Checkpoint* checkpoint);
// FAILED_PRECONDITION if the checkpoint's network does not match the agent's.
Status RestoreAgent(const Checkpoint& checkpoint, ActorCritic* agent);

// The moments of an Adam built over `params` (in that order), as "<prefix>/m/<i>" and
// "<prefix>/v/<i>", and its step count in header["<prefix>_steps"].
void SaveAdam(const std::string& prefix, nn::Adam<float>& adam, Checkpoint* checkpoint);
Status RestoreAdam(const std::string& prefix, const Checkpoint& checkpoint, nn::Adam<float>* adam);

std::string RngState(const nn::Rng& rng);
Status RestoreRng(const std::string& state, nn::Rng* rng);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_STATE_IO_H_
