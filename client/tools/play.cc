// Copyright 2026 The Lunar Lander Service Authors.

#include "client/tools/play.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "client/remote_vector_env.h"
#include "server/render/recording.h"
#include "server/sim/heuristic.h"
#include "server/sim/quoted.h"

namespace lander {
namespace {

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// Frames of env 0 for --record. Every step is rendered, so particles age per step as in
// Gymnasium's videos; raw RGB spares the server the PNG encoding of the frames not kept.
class Recording {
 public:
  Status Open(const std::string& path) {
    return render::GifRecorder::Open(path, render::FrameRenderer::kWidth,
                                     render::FrameRenderer::kHeight, policy_.delay_cs(), &gif_);
  }
  bool active() const { return gif_ != nullptr; }
  Status Capture(RemoteVectorEnv* env, int episode, int step, bool episode_over) {
    if (gif_ == nullptr || !policy_.Records(episode)) return Status::Ok();
    LANDER_RETURN_IF_ERROR(env->Render(0, v1::IMAGE_FORMAT_RGB, &response_));
    if (!policy_.Keeps(episode, step, episode_over)) return Status::Ok();
    frame_.Resize(response_.width(), response_.height());
    if (response_.data().size() != frame_.pixels.size()) {
      return Status::DataLoss("the server sent a " + std::to_string(response_.data().size()) +
                              "-byte RGB frame for " + std::to_string(response_.width()) + " x " +
                              std::to_string(response_.height()));
    }
    std::copy(response_.data().begin(), response_.data().end(), frame_.pixels.begin());
    for (int i = 0; i <= (episode_over ? policy_.hold_frames : 0); ++i) {
      LANDER_RETURN_IF_ERROR(gif_->AddFrame(frame_));
    }
    if (episode_over) ++episodes_;
    return Status::Ok();
  }
  Status Close(std::ostream& out) {
    if (gif_ == nullptr) return Status::Ok();
    LANDER_RETURN_IF_ERROR(gif_->Close());
    out << "Recorded " << episodes_ << " episode(s), " << gif_->frames() << " frames, to "
        << gif_->path() << std::endl;
    return Status::Ok();
  }

 private:
  const render::RecordingPolicy policy_{};  // const: needs an initializer (clang insists)
  std::unique_ptr<render::GifRecorder> gif_;
  v1::RenderResponse response_;
  render::RgbFrame frame_;
  int episodes_ = 0;
};

Status CheckPlayOptions(const PlayOptions& options) {
  if (options.policy != "heuristic" && options.policy != "random") {
    return Status::InvalidArgument("unknown policy " + Quoted(options.policy) +
                                   "; use heuristic or random");
  }
  if (options.episodes < 1) return Status::InvalidArgument("--episodes must be >= 1");
  return Status::Ok();
}

Status CreatePlayEnv(const std::shared_ptr<grpc::Channel>& channel, const PlayOptions& options,
                     std::unique_ptr<RemoteVectorEnv>* env) {
  VectorEnvSpec spec;
  spec.options.continuous = options.continuous;
  spec.options.enable_wind = options.wind;
  spec.options.render = !options.record.empty();
  spec.num_envs = 1;
  // Episodes are reset explicitly, each with its own seed.
  spec.autoreset = AutoresetMode::kDisabled;
  ResumeOptions resume;
  resume.enabled = options.resume;
  return RemoteVectorEnv::Create(channel, spec, resume, env);
}

// The actions of --policy for env 0. One generator serves the whole run, so a seeded run draws
// the same random actions every time.
class PlayPolicy {
 public:
  explicit PlayPolicy(const PlayOptions& options)
      : continuous_(options.continuous),
        heuristic_(options.policy == "heuristic"),
        rng_(options.seed.has_value() ? *options.seed : std::random_device{}()) {}

  // Steps `env` with the action for the observation in `step`, which receives the result.
  Status Step(RemoteVectorEnv* env, VectorStep* step) {
    Observation obs;
    std::copy_n(step->observations.begin(), kObservationSize, obs.begin());
    if (continuous_) {
      std::array<float, kContinuousActionSize> action;
      if (heuristic_) {
        const std::array<double, 2> a = HeuristicContinuousAction(obs);
        action = {static_cast<float>(a[0]), static_cast<float>(a[1])};
      } else {
        action = {random_continuous_(rng_), random_continuous_(rng_)};
      }
      return env->StepContinuous(action, step);
    }
    const std::array<int32_t, 1> action = {heuristic_ ? HeuristicDiscreteAction(obs)
                                                      : random_discrete_(rng_)};
    return env->StepDiscrete(action, step);
  }

 private:
  const bool continuous_;
  const bool heuristic_;
  std::mt19937_64 rng_;
  std::uniform_int_distribution<int32_t> random_discrete_{0, kNumDiscreteActions - 1};
  std::uniform_real_distribution<float> random_continuous_{-1.0f, 1.0f};
};

struct PlayedEpisode {
  double total = 0.0;
  int length = 0;
};

Status PlayEpisode(const PlayOptions& options, int episode, RemoteVectorEnv* env,
                   PlayPolicy* policy, Recording* recording, VectorStep* step,
                   PlayedEpisode* played) {
  ResetArgs reset;
  if (options.seed.has_value()) reset.seed = *options.seed + static_cast<uint64_t>(episode);
  LANDER_RETURN_IF_ERROR(env->Reset(reset, step));
  LANDER_RETURN_IF_ERROR(recording->Capture(env, episode, 0, false));
  double total = 0.0;
  int length = 0;
  bool done = false;
  while (!done) {
    LANDER_RETURN_IF_ERROR(policy->Step(env, step));
    total += step->rewards[0];
    ++length;
    done = step->terminated[0] != 0 || step->truncated[0] != 0;
    LANDER_RETURN_IF_ERROR(recording->Capture(env, episode, length, done));
  }
  *played = {.total = total, .length = length};
  return Status::Ok();
}

void PrintPlaySummary(const std::vector<double>& returns, const std::vector<int>& lengths,
                      std::ostream& out) {
  const double n = static_cast<double>(returns.size());
  double mean = 0.0;
  for (double r : returns) mean += r / n;
  double var = 0.0;
  for (double r : returns) var += (r - mean) * (r - mean) / n;
  double mean_length = 0.0;
  for (int l : lengths) mean_length += l / n;
  const auto solved =
      std::count_if(returns.begin(), returns.end(), [](double r) { return r >= kRewardThreshold; });
  out << "Summary: " << returns.size() << " episodes, mean reward " << Format("%.1f", mean)
      << " (std " << Format("%.1f", std::sqrt(var)) << ", min "
      << Format("%.1f", *std::min_element(returns.begin(), returns.end())) << ", max "
      << Format("%.1f", *std::max_element(returns.begin(), returns.end())) << "), " << solved
      << " of " << returns.size() << " at or above " << Format("%.0f", kRewardThreshold)
      << ", mean length " << Format("%.1f", mean_length) << " steps" << std::endl;
}

}  // namespace

Status RunPlay(const std::shared_ptr<grpc::Channel>& channel, const PlayOptions& options,
               std::ostream& out) {
  LANDER_RETURN_IF_ERROR(CheckPlayOptions(options));
  std::unique_ptr<RemoteVectorEnv> env;
  LANDER_RETURN_IF_ERROR(CreatePlayEnv(channel, options, &env));
  Recording recording;
  if (!options.record.empty()) LANDER_RETURN_IF_ERROR(recording.Open(options.record));

  PlayPolicy policy(options);
  std::vector<double> returns;
  std::vector<int> lengths;
  VectorStep step;
  for (int episode = 0; episode < options.episodes; ++episode) {
    PlayedEpisode played;
    LANDER_RETURN_IF_ERROR(
        PlayEpisode(options, episode, env.get(), &policy, &recording, &step, &played));
    returns.push_back(played.total);
    lengths.push_back(played.length);
    out << "Test Episode " << episode + 1 << ", Total Reward: " << Format("%.1f", played.total)
        << std::endl;
  }
  PrintPlaySummary(returns, lengths, out);
  LANDER_RETURN_IF_ERROR(recording.Close(out));
  return env->Close();
}

}  // namespace lander
