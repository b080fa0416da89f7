// EXR and PNG files: float EXRs read back bit for bit, half-float ones within half's precision
// and at about half the size; both are run-length compressed; the PNG is sRGB over the
// background.
#include "common/image.h"

#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <gtest/gtest.h>
#include <png.h>
#include <sys/stat.h>

#include <cmath>

#include "tests/test_util.h"

namespace amrcast {
namespace {

// A render-like image: a transparent border around a smooth translucent disc.
Image disc(int n) {
  Image img(n, n);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double r = std::hypot(x - n / 2.0, y - n / 2.0) / (n / 3.0);
      if (r >= 1) continue;
      const float a = static_cast<float>(0.9 * (1 - r * r));
      float* p = img.pixel(x, y);
      p[0] = a * 0.8f, p[1] = a * static_cast<float>(x) / n, p[2] = a * 0.3f, p[3] = a;
    }
  }
  return img;
}

long sizeOf(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 ? static_cast<long>(st.st_size) : -1;
}

TEST(Exr, FloatIsExactHalfIsWithinItsPrecisionAndSmaller) {
  const std::string d = test::scratchDir("image-exr");
  const Image img = disc(96);
  writeExr(d + "/f.exr", img, {{"amrcast:note", "float"}});
  writeExr(d + "/h.exr", img, {{"amrcast:note", "half"}}, true);
  std::map<std::string, std::string> attrs;
  const Image f = readExr(d + "/f.exr", &attrs);
  EXPECT_EQ(attrs["amrcast:note"], "float");
  EXPECT_EQ(f.rgba, img.rgba);
  const Image h = readExr(d + "/h.exr");
  double worst = 0;
  for (std::size_t i = 0; i < img.rgba.size(); ++i)
    worst = std::max(worst, std::fabs(static_cast<double>(h.rgba[i]) - img.rgba[i]));
  EXPECT_GT(worst, 0) << "half rounds";
  EXPECT_LE(worst, 1.0 / 2048) << "half keeps 11 significant bits";
  for (const char* name : {"/f.exr", "/h.exr"}) {
    Imf::InputFile in((d + name).c_str());
    EXPECT_EQ(in.header().compression(), Imf::RLE_COMPRESSION) << name;
    EXPECT_EQ(in.header().channels().findChannel("A")->type,
              name[1] == 'h' ? Imf::HALF : Imf::FLOAT);
  }
  EXPECT_LT(sizeOf(d + "/h.exr"), 0.6 * static_cast<double>(sizeOf(d + "/f.exr")));
  EXPECT_LT(sizeOf(d + "/f.exr"), 0.6 * static_cast<double>(img.rgba.size() * 4))
      << "the transparent border compresses";
}

TEST(Png, IsSrgbOverTheBackground) {
  const std::string d = test::scratchDir("image-png");
  Image img(4, 2);
  float* p = img.pixel(1, 0);
  p[0] = p[1] = p[2] = 0.5f, p[3] = 1;  // opaque linear grey 0.5 → sRGB 188
  p = img.pixel(2, 1);
  p[0] = 0.25f, p[1] = 0, p[2] = 0, p[3] = 0.5f;  // half-transparent red over the background
  const float bg[3] = {0, 0, 1};
  writePng(d + "/a.png", img, bg);
  png_image in{};
  in.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&in, (d + "/a.png").c_str()));
  in.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> px(PNG_IMAGE_SIZE(in));
  ASSERT_TRUE(png_image_finish_read(&in, nullptr, px.data(), 0, nullptr));
  auto at = [&](int x, int y, int c) { return static_cast<int>(px[(y * 4 + x) * 3 + c]); };
  EXPECT_EQ(at(1, 0, 0), 188);
  EXPECT_EQ(at(0, 0, 2), 255) << "transparent: the background";
  EXPECT_EQ(at(2, 1, 0), 137) << "0.25 + 0 → sRGB 137";
  EXPECT_EQ(at(2, 1, 2), 188) << "0.5 of the blue background";
}

}  // namespace
}  // namespace amrcast
