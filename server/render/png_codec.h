// Copyright 2026 The Lunar Lander Service Authors.
//
// PNG in and out of RgbFrame, through Cairo's PNG support (libpng underneath).
//
// Thread-safety: the functions share no state; call them from any thread.

#ifndef LANDER_RENDER_PNG_CODEC_H_
#define LANDER_RENDER_PNG_CODEC_H_

#include <string>
#include <string_view>

#include "server/render/frame.h"
#include "server/sim/status.h"

namespace lander::render {

// An 8-bit RGB PNG of `frame` into *png. INVALID_ARGUMENT for an empty or inconsistent frame.
Status EncodePng(const RgbFrame& frame, std::string* png);

// Any PNG Cairo reads (transparency is composited over black). DATA_LOSS if `png` is not one.
Status DecodePng(std::string_view png, RgbFrame* frame);

// The same, to and from files. NOT_FOUND / INTERNAL name the path.
Status WritePngFile(const std::string& path, const RgbFrame& frame);
Status ReadPngFile(const std::string& path, RgbFrame* frame);

}  // namespace lander::render

#endif  // LANDER_RENDER_PNG_CODEC_H_
