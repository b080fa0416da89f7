// EXR/PNG files and image metrics; see image.h.
#include "common/image.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <half.h>
#include <png.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "common/atomic_file.h"
#include "common/error.h"

namespace amrcast {

namespace {

// A library's message about the temporary, naming the user's path instead.
std::string naming(std::string message, const AtomicFile& out) {
  for (std::size_t at; (at = message.find(out.temp())) != std::string::npos;)
    message.replace(at, out.temp().size(), out.path());
  return message;
}

}  // namespace

void writeExr(const std::string& path, const Image& image,
              const std::map<std::string, std::string>& attributes, bool halfFloat) {
  AtomicFile out(path, ".exr");
  writeExr(out, image, attributes, halfFloat);
  out.commit();
}

void writeExr(AtomicFile& out, const Image& image,
              const std::map<std::string, std::string>& attributes, bool halfFloat) {
  const std::string& path = out.path();
  if (image.width <= 0 || image.height <= 0) throw Error(path + ": empty image");
  const std::string& tmp = out.temp();
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::RLE_COMPRESSION;
    // Linear light with the sRGB (Rec. 709) primaries, said in the standard attribute and in
    // words.
    Imf::addChromaticities(header, Imf::Chromaticities());
    header.insert("amrcast:color_space",
                  Imf::StringAttribute("linear light, Rec. 709 / sRGB primaries, premultiplied "
                                       "alpha (transfer-function colours are sRGB display values, "
                                       "linearized before compositing)"));
    const Imf::PixelType type = halfFloat ? Imf::HALF : Imf::FLOAT;
    for (const char* c : {"R", "G", "B", "A"}) header.channels().insert(c, Imf::Channel(type));
    const bool values = !image.value.empty() && !image.valueName.empty();
    if (values) header.channels().insert(image.valueName, Imf::Channel(Imf::FLOAT));
    for (const auto& [k, v] : attributes) header.insert(k, Imf::StringAttribute(v));
    Imf::OutputFile file(tmp.c_str(), header);
    // OpenEXR writes a channel only from a slice of its own type.
    std::vector<half> halves;
    if (halfFloat) halves.assign(image.rgba.begin(), image.rgba.end());
    Imf::FrameBuffer fb;
    const std::size_t size = halfFloat ? sizeof(half) : sizeof(float);
    const std::size_t xs = 4 * size, ys = xs * static_cast<std::size_t>(image.width);
    char* base = halfFloat ? reinterpret_cast<char*>(halves.data())
                           : reinterpret_cast<char*>(const_cast<float*>(image.rgba.data()));
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) fb.insert(names[c], Imf::Slice(type, base + c * size, xs, ys));
    if (values) {
      fb.insert(
          image.valueName,
          Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(image.value.data())),
                     sizeof(float), sizeof(float) * static_cast<std::size_t>(image.width)));
    }
    file.setFrameBuffer(fb);
    file.writePixels(image.height);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot write EXR (" + naming(e.what(), out) + ")");
  }
}

Image readExr(const std::string& path, std::map<std::string, std::string>* attributes) {
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    Image img(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1);
    Imf::FrameBuffer fb;
    const std::size_t xs = 4 * sizeof(float), ys = xs * static_cast<std::size_t>(img.width);
    char* base = reinterpret_cast<char*>(img.rgba.data()) -
                 (static_cast<std::ptrdiff_t>(dw.min.x) * static_cast<std::ptrdiff_t>(xs) +
                  static_cast<std::ptrdiff_t>(dw.min.y) * static_cast<std::ptrdiff_t>(ys));
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
      fb.insert(names[c],
                Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys, 1, 1, c == 3 ? 1.0 : 0.0));
    }
    // One channel besides RGBA is a map's values.
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
      const std::string name = it.name();
      if (name == "R" || name == "G" || name == "B" || name == "A" || !img.valueName.empty())
        continue;
      img.valueName = name;
      img.value.assign(static_cast<std::size_t>(img.width) * img.height, 0.0f);
      char* vbase =
          reinterpret_cast<char*>(img.value.data()) -
          (static_cast<std::ptrdiff_t>(dw.min.x) * static_cast<std::ptrdiff_t>(sizeof(float)) +
           static_cast<std::ptrdiff_t>(dw.min.y) *
               static_cast<std::ptrdiff_t>(sizeof(float) * img.width));
      fb.insert(name, Imf::Slice(Imf::FLOAT, vbase, sizeof(float), sizeof(float) * img.width));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    if (attributes) {
      for (auto it = file.header().begin(); it != file.header().end(); ++it) {
        if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
          (*attributes)[it.name()] = s->value();
      }
    }
    return img;
  } catch (const std::exception& e) {
    throw FormatError(path + ": cannot read EXR (" + e.what() + ")");
  }
}

namespace {}  // namespace

Image8 toDisplay(const Image& image, const float background[3], bool alpha) {
  Image8 out(image.width, image.height, alpha ? 4 : 3);
  auto encode = [](double v) {
    v = std::min(1.0, std::max(0.0, v));
    v = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;  // sRGB
    return static_cast<unsigned char>(std::lround(v * 255));
  };
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const float* p = image.pixel(x, y);
      unsigned char* q = out.pixel(x, y);
      if (alpha) {
        // Straight (not premultiplied) colour, as PNG stores it.
        const double a = std::min(1.0f, std::max(0.0f, p[3]));
        for (int c = 0; c < 3; ++c) q[c] = encode(a > 0 ? p[c] / a : 0.0);
        q[3] = static_cast<unsigned char>(std::lround(a * 255));
      } else {
        for (int c = 0; c < 3; ++c) q[c] = encode(p[c] + (1.0 - p[3]) * background[c]);
      }
    }
  }
  return out;
}

namespace {

// libpng reports errors by longjmp: nothing in this function changes after setjmp, so that
// nothing can be clobbered.
bool writePngFile(FILE* f, const Image8& image) {
  const int width = image.width, height = image.height;
  const unsigned char* rows = image.data.data();
  const std::size_t rowBytes = static_cast<std::size_t>(width) * image.channels;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               image.channels == 4 ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // zlib's fastest level: a render's PNG is a preview, and level 6 took most of its write time.
  png_set_compression_level(png, 1);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    png_write_row(png, rows + static_cast<std::size_t>(y) * rowBytes);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

void writePng(const std::string& path, const Image& image, const float background[3]) {
  const Image8 display = toDisplay(image, background, false);
  AtomicFile out(path, ".png");
  writePng(out, display);
  out.commit();
}

void writePng(AtomicFile& out, const Image8& image) {
  const std::string& path = out.path();
  if (image.width <= 0 || image.height <= 0) throw Error(path + ": empty image");
  FILE* f = std::fopen(out.temp().c_str(), "wb");
  if (!f) throw Error(path + ": cannot create PNG (" + std::strerror(errno) + ")");
  const bool ok = writePngFile(f, image);
  if (std::fclose(f) != 0 || !ok) throw Error(path + ": cannot write PNG (disk full?)");
}

Image8 readPng(const std::string& path) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&im, path.c_str()))
    throw FormatError(path + ": cannot read PNG (" + im.message + ")");
  const bool alpha = (im.format & PNG_FORMAT_FLAG_ALPHA) != 0;
  im.format = alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
  Image8 out(static_cast<int>(im.width), static_cast<int>(im.height), alpha ? 4 : 3);
  if (!png_image_finish_read(&im, nullptr, out.data.data(), 0, nullptr)) {
    const std::string why = im.message;
    png_image_free(&im);
    throw FormatError(path + ": cannot read PNG (" + why + ")");
  }
  return out;
}

ImageMetrics compareImages(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height) {
    throw UsageError("images differ in size: " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                     std::to_string(b.height));
  }
  ImageMetrics m;
  double se = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    const double d = static_cast<double>(a.rgba[i]) - b.rgba[i];
    se += d * d;
    m.maxError = std::max(m.maxError, std::fabs(d));
  }
  const double mse = a.rgba.empty() ? 0 : se / static_cast<double>(a.rgba.size());
  m.rmse = std::sqrt(mse);
  m.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  // SSIM on luminance.
  const int w = a.width, h = a.height;
  auto lum = [](const Image& im, int x, int y) {
    const float* p = im.pixel(x, y);
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
  };
  const int r = 5;
  double g[11], gs = 0;
  for (int i = -r; i <= r; ++i) gs += g[i + r] = std::exp(-(i * i) / (2 * 1.5 * 1.5));
  for (double& x : g) x /= gs;
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double sum = 0;
  long count = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double mx = 0, my = 0, xx = 0, yy = 0, xy = 0, ws = 0;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int sx = x + dx, sy = y + dy;
          if (sx < 0 || sy < 0 || sx >= w || sy >= h) continue;
          const double wt = g[dx + r] * g[dy + r];
          const double p = lum(a, sx, sy), q = lum(b, sx, sy);
          mx += wt * p;
          my += wt * q;
          xx += wt * p * p;
          yy += wt * q * q;
          xy += wt * p * q;
          ws += wt;
        }
      mx /= ws, my /= ws, xx /= ws, yy /= ws, xy /= ws;
      const double vx = xx - mx * mx, vy = yy - my * my, cxy = xy - mx * my;
      sum += ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++count;
    }
  m.ssim = count ? sum / static_cast<double>(count) : 1.0;
  return m;
}

Image differenceImage(const Image& a, const Image& b, float gain) {
  if (a.width != b.width || a.height != b.height) throw UsageError("images differ in size");
  Image d(a.width, a.height);
  for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
    for (int c = 0; c < 3; ++c)
      d.rgba[i + c] = std::min(1.0f, gain * std::fabs(a.rgba[i + c] - b.rgba[i + c]));
    d.rgba[i + 3] = 1.0f;
  }
  return d;
}

}  // namespace amrcast
