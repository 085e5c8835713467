// Copyright 2026 The Lunar Lander Service Authors.

#include "client/journal.h"

#include <algorithm>

namespace lander {

VectorJournal::VectorJournal(const VectorEnvSpec& spec)
    : num_envs_(spec.num_envs),
      max_steps_(std::max(spec.options.max_episode_steps, 1)),
      width_(spec.options.continuous ? kContinuousActionSize : 1),
      continuous_(spec.options.continuous),
      starts_(num_envs_),
      has_start_(num_envs_, 0),
      overflowed_(num_envs_, 0),
      counts_(num_envs_, 0),
      discrete_(continuous_ ? 0 : static_cast<size_t>(num_envs_) * max_steps_),
      continuous_actions_(continuous_ ? static_cast<size_t>(num_envs_) * max_steps_ * width_ : 0),
      observations_(static_cast<size_t>(num_envs_) * kObservationSize) {}

Status VectorJournal::RecordStarts(
    const google::protobuf::RepeatedPtrField<v1::EpisodeStart>& starts) {
  for (const v1::EpisodeStart& start : starts) {
    const int i = start.env_index();
    if (i < 0 || i >= num_envs_) {
      return Status::Internal("server sent an episode start for env " + std::to_string(i) +
                              " of a " + std::to_string(num_envs_) + "-env vector");
    }
    starts_[i].assign(start.state());
    has_start_[i] = 1;
    overflowed_[i] = 0;
    counts_[i] = 0;
  }
  return Status::Ok();
}

Status VectorJournal::RecordReset(const v1::ResetResponse& reply) {
  touched_ = true;
  LANDER_RETURN_IF_ERROR(RecordStarts(reply.episode_starts()));
  std::copy(reply.observations().begin(), reply.observations().end(), observations_.begin());
  return Status::Ok();
}

void VectorJournal::AppendActions(const v1::StepRequest& request) {
  for (int i = 0; i < num_envs_; ++i) {
    if (counts_[i] >= max_steps_) {
      overflowed_[i] = 1;
      continue;
    }
    const size_t at = (static_cast<size_t>(i) * max_steps_ + counts_[i]) * width_;
    if (continuous_) {
      continuous_actions_[at] = request.continuous_actions(i * width_);
      continuous_actions_[at + 1] = request.continuous_actions(i * width_ + 1);
    } else {
      discrete_[at] = request.discrete_actions(i);
    }
    ++counts_[i];
  }
}

Status VectorJournal::RecordStep(const v1::StepRequest& request, const v1::StepResponse& reply) {
  touched_ = true;
  // The step's action goes to every env first; an env whose new episode began in this step
  // then drops it with the rest of its old episode (RecordStarts clears it).
  AppendActions(request);
  LANDER_RETURN_IF_ERROR(RecordStarts(reply.episode_starts()));
  std::copy(reply.observations().begin(), reply.observations().end(), observations_.begin());
  return Status::Ok();
}

bool VectorJournal::CanResume() const {
  for (int i = 0; i < num_envs_; ++i) {
    if (has_start_[i] == 0 || overflowed_[i] != 0) return false;
  }
  return true;
}

std::string VectorJournal::WhyNotResumable() const {
  for (int i = 0; i < num_envs_; ++i) {
    if (has_start_[i] == 0) {
      return "env " + std::to_string(i) +
             " has no episode start (never reset, or the server does not journal)";
    }
    if (overflowed_[i] != 0) {
      return "env " + std::to_string(i) + " took more steps than its episode limit of " +
             std::to_string(max_steps_);
    }
  }
  return "";
}

void VectorJournal::FillResume(v1::MakeRequest* out) const {
  out->clear_resume();
  for (int i = 0; i < num_envs_; ++i) {
    v1::EnvResume* env = out->add_resume();
    env->set_episode_start(starts_[i]);
    const size_t begin = static_cast<size_t>(i) * max_steps_ * width_;
    const size_t end = begin + static_cast<size_t>(counts_[i]) * width_;
    if (continuous_) {
      env->mutable_continuous_actions()->Add(continuous_actions_.begin() + begin,
                                             continuous_actions_.begin() + end);
    } else {
      env->mutable_discrete_actions()->Add(discrete_.begin() + begin, discrete_.begin() + end);
    }
    const auto obs = observations_.begin() + static_cast<ptrdiff_t>(i) * kObservationSize;
    env->mutable_expected_observation()->Add(obs, obs + kObservationSize);
  }
}

int64_t VectorJournal::replay_steps() const {
  int64_t total = 0;
  for (int c : counts_) total += c;
  return total;
}

}  // namespace lander
