// Copyright 2026 The Lunar Lander Service Authors.

#include "server/render/png_codec.h"

#include <cairo.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>

namespace lander::render {
namespace {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;

Status CheckFrame(const RgbFrame& frame) {
  if (frame.width <= 0 || frame.height <= 0 ||
      frame.pixels.size() != static_cast<size_t>(frame.width) * frame.height * 3) {
    return Status::InvalidArgument(
        "frame of " + std::to_string(frame.width) + " x " + std::to_string(frame.height) +
        " with " + std::to_string(frame.pixels.size()) + " bytes is not width x height x 3 RGB");
  }
  return Status::Ok();
}

Status ToSurface(const RgbFrame& frame, Surface* out) {
  LANDER_RETURN_IF_ERROR(CheckFrame(frame));
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, frame.width, frame.height));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    return Status::Internal(std::string("cairo: ") +
                            cairo_status_to_string(cairo_surface_status(surface.get())));
  }
  cairo_surface_flush(surface.get());
  unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  const uint8_t* src = frame.pixels.data();
  for (int y = 0; y < frame.height; ++y) {
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(y) * stride);
    for (int x = 0; x < frame.width; ++x, src += 3) {
      row[x] = (uint32_t{src[0]} << 16) | (uint32_t{src[1]} << 8) | src[2];
    }
  }
  cairo_surface_mark_dirty(surface.get());
  *out = std::move(surface);
  return Status::Ok();
}

Status FromSurface(cairo_surface_t* surface, RgbFrame* frame) {
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    return Status::DataLoss(std::string("not a readable PNG: ") +
                            cairo_status_to_string(cairo_surface_status(surface)));
  }
  const cairo_format_t format = cairo_image_surface_get_format(surface);
  if (format != CAIRO_FORMAT_RGB24 && format != CAIRO_FORMAT_ARGB32) {
    // Cairo hands out grey PNGs as RGB24 and 16-bit ones as 8-bit; anything else is unexpected.
    return Status::DataLoss("PNG decoded to an unsupported Cairo format " +
                            std::to_string(static_cast<int>(format)));
  }
  cairo_surface_flush(surface);
  frame->Resize(cairo_image_surface_get_width(surface), cairo_image_surface_get_height(surface));
  const unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  uint8_t* dst = frame->pixels.data();
  for (int y = 0; y < frame->height; ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
    for (int x = 0; x < frame->width; ++x) {
      // ARGB32 is premultiplied, which is the colour composited over black.
      const uint32_t p = row[x];
      *dst++ = static_cast<uint8_t>(p >> 16);
      *dst++ = static_cast<uint8_t>(p >> 8);
      *dst++ = static_cast<uint8_t>(p);
    }
  }
  return Status::Ok();
}

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

struct Reader {
  std::string_view rest;
};

cairo_status_t ReadFromView(void* closure, unsigned char* data, unsigned int length) {
  auto* reader = static_cast<Reader*>(closure);
  if (reader->rest.size() < length) return CAIRO_STATUS_READ_ERROR;
  std::memcpy(data, reader->rest.data(), length);
  reader->rest.remove_prefix(length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

Status EncodePng(const RgbFrame& frame, std::string* png) {
  Surface surface;
  LANDER_RETURN_IF_ERROR(ToSurface(frame, &surface));
  png->clear();
  const cairo_status_t status =
      cairo_surface_write_to_png_stream(surface.get(), AppendToString, png);
  if (status != CAIRO_STATUS_SUCCESS) {
    return Status::Internal(std::string("PNG encoding failed: ") + cairo_status_to_string(status));
  }
  return Status::Ok();
}

Status DecodePng(std::string_view png, RgbFrame* frame) {
  Reader reader{png};
  Surface surface(cairo_image_surface_create_from_png_stream(ReadFromView, &reader));
  return FromSurface(surface.get(), frame);
}

Status WritePngFile(const std::string& path, const RgbFrame& frame) {
  std::string png;
  LANDER_RETURN_IF_ERROR(EncodePng(frame, &png));
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file.write(png.data(), static_cast<std::streamsize>(png.size()));
  file.close();
  if (!file) return Status::Internal("cannot write the PNG file " + path);
  return Status::Ok();
}

Status ReadPngFile(const std::string& path, RgbFrame* frame) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return Status::NotFound("cannot open the PNG file " + path);
  const std::string png((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  Status status = DecodePng(png, frame);
  if (!status.ok()) return Status(status.code(), path + ": " + status.message());
  return Status::Ok();
}

}  // namespace lander::render
