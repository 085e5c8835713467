// Copyright 2026 The Lunar Lander Service Authors.
//
// `lander-client play`: runs whole episodes of one remote env with a built-in policy and
// prints each episode's return, "Test Episode 3, Total Reward: 252.1", then a summary; with
// `record`, also writes a GIF of the first episodes.

#ifndef LANDER_CLIENT_TOOLS_PLAY_H_
#define LANDER_CLIENT_TOOLS_PLAY_H_

#include <grpcpp/channel.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "server/sim/status.h"

namespace lander {

struct PlayOptions {
  std::string policy = "heuristic";  // "heuristic" (Gymnasium's controller) or "random"
  int episodes = 1;
  bool continuous = false;
  bool wind = false;
  bool resume = true;  // ResumeOptions::enabled of the env played on
  // Episode k (0-based) is reset with seed + k, so a run is reproducible and each episode
  // matches Gymnasium's env.reset(seed=seed + k). Unset: fresh entropy.
  std::optional<uint64_t> seed;
  // Non-empty: write an animated GIF of the first episodes there (render::RecordingPolicy),
  // with frames from the server's Render on a vector made with render = true.
  std::string record;
};

Status RunPlay(const std::shared_ptr<grpc::Channel>& channel, const PlayOptions& options,
               std::ostream& out);

}  // namespace lander

#endif  // LANDER_CLIENT_TOOLS_PLAY_H_
