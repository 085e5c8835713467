// Copyright 2026 The Lunar Lander Service Authors.
//
// Mirrors LunarLander.render() of gymnasium/envs/box2d/lunar_lander.py. pygame draws on a
// surface in env pixels (metres x SCALE, y up) and flips it at the end; pygame puts integer
// coordinates at pixel centres, Cairo at pixel corners, hence the half-pixel shift in ToDevice.
// What pygame fills without anti-aliasing (polygon interiors, particles, flag poles) is filled
// here without it too; what it anti-aliases (gfxdraw.aapolygon, draw.aalines) is a 1-px
// anti-aliased Cairo stroke.

#include "server/render/frame_renderer.h"

#include <box2d/box2d.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

namespace lander::render {
namespace {

constexpr double kScale = 30.0;  // env pixels per metre
constexpr int kChunks = 11;
constexpr double kTerrainStep = FrameRenderer::kWidth / kScale / (kChunks - 1);  // chunk_x step
constexpr double kWorldHeight = FrameRenderer::kHeight / kScale;

struct Color {
  int r, g, b;
};
constexpr Color kSky{0, 0, 0};
constexpr Color kGround{255, 255, 255};
constexpr Color kBodyFill{128, 102, 230};   // lander and legs, color1
constexpr Color kBodyOutline{77, 77, 128};  // color2
constexpr Color kFlag{204, 204, 0};
constexpr Color kFlagPole{255, 255, 255};

struct Point {
  double x, y;
};

// An env-pixel point (y up) in Cairo device space (y down, pixel corners at integers).
Point ToDevice(double x, double y) { return {x + 0.5, (FrameRenderer::kHeight - 1) - y + 0.5}; }

void SetColor(cairo_t* cr, Color c) {
  cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0);
}

void PolygonPath(cairo_t* cr, std::span<const Point> env_pixels) {
  cairo_new_path(cr);
  for (const Point& p : env_pixels) {
    const Point d = ToDevice(p.x, p.y);
    cairo_line_to(cr, d.x, d.y);
  }
  cairo_close_path(cr);
}

// pygame.draw.polygon(fill) + gfxdraw.aapolygon(fill) [+ draw.aalines(outline, closed)]. The
// first two take integer vertices (pygame truncates the floats it is given), draw.aalines
// takes them as they are.
void DrawPolygon(cairo_t* cr, std::span<const Point> env_pixels, Color fill, const Color* outline) {
  std::array<Point, b2_maxPolygonVertices> truncated{};
  for (size_t i = 0; i < env_pixels.size(); ++i) {
    truncated[i] = {std::trunc(env_pixels[i].x), std::trunc(env_pixels[i].y)};
  }
  PolygonPath(cr, std::span(truncated.data(), env_pixels.size()));
  SetColor(cr, fill);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  cairo_fill_preserve(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
  cairo_stroke(cr);
  if (outline != nullptr) {
    PolygonPath(cr, env_pixels);
    SetColor(cr, *outline);
    cairo_stroke(cr);
  }
}

// A pixel of the pre-flip pygame surface, as a device-space rectangle.
void PixelRect(cairo_t* cr, int x, int y, int w, int h) {
  cairo_rectangle(cr, x, FrameRenderer::kHeight - (y + h), w, h);
}

// pygame.draw.circle with radius 2 at an integer centre: a 4 x 4 block without its corners,
// spanning x0 - 2 .. x0 + 1 and y0 - 2 .. y0 + 1 (pygame's even-diameter convention).
void DrawParticle(cairo_t* cr, int x0, int y0, Color c) {
  cairo_new_path(cr);
  PixelRect(cr, x0 - 2, y0 - 1, 4, 2);
  PixelRect(cr, x0 - 1, y0 - 2, 2, 4);
  SetColor(cr, c);
  cairo_fill(cr);
}

int ColorByte(double fraction) { return std::clamp(static_cast<int>(fraction * 255), 0, 255); }

// Gymnasium's particle colour: int(max(0.2, 0.15 + ttl) * 255), int(max(0.2, 0.5 * ttl) * 255)
// twice (fill and outline are the same).
Color ParticleColor(double ttl) {
  const int gb = ColorByte(std::max(0.2, 0.5 * ttl));
  return {ColorByte(std::max(0.2, 0.15 + ttl)), gb, gb};
}

void DrawBody(cairo_t* cr, const b2Body& body) {
  for (const b2Fixture* f = body.GetFixtureList(); f != nullptr; f = f->GetNext()) {
    if (f->GetType() != b2Shape::e_polygon) continue;
    const auto* shape = static_cast<const b2PolygonShape*>(f->GetShape());
    std::array<Point, b2_maxPolygonVertices> path{};
    for (int i = 0; i < shape->m_count; ++i) {
      const b2Vec2 v = b2Mul(body.GetTransform(), shape->m_vertices[i]);
      path[i] = {v.x * kScale, v.y * kScale};
    }
    DrawPolygon(cr, std::span(path.data(), shape->m_count), kBodyFill, &kBodyOutline);
  }
}

// The sky above each terrain segment; the ground below stays white.
void DrawSky(cairo_t* cr, const std::array<double, kChunks>& terrain) {
  for (int i = 0; i + 1 < kChunks; ++i) {
    const double x1 = kTerrainStep * i * kScale;
    const double x2 = kTerrainStep * (i + 1) * kScale;
    const std::array<Point, 4> sky = {
        Point{x1, terrain[i] * kScale}, Point{x2, terrain[i + 1] * kScale},
        Point{x2, kWorldHeight * kScale}, Point{x1, kWorldHeight * kScale}};
    DrawPolygon(cr, sky, kSky, nullptr);
  }
}

// One flag: its white pole standing on the helipad at `helipad_x` (metres), the yellow pennant
// at the top.
void DrawFlag(cairo_t* cr, double helipad_x) {
  const double x = helipad_x * kScale;
  const double flag_y1 = LunarLander::kHelipadY * kScale;
  const double flag_y2 = flag_y1 + 50;
  // pygame.draw.line takes integer end points: a 1-px column, both ends included.
  const int pole_x = static_cast<int>(x);
  const int pole_y1 = static_cast<int>(flag_y1);
  const int pole_y2 = static_cast<int>(flag_y2);
  cairo_new_path(cr);
  PixelRect(cr, pole_x, pole_y1, 1, pole_y2 - pole_y1 + 1);
  SetColor(cr, kFlagPole);
  cairo_fill(cr);
  const std::array<Point, 3> flag = {Point{x, flag_y2}, Point{x, flag_y2 - 10},
                                     Point{x + 25, flag_y2 - 5}};
  DrawPolygon(cr, flag, kFlag, nullptr);
}

// The whole scene, back to front, in Gymnasium's order.
void DrawScene(cairo_t* cr, const LunarLander& env) {
  SetColor(cr, kGround);
  cairo_paint(cr);
  DrawSky(cr, env.terrain_y());
  for (const LunarLander::Particle& particle : env.particles()) {
    const b2Vec2 p = particle.body->GetPosition();
    DrawParticle(cr, static_cast<int>(p.x * kScale), static_cast<int>(p.y * kScale),
                 ParticleColor(particle.ttl));
  }
  DrawBody(cr, *env.lander_body());
  for (const b2Body* leg : env.leg_bodies()) DrawBody(cr, *leg);
  // Gymnasium redraws the flags after every body, so they end up on top.
  for (const double helipad_x :
       {kTerrainStep * (kChunks / 2 - 1), kTerrainStep * (kChunks / 2 + 1)}) {
    DrawFlag(cr, helipad_x);
  }
}

// Copies the flushed RGB24 `surface` (kWidth x kHeight) into `out` as packed RGB bytes.
void CopyPixels(cairo_surface_t* surface, RgbFrame* out) {
  out->Resize(FrameRenderer::kWidth, FrameRenderer::kHeight);
  const unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  uint8_t* dst = out->pixels.data();
  for (int y = 0; y < FrameRenderer::kHeight; ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
    for (int x = 0; x < FrameRenderer::kWidth; ++x) {
      const uint32_t p = row[x];  // CAIRO_FORMAT_RGB24: 0x00RRGGBB in native endianness
      *dst++ = static_cast<uint8_t>(p >> 16);
      *dst++ = static_cast<uint8_t>(p >> 8);
      *dst++ = static_cast<uint8_t>(p);
    }
  }
}

// INTERNAL, naming what Cairo reported.
Status CairoError(cairo_status_t status) {
  return Status::Internal(std::string("cairo: ") + cairo_status_to_string(status));
}

}  // namespace

struct FrameRenderer::Canvas {
  Canvas()
      : surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, kWidth, kHeight)),
        cr(cairo_create(surface)) {
    cairo_set_line_width(cr, 1.0);
  }
  ~Canvas() {
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
  }
  cairo_surface_t* surface;
  cairo_t* cr;
};

FrameRenderer::FrameRenderer() : canvas_(std::make_unique<Canvas>()) {}
FrameRenderer::~FrameRenderer() = default;

Status FrameRenderer::Render(LunarLander* env, RgbFrame* out) {
  if (!env->has_reset()) {
    return Status::FailedPrecondition("render before reset: reset the env to get a frame");
  }
  env->AgeParticles();
  return Draw(*env, out);
}

Status FrameRenderer::Draw(const LunarLander& env, RgbFrame* out) {
  if (!env.has_reset()) {
    return Status::FailedPrecondition("render before reset: reset the env to get a frame");
  }
  cairo_t* cr = canvas_->cr;
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) return CairoError(cairo_status(cr));
  DrawScene(cr, env);
  cairo_surface_flush(canvas_->surface);
  if (cairo_surface_status(canvas_->surface) != CAIRO_STATUS_SUCCESS) {
    return CairoError(cairo_surface_status(canvas_->surface));
  }
  CopyPixels(canvas_->surface, out);
  return Status::Ok();
}

}  // namespace lander::render
