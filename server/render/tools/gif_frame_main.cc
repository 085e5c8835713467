// Copyright 2026 The Lunar Lander Service Authors.
//
// lander-gif-frame: one frame of a recording as a PNG, e.g. a still of a landing for a README.
//   lander-gif-frame landing.gif landing.png            # the last frame
//   lander-gif-frame landing.gif landing.png --frame 40 # frame 40 (from 0)

#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "server/render/gif_recorder.h"
#include "server/render/png_codec.h"
#include "server/sim/cli_checks.h"

int main(int argc, char** argv) {
  CLI::App app("Writes one frame of an animated GIF (as a browser shows it) as a PNG");
  std::string gif_path, png_path;
  std::optional<int> index;
  app.add_option("gif", gif_path, "The recording")->check(CLI::ExistingFile)->required();
  app.add_option("png", png_path, "The PNG to write")->check(lander::cli::OutputFile())->required();
  app.add_option("--frame", index, "Frame index from 0; default: the last frame")
      ->check(lander::cli::Between(0, 100000000));
  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  std::vector<lander::render::RgbFrame> frames;
  lander::Status status = lander::render::ReadGif(gif_path, &frames);
  if (status.ok() && frames.empty()) {
    status = lander::Status::DataLoss(gif_path + " holds no frames");
  }
  const int chosen = index.value_or(static_cast<int>(frames.size()) - 1);
  if (status.ok() && (chosen < 0 || chosen >= static_cast<int>(frames.size()))) {
    status = lander::Status::InvalidArgument("--frame " + std::to_string(chosen) +
                                             " is outside 0.." + std::to_string(frames.size() - 1));
  }
  if (status.ok()) status = lander::render::WritePngFile(png_path, frames[chosen]);
  if (!status.ok()) {
    std::cerr << "lander-gif-frame: " << status.ToString() << std::endl;
    return 1;
  }
  std::cout << "frame " << chosen << " of " << frames.size() << " written to " << png_path
            << std::endl;
  return 0;
}
