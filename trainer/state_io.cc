// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/state_io.h"

#include <sstream>

namespace lander::trainer {

// Layer kinds are stored as their integer values (nn::LayerKind's order), as every checkpoint
// written so far has them; a value read back is checked by ValidatePolicySpec before a network
// is built from it.
NLOHMANN_JSON_SERIALIZE_ENUM(ActionKind, {{ActionKind::kDiscrete, "discrete"},
                                          {ActionKind::kContinuous, "continuous"}})
NLOHMANN_JSON_SERIALIZE_ENUM(ActionSquash,
                             {{ActionSquash::kClip, "clip"}, {ActionSquash::kTanh, "tanh"}})

namespace {

nlohmann::json LayersToJson(const std::vector<nn::LayerSpec>& layers) {
  nlohmann::json out = nlohmann::json::array();
  for (const nn::LayerSpec& l : layers) {
    nlohmann::json j = {{"kind", static_cast<int>(l.kind)}};
    if (l.kind == nn::LayerKind::kDense) {
      j["in"] = l.in;
      j["out"] = l.out;
    } else if (l.kind == nn::LayerKind::kDropout) {
      j["p"] = l.probability;
    } else if (l.kind == nn::LayerKind::kPrelu) {
      j["init"] = l.prelu_init;
    }
    out.push_back(j);
  }
  return out;
}

std::vector<nn::LayerSpec> LayersFromJson(const nlohmann::json& j) {
  std::vector<nn::LayerSpec> out;
  for (const auto& l : j) {
    nn::LayerSpec spec;
    spec.kind = static_cast<nn::LayerKind>(l.at("kind").get<int>());
    spec.in = l.value("in", 0);
    spec.out = l.value("out", 0);
    spec.probability = l.value("p", 0.0);
    spec.prelu_init = l.value("init", 0.25);
    out.push_back(spec);
  }
  return out;
}

}  // namespace

void to_json(nlohmann::json& j, const PolicySpec& spec) {
  j = {{"action_kind", spec.action_kind},
       {"observation_size", spec.observation_size},
       {"action_size", spec.action_size},
       {"actor", LayersToJson(spec.actor)},
       {"critic", LayersToJson(spec.critic)},
       {"initial_log_std", spec.initial_log_std},
       {"squash", spec.squash},
       {"normalize_observations", spec.normalize_observations}};
}

void from_json(const nlohmann::json& j, PolicySpec& spec) {
  spec.action_kind = j.at("action_kind").get<ActionKind>();
  spec.observation_size = j.at("observation_size").get<int>();
  spec.action_size = j.at("action_size").get<int>();
  spec.actor = LayersFromJson(j.at("actor"));
  spec.critic = LayersFromJson(j.at("critic"));
  spec.initial_log_std = j.value("initial_log_std", 0.0);
  spec.squash = j.value("squash", ActionSquash::kClip);  // older checkpoints clipped
  spec.normalize_observations = j.value("normalize_observations", false);
}

void SaveAgent(ActorCritic& agent, Checkpoint* checkpoint) {
  checkpoint->header["policy"] = agent.spec();
  for (auto& [name, p] : agent.named_parameters()) checkpoint->tensors[name] = p->value;
  if (agent.spec().normalize_observations) {
    const ObservationFilter& f = agent.observation_filter();
    checkpoint->tensors["obs_filter/mean"] = f.mean().cast<float>();
    checkpoint->tensors["obs_filter/variance"] = f.variance().cast<float>();
    checkpoint->header["obs_filter_count"] = f.count();
  }
}

Status RestoreAgent(const Checkpoint& checkpoint, ActorCritic* agent) {
  for (auto& [name, p] : agent->named_parameters()) {
    LANDER_RETURN_IF_ERROR(RestoreTensor(checkpoint, name, &p->value));
  }
  if (agent->spec().normalize_observations) {
    // Stored in float: a resumed run continues from statistics rounded to float, which is
    // far below their own noise.
    const int n = agent->spec().observation_size;
    nn::Matrix<float> mean(n, 1), variance(n, 1);
    LANDER_RETURN_IF_ERROR(RestoreTensor(checkpoint, "obs_filter/mean", &mean));
    LANDER_RETURN_IF_ERROR(RestoreTensor(checkpoint, "obs_filter/variance", &variance));
    agent->observation_filter().Set(mean.col(0).cast<double>(), variance.col(0).cast<double>(),
                                    checkpoint.header.value("obs_filter_count", 1.0));
  }
  return Status::Ok();
}

void SaveAdam(const std::string& prefix, nn::Adam<float>& adam, Checkpoint* checkpoint) {
  for (size_t i = 0; i < adam.first_moments().size(); ++i) {
    checkpoint->tensors[prefix + "/m/" + std::to_string(i)] = adam.first_moments()[i];
    checkpoint->tensors[prefix + "/v/" + std::to_string(i)] = adam.second_moments()[i];
  }
  checkpoint->header[prefix + "_steps"] = adam.steps();
}

Status RestoreAdam(const std::string& prefix, const Checkpoint& checkpoint, nn::Adam<float>* adam) {
  for (size_t i = 0; i < adam->first_moments().size(); ++i) {
    LANDER_RETURN_IF_ERROR(
        RestoreTensor(checkpoint, prefix + "/m/" + std::to_string(i), &adam->first_moments()[i]));
    LANDER_RETURN_IF_ERROR(
        RestoreTensor(checkpoint, prefix + "/v/" + std::to_string(i), &adam->second_moments()[i]));
  }
  adam->set_steps(checkpoint.header.value(prefix + "_steps", int64_t{0}));
  return Status::Ok();
}

std::string RngState(const nn::Rng& rng) {
  std::ostringstream out;
  out << rng;
  return out.str();
}

Status RestoreRng(const std::string& state, nn::Rng* rng) {
  std::istringstream in(state);
  in >> *rng;
  if (in.fail()) return Status::DataLoss("checkpoint RNG state is unreadable");
  return Status::Ok();
}

}  // namespace lander::trainer
