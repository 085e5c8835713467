// Copyright 2026 The Lunar Lander Service Authors.
//
// GifRecorder writes an animated GIF (looping, GIF89a) that any browser plays, with giflib.
// Rendered scenes have few colours, so each frame gets its own palette, exact whenever the
// pixels that changed hold at most 255 colours; past that, the 127 most frequent stay exact and
// the rare rest (anti-aliasing blends) are quantised. Only the rectangle that changed since the
// previous frame is stored, with unchanged pixels transparent, so the terrain is written once.
//
// Usage: Open, AddFrame for each frame, Close (the destructor closes too, losing errors).
// ReadGif plays a GIF back into frames (for tests and for stills of a recording).
// Thread-safety: one thread at a time.

#ifndef LANDER_RENDER_GIF_RECORDER_H_
#define LANDER_RENDER_GIF_RECORDER_H_

#include <memory>
#include <string>
#include <vector>

#include "server/render/frame.h"
#include "server/sim/status.h"

struct GifFileType;

namespace lander::render {

class GifRecorder {
 public:
  // Creates `path` for frames of width x height shown `delay_cs` hundredths of a second each
  // (4 = 25 fps: every second frame of the env's 50 fps). INVALID_ARGUMENT for sizes outside
  // 1..65535 or a delay outside 1..65535; INTERNAL (naming the path) if the file cannot be made.
  static Status Open(const std::string& path, int width, int height, int delay_cs,
                     std::unique_ptr<GifRecorder>* out);
  ~GifRecorder();
  GifRecorder(const GifRecorder&) = delete;
  GifRecorder& operator=(const GifRecorder&) = delete;

  // INVALID_ARGUMENT if the frame is not width x height RGB; FAILED_PRECONDITION after Close.
  Status AddFrame(const RgbFrame& frame);
  // Finishes the file. Idempotent.
  Status Close();

  int frames() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  GifRecorder(std::string path, GifFileType* gif, int width, int height, int delay_cs);
  Status GifError(const std::string& what, int code) const;

  std::string path_;
  GifFileType* gif_;  // owned; null once closed
  int width_;
  int height_;
  int delay_cs_;
  int frames_ = 0;
  RgbFrame previous_;  // the last frame added
};

// Plays a GIF as a browser does (frame placement, transparency, disposal) and returns what is
// on screen after each image. NOT_FOUND / DATA_LOSS name the path.
Status ReadGif(const std::string& path, std::vector<RgbFrame>* frames);

}  // namespace lander::render

#endif  // LANDER_RENDER_GIF_RECORDER_H_
