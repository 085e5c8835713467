// Copyright 2026 The Lunar Lander Service Authors.

#include "server/render/recording.h"

#include <cstring>
#include <string>

namespace lander::render {
namespace {

EnvOptions WithRender(EnvOptions options) {
  options.render = true;
  return options;
}

}  // namespace

Status ReplayRecorder::Open(const std::string& path, const EnvOptions& options,
                            AutoresetMode autoreset, const RecordingPolicy& policy,
                            std::unique_ptr<ReplayRecorder>* out) {
  LANDER_RETURN_IF_ERROR(ValidateOptions(options));
  if (policy.episodes < 1 || policy.frame_stride < 1 || policy.hold_frames < 0) {
    return Status::InvalidArgument(
        "recording policy needs episodes >= 1, frame_stride >= 1 "
        "and hold_frames >= 0");
  }
  std::unique_ptr<GifRecorder> gif;
  LANDER_RETURN_IF_ERROR(GifRecorder::Open(path, FrameRenderer::kWidth, FrameRenderer::kHeight,
                                           policy.delay_cs(), &gif));
  out->reset(new ReplayRecorder(std::move(gif), options, autoreset, policy));
  return Status::Ok();
}

ReplayRecorder::ReplayRecorder(std::unique_ptr<GifRecorder> gif, const EnvOptions& options,
                               AutoresetMode autoreset, const RecordingPolicy& policy)
    : gif_(std::move(gif)), twin_(WithRender(options)), autoreset_(autoreset), policy_(policy) {}

Status ReplayRecorder::Check(const Observation& replayed, const float* observed,
                             const char* what) const {
  if (std::memcmp(replayed.data(), observed, sizeof(Observation)) == 0) return Status::Ok();
  return Status::DataLoss("the recording's replay of episode " + std::to_string(episode_ + 1) +
                          " differs from the env at " + what + " " + std::to_string(step_) +
                          " (x " + std::to_string(replayed[0]) + " against " +
                          std::to_string(observed[0]) +
                          "): the env does not run this build's simulator, so the recording "
                          "stops here");
}

Status ReplayRecorder::Frame(bool episode_over) {
  if (!policy_.Keeps(episode_, step_, episode_over)) {
    twin_.AgeParticles();  // a frame Gymnasium would have rendered, even if not kept
    return Status::Ok();
  }
  LANDER_RETURN_IF_ERROR(renderer_.Render(&twin_, &frame_));
  LANDER_RETURN_IF_ERROR(gif_->AddFrame(frame_));
  if (episode_over) {
    for (int i = 0; i < policy_.hold_frames; ++i) LANDER_RETURN_IF_ERROR(gif_->AddFrame(frame_));
  }
  return Status::Ok();
}

Status ReplayRecorder::StartEpisode(std::optional<uint64_t> seed, const float* observed) {
  ++episode_;
  step_ = 0;
  awaiting_reset_ = false;
  const Observation first = twin_.Reset(seed);
  LANDER_RETURN_IF_ERROR(Check(first, observed, "reset, step"));
  return Frame(/*episode_over=*/false);
}

Status ReplayRecorder::OnReset(std::optional<uint64_t> seed, std::span<const float> observation) {
  if (observation.size() < static_cast<size_t>(kObservationSize)) {
    return Status::InvalidArgument("OnReset needs env 0's observation");
  }
  if (!policy_.Records(episode_ + 1)) return StopRecording();
  return StartEpisode(seed, observation.data());
}

Status ReplayRecorder::OnStepDiscrete(int action, const VectorStep& result) {
  return Step(result, action, {});
}

Status ReplayRecorder::OnStepContinuous(std::span<const float> action, const VectorStep& result) {
  if (action.size() < static_cast<size_t>(kContinuousActionSize)) {
    return Status::InvalidArgument("OnStepContinuous needs env 0's two action values");
  }
  return Step(result, 0, action);
}

Status ReplayRecorder::Step(const VectorStep& result, int discrete,
                            std::span<const float> continuous) {
  if (episode_ < 0 || !policy_.Records(episode_)) return Status::Ok();  // nothing to record
  if (result.num_envs() < 1) return Status::InvalidArgument("the step result has no env 0");
  if (awaiting_reset_) {
    // NEXT_STEP: the env ignored the action and started the next episode.
    if (!policy_.Records(episode_ + 1)) return StopRecording();
    return StartEpisode(std::nullopt, result.observations.data());
  }
  StepResult replayed;
  LANDER_RETURN_IF_ERROR(continuous.empty()
                             ? twin_.StepDiscrete(discrete, &replayed)
                             : twin_.StepContinuous(continuous[0], continuous[1], &replayed));
  ++step_;
  const bool over = result.terminated[0] != 0 || result.truncated[0] != 0;
  const bool final_aside = autoreset_ == AutoresetMode::kSameStep && over;
  LANDER_RETURN_IF_ERROR(
      Check(replayed.observation,
            final_aside ? result.final_observations.data() : result.observations.data(), "step"));
  if (over != (replayed.terminated || replayed.truncated)) {
    return Status::DataLoss("the recording's replay and the env disagree on the end of episode " +
                            std::to_string(episode_ + 1));
  }
  LANDER_RETURN_IF_ERROR(Frame(over));
  if (!over) return Status::Ok();
  ++episodes_done_;
  if (autoreset_ == AutoresetMode::kSameStep) {
    if (!policy_.Records(episode_ + 1)) return StopRecording();
    return StartEpisode(std::nullopt, result.observations.data());
  }
  if (autoreset_ == AutoresetMode::kNextStep) awaiting_reset_ = true;
  return Status::Ok();  // DISABLED: the caller resets and calls OnReset
}

Status ReplayRecorder::StopRecording() {
  episode_ = policy_.episodes;  // past the last recorded episode: later calls do nothing
  return Status::Ok();
}

Status ReplayRecorder::Close() { return gif_->Close(); }

}  // namespace lander::render
