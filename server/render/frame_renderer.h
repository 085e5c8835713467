// Copyright 2026 The Lunar Lander Service Authors.
//
// FrameRenderer draws a LunarLander the way Gymnasium's render_mode="rgb_array" does (spec §9):
// 600 x 400 RGB, sky black above the terrain, ground white, the two yellow flags, the lander and
// its legs in Gymnasium's purples, and the engine particles fading with their ttl, anti-aliased
// with Cairo where pygame anti-aliases (outlines) and pixel-exact where it does not (particles,
// flag poles). Fidelity figures against Gymnasium's own frames: docs/render.md, "Fidelity".
//
// Thread-safety: one thread at a time per FrameRenderer (it reuses one Cairo surface). Distinct
// renderers may draw distinct envs concurrently.

#ifndef LANDER_RENDER_FRAME_RENDERER_H_
#define LANDER_RENDER_FRAME_RENDERER_H_

#include <memory>

#include "server/render/frame.h"
#include "server/sim/lunar_lander.h"
#include "server/sim/status.h"

namespace lander::render {

class FrameRenderer {
 public:
  static constexpr int kWidth = 600;
  static constexpr int kHeight = 400;

  FrameRenderer();
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  // Gymnasium's render(): ages the env's particles by one frame (LunarLander::AgeParticles),
  // then draws. This is how every frame meant to be seen should be made, so that particles fade
  // frame by frame as in Gymnasium. FAILED_PRECONDITION before the env's first Reset; INTERNAL
  // if Cairo fails.
  Status Render(LunarLander* env, RgbFrame* out);

  // Draws the env as it is, leaving its particles alone.
  Status Draw(const LunarLander& env, RgbFrame* out);

 private:
  struct Canvas;  // the Cairo surface and context
  std::unique_ptr<Canvas> canvas_;
};

}  // namespace lander::render

#endif  // LANDER_RENDER_FRAME_RENDERER_H_
