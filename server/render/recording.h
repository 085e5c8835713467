// Copyright 2026 The Lunar Lander Service Authors.
//
// Recordings of episodes as animated GIFs, shared by `lander-client play --record` (frames
// from the server's Render RPC) and `lander-train eval --record` (frames from a replay).
//
// RecordingPolicy says which frames a recording keeps. ReplayRecorder records a single-env
// VectorEnv without asking it for frames: it replays the env's seed and actions on an
// in-process LunarLander made with rendering on and draws that. Rendering never changes a
// trajectory and the server runs this same simulator, so the replay is the env's episode bit
// for bit; every observation the env returns is checked against it, and a mismatch (say, a
// server running another simulator build) stops the recording with DATA_LOSS instead of
// silently showing something else.
//
// Thread-safety: one thread at a time.

#ifndef LANDER_RENDER_RECORDING_H_
#define LANDER_RENDER_RECORDING_H_

#include <memory>
#include <optional>
#include <span>
#include <string>

#include "server/render/frame_renderer.h"
#include "server/render/gif_recorder.h"
#include "server/sim/lunar_lander.h"
#include "server/sim/vector_env.h"

namespace lander::render {

// The first `episodes` episodes, a frame every `frame_stride` env steps from the reset frame
// on plus each episode's last frame (held for `hold_frames` more frames), played back in real
// time. Particles should still age every step (FrameRenderer::Render or
// LunarLander::AgeParticles on the steps not kept), as in Gymnasium's recorded videos, which
// render every step.
struct RecordingPolicy {
  int episodes = 3;
  int frame_stride = 2;
  int hold_frames = 12;  // about half a second on the landing

  // GIF delay per kept frame: the env runs at 50 fps.
  int delay_cs() const { return 2 * frame_stride; }
  bool Records(int episode) const { return episode < episodes; }
  // `step` counts env steps since the episode's reset (0 = the reset frame).
  bool Keeps(int episode, int step, bool episode_over) const {
    return Records(episode) && (episode_over || step % frame_stride == 0);
  }
};

class ReplayRecorder {
 public:
  // Creates the GIF at `path` for envs made with `options` (rendering is switched on for the
  // replay) in `autoreset` mode.
  static Status Open(const std::string& path, const EnvOptions& options, AutoresetMode autoreset,
                     const RecordingPolicy& policy, std::unique_ptr<ReplayRecorder>* out);

  // After the env's explicit Reset of env 0 with `seed` (nullopt: its RNG stream carries on),
  // which returned `observation` (kObservationSize floats).
  Status OnReset(std::optional<uint64_t> seed, std::span<const float> observation);
  // After one step of the env with this action for env 0; `result` is what the step returned.
  Status OnStepDiscrete(int action, const VectorStep& result);
  Status OnStepContinuous(std::span<const float> action, const VectorStep& result);

  // Finishes the GIF. Idempotent.
  Status Close();
  int episodes_recorded() const { return episodes_done_; }
  int frames() const { return gif_->frames(); }

 private:
  ReplayRecorder(std::unique_ptr<GifRecorder> gif, const EnvOptions& options,
                 AutoresetMode autoreset, const RecordingPolicy& policy);
  Status Step(const VectorStep& result, int discrete, std::span<const float> continuous);
  Status Check(const Observation& replayed, const float* observed, const char* what) const;
  Status StartEpisode(std::optional<uint64_t> seed, const float* observed);
  Status Frame(bool episode_over);
  Status StopRecording();

  std::unique_ptr<GifRecorder> gif_;
  LunarLander twin_;
  const AutoresetMode autoreset_;
  const RecordingPolicy policy_;
  FrameRenderer renderer_;
  RgbFrame frame_;
  int episode_ = -1;  // index of the episode being replayed
  int step_ = 0;
  int episodes_done_ = 0;
  bool awaiting_reset_ = false;  // NEXT_STEP: the env's next step is a reset
};

}  // namespace lander::render

#endif  // LANDER_RENDER_RECORDING_H_
