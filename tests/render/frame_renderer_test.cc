// Copyright 2026 The Lunar Lander Service Authors.
//
// What a frame shows, pixel by pixel where Gymnasium's drawing is not anti-aliased, and the
// PNG codec around it.

#include "server/render/frame_renderer.h"

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "server/render/png_codec.h"
#include "server/sim/lunar_lander.h"

namespace lander::render {
namespace {

using Rgb = std::array<int, 3>;

Rgb At(const RgbFrame& f, int x, int y) {
  EXPECT_TRUE(x >= 0 && x < f.width && y >= 0 && y < f.height) << x << "," << y;
  if (!(x >= 0 && x < f.width && y >= 0 && y < f.height)) return {-1, -1, -1};
  const uint8_t* p = f.pixel(x, y);
  return {p[0], p[1], p[2]};
}

// The frame pixel of a world point (Gymnasium: x * 30, flipped y).
std::array<int, 2> PixelOf(const b2Vec2& p) {
  return {static_cast<int>(p.x * 30), 399 - static_cast<int>(p.y * 30)};
}

constexpr Rgb kBlack{0, 0, 0}, kWhite{255, 255, 255}, kYellow{204, 204, 0}, kLander{128, 102, 230};

TEST(FrameRendererTest, DrawsTheScene) {
  EnvOptions options;
  options.render = true;
  LunarLander env(options);
  env.Reset(4);
  StepResult r;
  // Free fall for a while: the lander starts at the top edge of the screen.
  for (int i = 0; i < 25; ++i) ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
  FrameRenderer renderer;
  RgbFrame frame;
  ASSERT_TRUE(renderer.Render(&env, &frame).ok());
  ASSERT_EQ(frame.width, 600);
  ASSERT_EQ(frame.height, 400);
  ASSERT_EQ(frame.pixels.size(), 600u * 400 * 3);

  EXPECT_EQ(At(frame, 5, 5), kBlack) << "sky";
  EXPECT_EQ(At(frame, 300, 395), kWhite) << "ground under the pad";
  // The pad lies at y = 3.3 m = 99 px: sky on row 399 - 99 = 300, ground from row 301.
  EXPECT_EQ(At(frame, 300, 300), kBlack);
  EXPECT_EQ(At(frame, 300, 301), kWhite);
  for (int x : {240, 360}) {
    EXPECT_EQ(At(frame, x, 280), kWhite) << "flag pole at " << x;
    EXPECT_EQ(At(frame, x + 5, 254), kYellow) << "flag at " << x;
    EXPECT_EQ(At(frame, x - 1, 280), kBlack) << "poles are one pixel wide";
  }
  // Terrain: a point well below the surface is ground, well above is sky.
  for (int i = 0; i < 11; ++i) {
    const int x = i < 10 ? i * 60 + 2 : 597;  // beside the flag poles at 240 and 360
    const int surface_row = 399 - static_cast<int>(env.terrain_y()[i] * 30);
    EXPECT_EQ(At(frame, x, std::min(399, surface_row + 3)), kWhite) << "chunk " << i;
    EXPECT_EQ(At(frame, x, surface_row - 3), kBlack) << "chunk " << i;
  }
  const auto [lx, ly] = PixelOf(env.lander_body()->GetWorldCenter());
  EXPECT_EQ(At(frame, lx, ly), kLander);
  for (const b2Body* leg : env.leg_bodies()) {
    const auto [x, y] = PixelOf(leg->GetPosition());
    EXPECT_EQ(At(frame, x, y), kLander) << "leg";
  }
}

TEST(FrameRendererTest, ParticlesFadeFrameByFrame) {
  EnvOptions options;
  options.render = true;
  LunarLander env(options);
  env.Reset(4);
  StepResult r;
  ASSERT_TRUE(env.StepDiscrete(2, &r).ok());
  // Let the particle fly clear of the lander (it leaves at about 35 m/s).
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(env.StepDiscrete(0, &r).ok());
  ASSERT_EQ(env.particles().size(), 1u);
  const b2Vec2 p = env.particles().front().body->GetPosition();
  ASSERT_GT(p.y, 3.5f) << "still in the air";
  const int x0 = static_cast<int>(p.x * 30);
  const int y0 = static_cast<int>(p.y * 30);

  FrameRenderer renderer;
  RgbFrame frame;
  // ttl 1 - 0.15: (int(255 * 1.0), int(255 * 0.425), same).
  ASSERT_TRUE(renderer.Render(&env, &frame).ok());
  const Rgb fresh{255, 108, 108};
  // pygame's radius-2 disc: 4 x 4 pixels without corners around the truncated centre.
  int painted = 0;
  for (int dy = -3; dy <= 2; ++dy) {
    for (int dx = -3; dx <= 2; ++dx) {
      const bool inside = dx >= -2 && dx <= 1 && dy >= -2 && dy <= 1 &&
                          !((dx == -2 || dx == 1) && (dy == -2 || dy == 1));
      const Rgb c = At(frame, x0 + dx, 399 - (y0 + dy));
      EXPECT_EQ(c == fresh, inside) << dx << "," << dy;
      painted += c == fresh;
    }
  }
  EXPECT_EQ(painted, 12);

  ASSERT_TRUE(renderer.Render(&env, &frame).ok());  // ttl 0.7: (216, 89, 89)
  EXPECT_EQ(At(frame, x0, 399 - y0), (Rgb{216, 89, 89}));

  // Draw shows the same state without ageing it.
  RgbFrame again;
  ASSERT_TRUE(renderer.Draw(env, &again).ok());
  EXPECT_EQ(again.pixels, frame.pixels);
  EXPECT_NEAR(env.particles().front().ttl, 0.7, 1e-12);
}

TEST(FrameRendererTest, NeedsAReset) {
  LunarLander env(EnvOptions{});
  FrameRenderer renderer;
  RgbFrame frame;
  EXPECT_EQ(renderer.Render(&env, &frame).code(), StatusCode::kFailedPrecondition);
}

TEST(PngCodecTest, RoundTripsAFrameExactly) {
  EnvOptions options;
  options.render = true;
  LunarLander env(options);
  env.Reset(9);
  FrameRenderer renderer;
  RgbFrame frame;
  ASSERT_TRUE(renderer.Render(&env, &frame).ok());
  std::string png;
  ASSERT_TRUE(EncodePng(frame, &png).ok());
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_LT(png.size(), 50'000u) << "a few flat colours compress well";
  RgbFrame decoded;
  ASSERT_TRUE(DecodePng(png, &decoded).ok());
  EXPECT_EQ(decoded.width, 600);
  EXPECT_EQ(decoded.height, 400);
  EXPECT_EQ(decoded.pixels, frame.pixels);
}

TEST(PngCodecTest, RejectsBadInput) {
  RgbFrame decoded;
  EXPECT_EQ(DecodePng("not a png", &decoded).code(), StatusCode::kDataLoss);
  RgbFrame bad;
  bad.width = 3;
  bad.height = 2;
  bad.pixels.resize(5);
  std::string png;
  EXPECT_EQ(EncodePng(bad, &png).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadPngFile("/nonexistent/frame.png", &decoded).code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace lander::render
