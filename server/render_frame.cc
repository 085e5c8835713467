// Copyright 2026 The Lunar Lander Service Authors.

#include "server/render_frame.h"

#include <string>

#include "server/render/frame_renderer.h"
#include "server/render/png_codec.h"

namespace lander::server {

Status RenderFrame(EnvBatch* batch, int env_index, v1::ImageFormat format,
                   v1::RenderResponse* response) {
  // One renderer per worker thread: its Cairo surface is reused from frame to frame.
  thread_local render::FrameRenderer renderer;
  thread_local render::RgbFrame frame;
  // Ages the env's particles by one frame, as Gymnasium's render() does.
  LANDER_RETURN_IF_ERROR(renderer.Render(batch->env(env_index), &frame));
  response->set_width(frame.width);
  response->set_height(frame.height);
  response->set_format(format);
  if (format == v1::IMAGE_FORMAT_RGB) {
    response->set_data(frame.pixels.data(), frame.pixels.size());
    return Status::Ok();
  }
  std::string png;
  LANDER_RETURN_IF_ERROR(render::EncodePng(frame, &png));
  response->set_data(std::move(png));
  return Status::Ok();
}

}  // namespace lander::server
