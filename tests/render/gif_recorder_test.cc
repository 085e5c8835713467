// Copyright 2026 The Lunar Lander Service Authors.
//
// GIF recordings read back with giflib's decoder: frames come back with the scene's colours
// exact, frames store only what changed, the timing holds, and the file loops forever.

#include "server/render/gif_recorder.h"

#include <gif_lib.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "server/render/frame_renderer.h"
#include "server/sim/heuristic.h"
#include "server/sim/lunar_lander.h"

namespace lander::render {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("lander_render_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

struct Decoded {
  int width = 0, height = 0;
  bool loops_forever = false;
  std::vector<RgbFrame> frames;  // what a viewer sees after each image (ReadGif)
  std::vector<int> delays_cs;
  std::vector<int> image_areas;  // width x height of each stored image
};

// The frames as ReadGif plays them, plus what the file says about looping, timing and the
// area each image stores.
Decoded Decode(const std::string& path) {
  Decoded out;
  const Status read = ReadGif(path, &out.frames);
  EXPECT_TRUE(read.ok()) << read.ToString();
  int error = 0;
  GifFileType* gif = DGifOpenFileName(path.c_str(), &error);
  EXPECT_NE(gif, nullptr) << GifErrorString(error);
  if (gif == nullptr) return out;
  EXPECT_EQ(DGifSlurp(gif), GIF_OK) << GifErrorString(gif->Error);
  out.width = gif->SWidth;
  out.height = gif->SHeight;
  EXPECT_EQ(gif->ImageCount, static_cast<int>(out.frames.size()));
  for (int i = 0; i < gif->ImageCount; ++i) {
    const SavedImage& image = gif->SavedImages[i];
    for (int e = 0; e < image.ExtensionBlockCount; ++e) {
      const ExtensionBlock& block = image.ExtensionBlocks[e];
      if (block.Function == APPLICATION_EXT_FUNC_CODE && block.ByteCount == 11 &&
          std::memcmp(block.Bytes, "NETSCAPE2.0", 11) == 0 && e + 1 < image.ExtensionBlockCount) {
        const ExtensionBlock& data = image.ExtensionBlocks[e + 1];
        out.loops_forever = data.ByteCount == 3 && data.Bytes[1] == 0 && data.Bytes[2] == 0;
      }
    }
    GraphicsControlBlock gcb{};
    EXPECT_EQ(DGifSavedExtensionToGCB(gif, i, &gcb), GIF_OK);
    EXPECT_EQ(gcb.DisposalMode, DISPOSE_DO_NOT);
    out.delays_cs.push_back(gcb.DelayTime);
    out.image_areas.push_back(image.ImageDesc.Width * image.ImageDesc.Height);
  }
  DGifCloseFile(gif, &error);
  return out;
}

// Flies the heuristic on seed 1 for 80 steps, adding every other frame to `recorder`, and
// returns the frames added.
std::vector<RgbFrame> RecordHeuristicFlight(GifRecorder* recorder) {
  EnvOptions options;
  options.render = true;
  LunarLander env(options);
  Observation obs = env.Reset(1);
  FrameRenderer renderer;
  std::vector<RgbFrame> recorded;
  for (int t = 0; t < 80; ++t) {
    StepResult r;
    EXPECT_TRUE(env.StepDiscrete(HeuristicDiscreteAction(obs), &r).ok());
    obs = r.observation;
    if (t % 2 != 0) continue;
    RgbFrame frame;
    EXPECT_TRUE(renderer.Render(&env, &frame).ok());
    EXPECT_TRUE(recorder->AddFrame(frame).ok());
    recorded.push_back(frame);
  }
  return recorded;
}

struct FrameDifference {
  long pixels = 0;
  long inexact = 0;
  int max_channel_error = 0;
};

// Compares the decoded frames with the recorded ones pixel by pixel. The scene's area colours
// must come back exactly; only rare anti-aliasing blends (the lander's 1-px outline among
// them) may be quantised, in frames whose changed pixels hold more than 255 colours.
FrameDifference CompareWithScene(const std::vector<RgbFrame>& recorded, const Decoded& gif) {
  const std::vector<std::array<uint8_t, 3>> scene = {
      {0, 0, 0}, {255, 255, 255}, {128, 102, 230}, {204, 204, 0}, {255, 108, 108}};
  FrameDifference d;
  for (size_t i = 0; i < recorded.size(); ++i) {
    for (int y = 0; y < recorded[i].height; ++y) {
      for (int x = 0; x < recorded[i].width; ++x) {
        const uint8_t* want = recorded[i].pixel(x, y);
        const uint8_t* got = gif.frames[i].pixel(x, y);
        ++d.pixels;
        if (std::memcmp(want, got, 3) == 0) continue;
        ++d.inexact;
        for (int c = 0; c < 3; ++c) {
          d.max_channel_error = std::max(d.max_channel_error, std::abs(want[c] - got[c]));
        }
        for (const auto& colour : scene) {
          if (std::memcmp(want, colour.data(), 3) != 0) continue;
          ADD_FAILURE() << "scene colour lost in frame " << i << " at " << x << "," << y << ": got "
                        << int{got[0]} << "," << int{got[1]} << "," << int{got[2]} << " want "
                        << int{want[0]} << "," << int{want[1]} << "," << int{want[2]};
          return d;
        }
      }
    }
  }
  return d;
}

TEST(GifRecorderTest, RecordsALanding) {
  const std::string path = TempPath("landing.gif");
  std::unique_ptr<GifRecorder> recorder;
  ASSERT_TRUE(GifRecorder::Open(path, 600, 400, 4, &recorder).ok());
  std::vector<RgbFrame> recorded = RecordHeuristicFlight(recorder.get());
  ASSERT_FALSE(recorded.empty());
  recorded.push_back(recorded.back());  // an unchanged frame still takes its time slot
  ASSERT_TRUE(recorder->AddFrame(recorded.back()).ok());
  EXPECT_EQ(recorder->frames(), static_cast<int>(recorded.size()));
  ASSERT_TRUE(recorder->Close().ok());
  EXPECT_TRUE(recorder->Close().ok()) << "idempotent";
  EXPECT_EQ(recorder->AddFrame(recorded[0]).code(), StatusCode::kFailedPrecondition);

  const Decoded gif = Decode(path);
  EXPECT_EQ(gif.width, 600);
  EXPECT_EQ(gif.height, 400);
  EXPECT_TRUE(gif.loops_forever);
  ASSERT_EQ(gif.frames.size(), recorded.size());
  for (const int delay : gif.delays_cs) EXPECT_EQ(delay, 4);
  const FrameDifference d = CompareWithScene(recorded, gif);
  std::printf("inexact pixels %ld of %ld (%.4f%%), max channel error %d\n", d.inexact, d.pixels,
              100.0 * d.inexact / d.pixels, d.max_channel_error);
  EXPECT_LT(d.inexact, d.pixels / 1000);
  EXPECT_LE(d.max_channel_error, 16);  // measured 7
  EXPECT_EQ(gif.image_areas[0], 600 * 400);
  long stored = 0;
  for (size_t i = 1; i < recorded.size(); ++i) stored += gif.image_areas[i];
  std::printf("%zu frames, %ju bytes, later frames store %.1f%% of their pixels\n", recorded.size(),
              static_cast<uintmax_t>(std::filesystem::file_size(path)),
              100.0 * stored / (600.0 * 400 * (recorded.size() - 1)));
  EXPECT_LT(stored, 600L * 400 * (recorded.size() - 1) / 2) << "frames store what moved";
  EXPECT_EQ(gif.image_areas.back(), 1);
  std::filesystem::remove(path);
}

TEST(GifRecorderTest, ManyColoursMapToTheNearest) {
  const std::string path = TempPath("gradient.gif");
  std::unique_ptr<GifRecorder> recorder;
  ASSERT_TRUE(GifRecorder::Open(path, 64, 64, 10, &recorder).ok());
  // 4096 distinct colours, and one colour covering half the frame.
  RgbFrame frame;
  frame.Resize(64, 64);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      uint8_t* p = frame.pixels.data() + (y * 64 + x) * 3;
      if (x < 32) {
        p[0] = 10, p[1] = 200, p[2] = 30;
      } else {
        p[0] = static_cast<uint8_t>(x * 4), p[1] = static_cast<uint8_t>(y * 4),
        p[2] = static_cast<uint8_t>((x + y) * 2);
      }
    }
  }
  ASSERT_TRUE(recorder->AddFrame(frame).ok());
  ASSERT_TRUE(recorder->Close().ok());
  const Decoded gif = Decode(path);
  ASSERT_EQ(gif.frames.size(), 1u);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 32; ++x) {
      ASSERT_EQ(std::memcmp(gif.frames[0].pixel(x, y), frame.pixel(x, y), 3), 0)
          << "the dominant colour is exact";
    }
  }
  double error = 0;
  for (size_t i = 0; i < frame.pixels.size(); ++i) {
    error += std::abs(int{gif.frames[0].pixels[i]} - frame.pixels[i]);
  }
  EXPECT_LT(error / frame.pixels.size(), 8.0) << "the rest maps to close palette colours";
  std::filesystem::remove(path);
}

TEST(GifRecorderTest, RejectsBadArguments) {
  std::unique_ptr<GifRecorder> recorder;
  EXPECT_EQ(GifRecorder::Open("/nonexistent-dir/x.gif", 10, 10, 4, &recorder).code(),
            StatusCode::kInternal);
  EXPECT_EQ(GifRecorder::Open(TempPath("bad.gif"), 0, 10, 4, &recorder).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(GifRecorder::Open(TempPath("bad.gif"), 10, 10, 0, &recorder).code(),
            StatusCode::kInvalidArgument);
  std::vector<RgbFrame> frames;
  EXPECT_EQ(ReadGif("/nonexistent-dir/x.gif", &frames).code(), StatusCode::kNotFound);
  const std::string path = TempPath("size.gif");
  ASSERT_TRUE(GifRecorder::Open(path, 10, 10, 4, &recorder).ok());
  RgbFrame wrong;
  wrong.Resize(11, 10);
  EXPECT_EQ(recorder->AddFrame(wrong).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(recorder->Close().ok());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace lander::render
