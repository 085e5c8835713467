// Copyright 2026 The Lunar Lander Service Authors.

#include "server/render_frame.h"

namespace lander::server {

Status RenderFrame(EnvBatch* batch, int env_index, v1::ImageFormat format,
                   v1::RenderResponse* response) {
  return Status(StatusCode::kUnimplemented,
                "rendering is not built yet: this server cannot draw frames; step the vector "
                "without Render until a server with frame support is deployed");
}

}  // namespace lander::server
