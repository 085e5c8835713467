// Copyright 2026 The Lunar Lander Service Authors.
//
// The renderer's plug-in point (issue 6). RequestRunner::Render has already checked the
// vector (it exists, belongs to the caller, was made with options.render = true, is held
// exclusively by this request) and the env index, and calls RenderFrame on a worker-pool
// thread. The batch is mutable because rendering ages the engine particles, as Gymnasium's
// render() does; nothing else touches it meanwhile. Frames come from lander_render
// (server/render): Gymnasium's rgb_array picture, 600 x 400, as PNG or raw RGB.

#ifndef LANDER_SERVER_RENDER_FRAME_H_
#define LANDER_SERVER_RENDER_FRAME_H_

#include "lander/v1/lander.pb.h"
#include "server/sim/env_batch.h"
#include "server/sim/status.h"

namespace lander::server {

// Draws env `env_index` of `batch` in `format` into `response` (width, height, format, data).
// FAILED_PRECONDITION if that env was never reset.
// REQUIRES: 0 <= env_index < batch->num_envs(), batch->spec().options.render, format valid.
Status RenderFrame(EnvBatch* batch, int env_index, v1::ImageFormat format,
                   v1::RenderResponse* response);

}  // namespace lander::server

#endif  // LANDER_SERVER_RENDER_FRAME_H_
