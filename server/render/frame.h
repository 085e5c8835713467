// Copyright 2026 The Lunar Lander Service Authors.
//
// RgbFrame is the one picture type of lander_render: 8-bit RGB, row-major, height x width x 3,
// the layout of Gymnasium's render_mode="rgb_array" arrays (and of the wire's RGB frames).

#ifndef LANDER_RENDER_FRAME_H_
#define LANDER_RENDER_FRAME_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lander::render {

struct RgbFrame {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // width * height * 3 bytes, top row first

  void Resize(int w, int h) {
    width = w;
    height = h;
    pixels.resize(static_cast<size_t>(w) * h * 3);
  }
  const uint8_t* pixel(int x, int y) const {
    return pixels.data() + (static_cast<size_t>(y) * width + x) * 3;
  }
};

}  // namespace lander::render

#endif  // LANDER_RENDER_FRAME_H_
