// Copyright 2026 The Lunar Lander Service Authors.

#include "server/render/gif_recorder.h"

#include <fcntl.h>
#include <gif_lib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <unordered_map>
#include <utility>
#include <vector>

namespace lander::render {
namespace {

// One palette slot stays free for the transparent "unchanged" index.
constexpr int kMaxColors = 255;
// Past kMaxColors, this many of the most frequent colours keep exact palette entries.
constexpr int kExactWhenQuantising = 127;

uint32_t Key(const uint8_t* rgb) {
  return (uint32_t{rgb[0]} << 16) | (uint32_t{rgb[1]} << 8) | rgb[2];
}

struct MapDeleter {
  void operator()(ColorMapObject* map) const { GifFreeMapObject(map); }
};

// The pixels of `frame` that differ from `previous` (every pixel of the first frame).
struct ChangedPixels {
  const RgbFrame& frame;
  const RgbFrame& previous;
  bool first;

  // A pixel the caller did not change stays transparent: the viewer keeps what it showed.
  bool changed(int x, int y) const {
    return first || std::memcmp(frame.pixel(x, y), previous.pixel(x, y), 3) != 0;
  }
};

// Inclusive pixel bounds.
struct Rect {
  int left, top, right, bottom;
  int width() const { return right - left + 1; }
  int height() const { return bottom - top + 1; }
};

// The rectangle that changed (a 1 x 1 transparent patch if nothing did, to keep the timing).
Rect ChangedRect(const ChangedPixels& diff) {
  const int width = diff.frame.width, height = diff.frame.height;
  Rect r{width, height, 0, 0};
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!diff.changed(x, y)) continue;
      r.left = std::min(r.left, x);
      r.right = std::max(r.right, x);
      r.top = std::min(r.top, y);
      r.bottom = std::max(r.bottom, y);
    }
  }
  if (r.left > r.right) r = Rect{0, 0, 0, 0};
  return r;
}

// (colour key, pixel count) of each colour the changed pixels in `rect` hold, most frequent
// first; ties go to the lower key, so the palette does not depend on hash order.
std::vector<std::pair<uint32_t, int>> ColorsByCount(const ChangedPixels& diff, const Rect& rect) {
  std::unordered_map<uint32_t, int> counts;
  for (int y = rect.top; y <= rect.bottom; ++y) {
    for (int x = rect.left; x <= rect.right; ++x) {
      if (diff.changed(x, y)) ++counts[Key(diff.frame.pixel(x, y))];
    }
  }
  std::vector<std::pair<uint32_t, int>> by_count(counts.begin(), counts.end());
  std::sort(by_count.begin(), by_count.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  return by_count;
}

struct Palette {
  std::vector<GifColorType> colors;
  std::unordered_map<uint32_t, GifPixelType> index;  // colour key -> entry in `colors`
};

// Gives each of the first `count` colours of `by_count` its own exact entry.
void AddExactColors(const std::vector<std::pair<uint32_t, int>>& by_count, int count,
                    Palette* palette) {
  for (int i = 0; i < count; ++i) {
    const uint32_t c = by_count[i].first;
    palette->index[c] = static_cast<GifPixelType>(palette->colors.size());
    palette->colors.push_back(GifColorType{static_cast<GifByteType>(c >> 16),
                                           static_cast<GifByteType>(c >> 8),
                                           static_cast<GifByteType>(c)});
  }
}

// Maps the colours of `by_count` past the first `exact_colors` onto the palette slots left
// (all but the transparent one) with giflib's median-cut quantiser. False if giflib fails.
bool AddQuantisedColors(const std::vector<std::pair<uint32_t, int>>& by_count, int exact_colors,
                        Palette* palette) {
  // One entry per rare pixel, so the quantiser weighs colours by how often they appear.
  std::vector<GifByteType> red, green, blue;
  std::vector<uint32_t> keys;
  for (size_t i = exact_colors; i < by_count.size(); ++i) {
    const uint32_t c = by_count[i].first;
    for (int n = 0; n < by_count[i].second; ++n) {
      red.push_back(static_cast<GifByteType>(c >> 16));
      green.push_back(static_cast<GifByteType>(c >> 8));
      blue.push_back(static_cast<GifByteType>(c));
      keys.push_back(c);
    }
  }
  int size = kMaxColors - exact_colors;
  std::vector<GifColorType> rare_palette(size);
  std::vector<GifByteType> assigned(keys.size());
  if (GifQuantizeBuffer(static_cast<unsigned>(keys.size()), 1, &size, red.data(), green.data(),
                        blue.data(), assigned.data(), rare_palette.data()) == GIF_ERROR) {
    return false;
  }
  for (size_t i = 0; i < keys.size(); ++i) {
    palette->index.emplace(keys[i], static_cast<GifPixelType>(exact_colors + assigned[i]));
  }
  palette->colors.insert(palette->colors.end(), rare_palette.begin(), rare_palette.begin() + size);
  return true;
}

// The palette: every colour if they fit. Otherwise the most frequent colours stay exact (the
// scene's own colours: sky, ground, lander, flags, particles) and the rare rest, blends from
// anti-aliasing, share the other slots through giflib's median-cut quantiser. False if the
// quantiser fails.
bool BuildPalette(const ChangedPixels& diff, const Rect& rect, Palette* palette) {
  const std::vector<std::pair<uint32_t, int>> by_count = ColorsByCount(diff, rect);
  const bool exact = static_cast<int>(by_count.size()) <= kMaxColors;
  const int exact_colors = exact ? static_cast<int>(by_count.size()) : kExactWhenQuantising;
  AddExactColors(by_count, exact_colors, palette);
  return exact || AddQuantisedColors(by_count, exact_colors, palette);
}

// Pads `colors` with black to the power-of-two size GIF colour maps have, keeping one slot
// past them free for the transparent index. Null if giflib is out of memory.
std::unique_ptr<ColorMapObject, MapDeleter> PaddedColorMap(std::vector<GifColorType>* colors) {
  const int transparent = static_cast<int>(colors->size());
  int map_size = 2;
  while (map_size < transparent + 1) map_size *= 2;
  colors->resize(map_size, GifColorType{0, 0, 0});
  return std::unique_ptr<ColorMapObject, MapDeleter>(GifMakeMapObject(map_size, colors->data()));
}

// The frame's graphics control extension: its delay and its transparent index
// (NO_TRANSPARENT_COLOR for none). GIF_ERROR if giflib fails.
int PutTiming(GifFileType* gif, int delay_cs, int transparent_color) {
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;  // later frames draw over this one
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay_cs;
  gcb.TransparentColor = transparent_color;
  GifByteType extension[4];
  const size_t extension_len = EGifGCBToExtension(&gcb, extension);
  return EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(extension_len), extension);
}

// Writes the rectangle's pixels as palette indices, `transparent` where nothing changed.
// GIF_ERROR if giflib fails.
int PutPixels(GifFileType* gif, const ChangedPixels& diff, const Rect& rect,
              const std::unordered_map<uint32_t, GifPixelType>& index, int transparent) {
  std::vector<GifPixelType> line(rect.width());
  for (int y = rect.top; y <= rect.bottom; ++y) {
    for (int x = rect.left; x <= rect.right; ++x) {
      line[x - rect.left] = diff.changed(x, y) ? index.at(Key(diff.frame.pixel(x, y)))
                                               : static_cast<GifPixelType>(transparent);
    }
    if (EGifPutLine(gif, line.data(), rect.width()) == GIF_ERROR) return GIF_ERROR;
  }
  return GIF_OK;
}

}  // namespace

Status GifRecorder::Open(const std::string& path, int width, int height, int delay_cs,
                         std::unique_ptr<GifRecorder>* out) {
  if (width < 1 || width > 65535 || height < 1 || height > 65535) {
    return Status::InvalidArgument("GIF size " + std::to_string(width) + " x " +
                                   std::to_string(height) + " is outside 1..65535");
  }
  if (delay_cs < 1 || delay_cs > 65535) {
    return Status::InvalidArgument("GIF frame delay " + std::to_string(delay_cs) +
                                   " cs is outside 1..65535 hundredths of a second");
  }
  // giflib would create the file 0600; a recording is meant to be shared.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return Status::Internal("cannot create the GIF file " + path + ": " + std::strerror(errno));
  }
  int error = 0;
  GifFileType* gif = EGifOpenFileHandle(fd, &error);  // owns fd from here on
  if (gif == nullptr) {
    ::close(fd);
    return Status::Internal("cannot create the GIF file " + path + ": " + GifErrorString(error));
  }
  std::unique_ptr<GifRecorder> recorder(new GifRecorder(path, gif, width, height, delay_cs));
  EGifSetGifVersion(gif, /*gif89=*/true);
  if (EGifPutScreenDesc(gif, width, height, 8, 0, nullptr) == GIF_ERROR) {
    return recorder->GifError("writing the screen descriptor", gif->Error);
  }
  // The NETSCAPE2.0 extension: loop forever (count 0), as browsers expect of an animation.
  static constexpr char kNetscape[] = "NETSCAPE2.0";
  const unsigned char loop_forever[3] = {1, 0, 0};
  if (EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
      EGifPutExtensionBlock(gif, 11, kNetscape) == GIF_ERROR ||
      EGifPutExtensionBlock(gif, 3, loop_forever) == GIF_ERROR ||
      EGifPutExtensionTrailer(gif) == GIF_ERROR) {
    return recorder->GifError("writing the loop extension", gif->Error);
  }
  *out = std::move(recorder);
  return Status::Ok();
}

GifRecorder::GifRecorder(std::string path, GifFileType* gif, int width, int height, int delay_cs)
    : path_(std::move(path)), gif_(gif), width_(width), height_(height), delay_cs_(delay_cs) {
  previous_.Resize(width, height);
}

GifRecorder::~GifRecorder() { (void)Close(); }

Status GifRecorder::GifError(const std::string& what, int code) const {
  return Status::Internal("GIF " + path_ + ": " + what + " failed: " + GifErrorString(code));
}

Status GifRecorder::AddFrame(const RgbFrame& frame) {
  if (gif_ == nullptr) return Status::FailedPrecondition("GIF " + path_ + " is already closed");
  if (frame.width != width_ || frame.height != height_ ||
      frame.pixels.size() != static_cast<size_t>(width_) * height_ * 3) {
    return Status::InvalidArgument("frame of " + std::to_string(frame.width) + " x " +
                                   std::to_string(frame.height) + " does not fit the GIF's " +
                                   std::to_string(width_) + " x " + std::to_string(height_));
  }
  const ChangedPixels diff{frame, previous_, /*first=*/frames_ == 0};
  const Rect rect = ChangedRect(diff);
  Palette palette;
  if (!BuildPalette(diff, rect, &palette)) {
    return Status::Internal("GIF " + path_ + ": colour quantisation failed");
  }
  const int transparent = static_cast<int>(palette.colors.size());
  const std::unique_ptr<ColorMapObject, MapDeleter> map = PaddedColorMap(&palette.colors);
  if (map == nullptr) return Status::Internal("GIF " + path_ + ": out of memory for a palette");

  if (PutTiming(gif_, delay_cs_, diff.first ? NO_TRANSPARENT_COLOR : transparent) == GIF_ERROR) {
    return GifError("writing a frame's timing", gif_->Error);
  }
  if (EGifPutImageDesc(gif_, rect.left, rect.top, rect.width(), rect.height(),
                       /*Interlace=*/false, map.get()) == GIF_ERROR) {
    return GifError("writing a frame header", gif_->Error);
  }
  if (PutPixels(gif_, diff, rect, palette.index, transparent) == GIF_ERROR) {
    return GifError("writing frame pixels", gif_->Error);
  }
  previous_.pixels = frame.pixels;
  ++frames_;
  return Status::Ok();
}

Status GifRecorder::Close() {
  if (gif_ == nullptr) return Status::Ok();
  int error = 0;
  const int result = EGifCloseFile(std::exchange(gif_, nullptr), &error);
  if (result == GIF_ERROR) return GifError("closing the file", error);
  return Status::Ok();
}

Status ReadGif(const std::string& path, std::vector<RgbFrame>* frames) {
  frames->clear();
  int error = 0;
  GifFileType* gif = DGifOpenFileName(path.c_str(), &error);
  if (gif == nullptr) {
    return Status::NotFound("cannot open the GIF file " + path + ": " + GifErrorString(error));
  }
  struct Closer {
    GifFileType* gif;
    ~Closer() {
      int ignored = 0;
      DGifCloseFile(gif, &ignored);
    }
  } closer{gif};
  if (DGifSlurp(gif) == GIF_ERROR) {
    return Status::DataLoss("GIF " + path + " is not readable: " + GifErrorString(gif->Error));
  }
  RgbFrame screen;  // starts black, as the background of our recordings
  screen.Resize(gif->SWidth, gif->SHeight);
  for (int i = 0; i < gif->ImageCount; ++i) {
    const SavedImage& image = gif->SavedImages[i];
    const GifImageDesc& d = image.ImageDesc;
    GraphicsControlBlock gcb{};
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    if (DGifSavedExtensionToGCB(gif, i, &gcb) == GIF_ERROR) gcb.DisposalMode = DISPOSAL_UNSPECIFIED;
    const ColorMapObject* map = d.ColorMap != nullptr ? d.ColorMap : gif->SColorMap;
    if (map == nullptr || d.Left + d.Width > screen.width || d.Top + d.Height > screen.height) {
      return Status::DataLoss("GIF " + path + ": image " + std::to_string(i) +
                              " has no palette or lies outside the screen");
    }
    const RgbFrame before = gcb.DisposalMode == DISPOSE_PREVIOUS ? screen : RgbFrame{};
    for (int y = 0; y < d.Height; ++y) {
      for (int x = 0; x < d.Width; ++x) {
        const int index = image.RasterBits[y * d.Width + x];
        if (index == gcb.TransparentColor || index >= map->ColorCount) continue;
        uint8_t* dst =
            screen.pixels.data() + (static_cast<size_t>(d.Top + y) * screen.width + d.Left + x) * 3;
        dst[0] = map->Colors[index].Red;
        dst[1] = map->Colors[index].Green;
        dst[2] = map->Colors[index].Blue;
      }
    }
    frames->push_back(screen);
    if (gcb.DisposalMode == DISPOSE_BACKGROUND) {
      for (int y = d.Top; y < d.Top + d.Height; ++y) {
        std::fill_n(screen.pixels.data() + (static_cast<size_t>(y) * screen.width + d.Left) * 3,
                    d.Width * 3, uint8_t{0});
      }
    } else if (gcb.DisposalMode == DISPOSE_PREVIOUS) {
      screen = before;
    }
  }
  return Status::Ok();
}

}  // namespace lander::render
