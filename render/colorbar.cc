// The colour bar; see colorbar.h.
#include "render/colorbar.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/error.h"

namespace amrcast::render {
namespace {

// Debian's fonts-dejavu-core; AMRCAST_FONT names another TrueType file.
std::string fontPath() {
  const char* env = std::getenv("AMRCAST_FONT");
  return env && *env ? env : "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
}

// A FreeType face at one pixel size, freed on scope exit.
class Font {
 public:
  explicit Font(int pixels) {
    const std::string path = fontPath();
    if (FT_Init_FreeType(&library_) != 0) throw Error("--colorbar: cannot start FreeType");
    if (FT_New_Face(library_, path.c_str(), 0, &face_) != 0) {
      FT_Done_FreeType(library_);
      throw Error("--colorbar: cannot read the font " + path +
                  " (install fonts-dejavu-core, or name a TrueType file in AMRCAST_FONT)");
    }
    FT_Set_Pixel_Sizes(face_, 0, static_cast<FT_UInt>(pixels));
  }
  ~Font() {
    FT_Done_Face(face_);
    FT_Done_FreeType(library_);
  }
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  // The advance width of a text in pixels.
  int width(const std::string& text) {
    int w = 0;
    for (unsigned char c : text) {
      if (FT_Load_Char(face_, c, FT_LOAD_DEFAULT) == 0)
        w += static_cast<int>(face_->glyph->advance.x >> 6);
    }
    return w;
  }
  // Draws text with its baseline at y, starting at x, blending `color` by the glyphs' coverage.
  void draw(Image8& img, const std::string& text, int x, int y, const unsigned char color[3]) {
    for (unsigned char c : text) {
      if (FT_Load_Char(face_, c, FT_LOAD_RENDER) != 0) continue;
      const FT_GlyphSlot g = face_->glyph;
      const FT_Bitmap& bm = g->bitmap;
      for (unsigned r = 0; r < bm.rows; ++r) {
        for (unsigned col = 0; col < bm.width; ++col) {
          const int px = x + g->bitmap_left + static_cast<int>(col);
          const int py = y - g->bitmap_top + static_cast<int>(r);
          if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
          const float cover = bm.buffer[static_cast<std::ptrdiff_t>(r) * bm.pitch + col] / 255.0f;
          unsigned char* q = img.pixel(px, py);
          for (int k = 0; k < 3; ++k)
            q[k] = static_cast<unsigned char>(std::lround(q[k] + cover * (color[k] - q[k])));
          if (img.channels == 4)
            q[3] = static_cast<unsigned char>(std::lround(q[3] + cover * (255 - q[3])));
        }
      }
      x += static_cast<int>(g->advance.x >> 6);
    }
  }

 private:
  FT_Library library_ = nullptr;
  FT_Face face_ = nullptr;
};

}  // namespace

ColorbarLayout colorbarLayout(int width, int height) {
  ColorbarLayout l;
  l.fontPixels = std::clamp(height / 28, 10, 32);
  l.panelWidth = std::max(6 * l.fontPixels, height / 4);
  const int margin = l.fontPixels;
  l.barX0 = width + margin / 2;
  l.barX1 = l.barX0 + std::max(8, l.fontPixels);
  l.barY0 = margin * 3;  // below the title's two lines
  l.barY1 = std::max(l.barY0 + 1, height - 1 - margin);
  return l;
}

std::string tickLabel(double value) {
  if (value == 0) return "0";
  char s[32];
  std::snprintf(s, sizeof s, "%.3g", value);
  return s;
}

std::vector<double> colorbarTicks(double lo, double hi, ValueScale scale) {
  std::vector<double> ticks;
  if (!(hi > lo)) return {lo};
  if (scale == ValueScale::kLog) {
    const int d0 = static_cast<int>(std::ceil(std::log10(lo) - 1e-9));
    const int d1 = static_cast<int>(std::floor(std::log10(hi) + 1e-9));
    const bool fill = d1 - d0 < 2;
    for (int d = d0 - 1; d <= d1; ++d) {
      for (double m : fill ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
        const double v = m * std::pow(10.0, d);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) ticks.push_back(v);
      }
    }
    return ticks;
  }
  const double rough = (hi - lo) / 5;
  const double p = std::pow(10.0, std::floor(std::log10(rough)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= rough) {
      step = m * p;
      break;
    }
  }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    ticks.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
  return ticks;
}

AxesLayout axesLayout(int width, int height, const MapAxes& axes) {
  AxesLayout l;
  l.fontPixels = std::clamp(std::min(width, height) / 28, 10, 32);
  l.tick = std::max(3, l.fontPixels / 3);
  Font font(l.fontPixels);
  int labels = 0;
  for (double v : colorbarTicks(axes.v0, axes.v1, ValueScale::kLinear))
    labels = std::max(labels, font.width(tickLabel(v)));
  const int pad = l.fontPixels / 2;
  l.left = font.width(axes.vName) + labels + l.tick + 3 * pad;
  l.top = l.fontPixels;
  l.right = l.fontPixels * 2;  // room for the last tick label's right half
  l.bottom = l.tick + l.fontPixels * 3;
  (void)height;
  return l;
}

Image8 addAxes(const Image8& image, const MapAxes& axes, const unsigned char background[3]) {
  const AxesLayout l = axesLayout(image.width, image.height, axes);
  Image8 out(image.width + l.left + l.right, image.height + l.top + l.bottom, image.channels);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      unsigned char* q = out.pixel(x, y);
      for (int k = 0; k < 3; ++k) q[k] = background[k];
      if (out.channels == 4) q[3] = 0;
    }
  for (int y = 0; y < image.height; ++y)
    std::copy(image.pixel(0, y), image.pixel(0, y) + image.width * image.channels,
              out.pixel(l.left, l.top + y));
  const double luminance = 0.2126 * background[0] + 0.7152 * background[1] + 0.0722 * background[2];
  const unsigned char c = luminance > 128 ? 0 : 255, ink[3] = {c, c, c};
  auto dot = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= out.width || y >= out.height) return;
    unsigned char* q = out.pixel(x, y);
    for (int k = 0; k < 3; ++k) q[k] = ink[k];
    if (out.channels == 4) q[3] = 255;
  };
  const int x0 = l.left, y1 = l.top + image.height;  // the map's left column, the row below it
  for (int y = l.top; y < y1; ++y) dot(x0 - 1, y);
  for (int x = x0 - 1; x < x0 + image.width; ++x) dot(x, y1);
  Font font(l.fontPixels);
  const double du = (axes.u1 - axes.u0) / image.width, dv = (axes.v1 - axes.v0) / image.height;
  for (double u : colorbarTicks(axes.u0, axes.u1, ValueScale::kLinear)) {
    const int x = x0 + static_cast<int>(std::floor((u - axes.u0) / du));
    for (int t = 1; t <= l.tick; ++t) dot(std::min(x, x0 + image.width - 1), y1 + t);
    const std::string s = tickLabel(u);
    font.draw(out, s, x - font.width(s) / 2, y1 + l.tick + l.fontPixels * 5 / 4, ink);
  }
  font.draw(out, axes.uName, x0 + (image.width - font.width(axes.uName)) / 2,
            y1 + l.tick + l.fontPixels * 5 / 2, ink);
  const int pad = l.fontPixels / 2;
  for (double v : colorbarTicks(axes.v0, axes.v1, ValueScale::kLinear)) {
    const int y =
        l.top + std::min(image.height - 1, static_cast<int>(std::floor((axes.v1 - v) / dv)));
    for (int t = 2; t <= l.tick + 1; ++t) dot(x0 - t, y);
    const std::string s = tickLabel(v);
    font.draw(out, s, x0 - l.tick - pad - font.width(s), y + l.fontPixels * 3 / 8, ink);
  }
  font.draw(out, axes.vName, pad, l.top + image.height / 2 + l.fontPixels * 3 / 8, ink);
  return out;
}

Image8 addColorbar(const Image8& image, const TransferFunction& tf, double lo, double hi,
                   const std::string& title, const unsigned char background[3]) {
  const ColorbarLayout l = colorbarLayout(image.width, image.height);
  Image8 out(image.width + l.panelWidth, image.height, image.channels);
  for (int y = 0; y < image.height; ++y) {
    std::copy(image.pixel(0, y), image.pixel(0, y) + image.width * image.channels, out.pixel(0, y));
    for (int x = image.width; x < out.width; ++x) {
      unsigned char* q = out.pixel(x, y);
      for (int k = 0; k < 3; ++k) q[k] = background[k];
      if (out.channels == 4) q[3] = 0;
    }
  }
  // Text in black or white, whichever stands out from the background.
  const double luminance = 0.2126 * background[0] + 0.7152 * background[1] + 0.0722 * background[2];
  const unsigned char ink[3] = {static_cast<unsigned char>(luminance > 128 ? 0 : 255),
                                static_cast<unsigned char>(luminance > 128 ? 0 : 255),
                                static_cast<unsigned char>(luminance > 128 ? 0 : 255)};
  const ValueScale scale = tf.scale();
  auto valueAt = [&](double f) {  // f = 0 at the bottom row, 1 at the top
    if (scale == ValueScale::kLog)
      return std::pow(10.0, std::log10(lo) + f * (std::log10(hi) - std::log10(lo)));
    return lo + f * (hi - lo);
  };
  auto rowOf = [&](double v) {
    const double f = scale == ValueScale::kLog
                         ? (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo))
                         : (v - lo) / (hi - lo);
    return static_cast<int>(std::lround(l.barY1 - f * (l.barY1 - l.barY0)));
  };
  const int rows = l.barY1 - l.barY0;
  for (int y = l.barY0; y <= l.barY1; ++y) {
    const double f = rows > 0 ? static_cast<double>(l.barY1 - y) / rows : 0.0;
    const Rgba c = tf.displayColor(f >= 1 ? hi : f <= 0 ? lo : valueAt(f));
    for (int x = l.barX0; x < l.barX1 && x < out.width; ++x) {
      unsigned char* q = out.pixel(x, y);
      q[0] = static_cast<unsigned char>(std::lround(std::clamp(c.r, 0.0f, 1.0f) * 255));
      q[1] = static_cast<unsigned char>(std::lround(std::clamp(c.g, 0.0f, 1.0f) * 255));
      q[2] = static_cast<unsigned char>(std::lround(std::clamp(c.b, 0.0f, 1.0f) * 255));
      if (out.channels == 4) q[3] = 255;
    }
  }
  Font font(l.fontPixels);
  const int x0 = image.width + l.fontPixels / 2;
  font.draw(out, title, x0, l.fontPixels * 5 / 4, ink);
  if (scale == ValueScale::kLog) font.draw(out, "(log scale)", x0, l.fontPixels * 5 / 2, ink);
  const int tick = std::max(3, l.fontPixels / 3);
  // The nice ticks, and the range's ends where no tick is near them.
  std::vector<double> marks = colorbarTicks(lo, hi, scale);
  for (double end : {lo, hi}) {
    bool near = false;
    for (double t : marks) near = near || std::abs(rowOf(t) - rowOf(end)) < l.fontPixels * 6 / 5;
    if (!near) marks.push_back(end);
  }
  for (double v : marks) {
    const int y = rowOf(v);
    for (int x = l.barX1; x < l.barX1 + tick && x < out.width; ++x) {
      unsigned char* q = out.pixel(x, y);
      for (int k = 0; k < 3; ++k) q[k] = ink[k];
      if (out.channels == 4) q[3] = 255;
    }
    font.draw(out, tickLabel(v), l.barX1 + tick + 2, y + l.fontPixels * 3 / 8, ink);
  }
  return out;
}

}  // namespace amrcast::render
