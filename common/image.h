// RGBA float images (premultiplied alpha), their EXR and PNG files, and comparison metrics.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/large_buffer.h"

namespace amrcast {

struct Image {
  int width = 0, height = 0;
  // width × height × 4, row 0 at the top, premultiplied
  std::vector<float, LargeBufferAllocator<float>> rgba;
  // An optional channel of data values (maps: the field itself, width × height), written to the
  // EXR as a 32-bit float channel named valueName.
  std::vector<float> value;
  std::string valueName;
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0.0f) {}
  float* pixel(int x, int y) { return rgba.data() + (static_cast<std::size_t>(y) * width + x) * 4; }
  const float* pixel(int x, int y) const {
    return rgba.data() + (static_cast<std::size_t>(y) * width + x) * 4;
  }
};

class AtomicFile;

// 8-bit display pixels (sRGB-encoded), RGB or RGBA (straight alpha), row 0 at the top.
struct Image8 {
  int width = 0, height = 0, channels = 3;
  std::vector<unsigned char> data;
  Image8() = default;
  Image8(int w, int h, int c)
      : width(w), height(h), channels(c), data(static_cast<std::size_t>(w) * h * c, 0) {}
  unsigned char* pixel(int x, int y) {
    return data.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  const unsigned char* pixel(int x, int y) const {
    return data.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
};

// Writes an RGBA EXR atomically, 32-bit float or (halfFloat) 16-bit half-float channels, run-length
// compressed: lossless, and on rendered images (large transparent areas) nearly as small as
// zlib's ZIP at a third of its time (docs/rendering.md). `attributes` become string attributes
// of the header (the command line and settings, so that every image says how it was made).
void writeExr(const std::string& path, const Image& image,
              const std::map<std::string, std::string>& attributes = {}, bool halfFloat = false);
// The same into an uncommitted AtomicFile (its temp()), naming out.path() in errors: for
// outputs committed together.
void writeExr(AtomicFile& out, const Image& image,
              const std::map<std::string, std::string>& attributes = {}, bool halfFloat = false);
Image readExr(const std::string& path, std::map<std::string, std::string>* attributes = nullptr);

// The image as display pixels: composited over `background` (linear light) and sRGB-encoded,
// or (alpha) with its alpha kept and the colour un-premultiplied.
Image8 toDisplay(const Image& image, const float background[3], bool alpha = false);
// Writes an 8-bit sRGB PNG of the image composited over `background` (linear RGB), atomically.
void writePng(const std::string& path, const Image& image, const float background[3]);
// An 8-bit image as PNG (tagged sRGB) into an uncommitted AtomicFile.
void writePng(AtomicFile& out, const Image8& image);
// An 8-bit PNG's pixels, RGB or RGBA as stored (grey and palettes expanded to RGB). Throws
// FormatError naming the path.
Image8 readPng(const std::string& path);

struct ImageMetrics {
  double rmse = 0, maxError = 0, psnr = 0, ssim = 0;
};
// Over all four channels (PSNR with peak 1, infinite for identical images); SSIM on the
// luminance of the premultiplied colour, 11×11 Gaussian window (σ 1.5). Sizes must match.
ImageMetrics compareImages(const Image& a, const Image& b);
// |a − b| per channel, alpha 1, for looking at differences.
Image differenceImage(const Image& a, const Image& b, float gain = 1.0f);

}  // namespace amrcast
