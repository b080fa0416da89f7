// Camera files (one view or several), orbits, rays and the default framing.
#include "render/camera.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>

#include "common/error.h"

namespace amrcast::render {
namespace {

TEST(Camera, FileAndRays) {
  Camera base;
  Camera c =
      Camera::parse("eye 0 0 10\nlook_at 0 0 0\nup 0 1 0\northo 4\nsize 8x4\n", "cam.txt", base);
  EXPECT_TRUE(c.ortho);
  EXPECT_EQ(c.width, 8);
  EXPECT_EQ(c.height, 4);
  Vec3 o, d;
  c.ray(0, 0, &o, &d);
  EXPECT_DOUBLE_EQ(d.z, -1);
  EXPECT_DOUBLE_EQ(o.x, -2 + 0.25);
  EXPECT_DOUBLE_EQ(o.y, 1 - 0.25);
  double px, py;
  ASSERT_TRUE(c.project({-2 + 0.25, 1 - 0.25, 0}, &px, &py));
  EXPECT_NEAR(px, 0.5, 1e-12);
  EXPECT_NEAR(py, 0.5, 1e-12);
  auto message = [&](const std::string& text) {
    try {
      Camera::parse(text, "cam.txt", base);
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("eye 1 2\n"), "cam.txt:1: 'eye' needs three numbers");
  EXPECT_EQ(message("zoom 3\n"),
            "cam.txt:1: unknown key 'zoom' (eye, look_at, up, fov, ortho, size)");
  EXPECT_EQ(message("eye 0 0 0\nlook_at 0 0 0\n"),
            "cam.txt: camera: --eye and --look-at are the same point");
  EXPECT_EQ(message("eye 0 5 0\nup 0 1 0\n"),
            "cam.txt: camera: --up is parallel to the view direction");
  EXPECT_EQ(message("size 0x4\n"), "cam.txt: --size: the image needs at least 1x1 pixels");
}

// Every corner of d inside the image, and the corners' span over the image (the larger of the
// two axes' fractions); the look-at point, the domain's centre, at the image centre.
double framedFraction(const Box3& d, int w, int h) {
  const Camera c = Camera::frame(d, w, h);
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p{(k & 1) ? d.hi.x : d.lo.x, (k & 2) ? d.hi.y : d.lo.y, (k & 4) ? d.hi.z : d.lo.z};
    double px, py;
    EXPECT_TRUE(c.project(p, &px, &py));
    EXPECT_GE(px, 0) << "corner " << k;
    EXPECT_LE(px, w) << "corner " << k;
    EXPECT_GE(py, 0) << "corner " << k;
    EXPECT_LE(py, h) << "corner " << k;
    x0 = std::min(x0, px), x1 = std::max(x1, px), y0 = std::min(y0, py), y1 = std::max(y1, py);
  }
  double cx, cy;
  EXPECT_TRUE(c.project(d.center(), &cx, &cy));
  EXPECT_NEAR(cx, 0.5 * w, 1e-9);
  EXPECT_NEAR(cy, 0.5 * h, 1e-9);
  return std::max((x1 - x0) / w, (y1 - y0) / h);
}

TEST(Camera, DefaultFramesTheDomain) {
  // The bounding sphere spans the height with 2% to spare: measured spans 0.78 for a cube and
  // 0.46 for a box 1000 long (foreshortened); a camera twice as far halves them, one at 0.4×
  // the distance puts corners outside.
  EXPECT_GT(framedFraction({{-1, -1, -1}, {1, 1, 1}}, 64, 48), 0.7);
  EXPECT_GT(framedFraction({{-3, -1, 0}, {5, 2, 1e3}}, 64, 48), 0.4);
  EXPECT_GT(framedFraction({{-1, -1, -1}, {1, 1, 1}}, 30, 90), 0.7);  // tall image
}

TEST(Camera, SeveralViewsShareTheLinesBeforeTheFirst) {
  const std::string text =
      "size 32x16  # for every view\nlook_at 1 0 0\nview\neye 0 0 9\nview\neye 9 0 0\nup 0 0 1\n";
  const std::vector<Camera> v = Camera::parseViews(text, "views.txt", Camera{});
  ASSERT_EQ(v.size(), 2u);
  for (const Camera& c : v) {
    EXPECT_EQ(c.width, 32);
    EXPECT_EQ(c.height, 16);
    EXPECT_EQ(c.lookAt, (Vec3{1, 0, 0}));
  }
  EXPECT_EQ(v[0].eye, (Vec3{0, 0, 9}));
  EXPECT_EQ(v[0].up, (Vec3{0, 1, 0}));
  EXPECT_EQ(v[1].eye, (Vec3{9, 0, 0}));
  EXPECT_EQ(v[1].up, (Vec3{0, 0, 1}));
  // Without view lines: one view, as Camera::parse.
  EXPECT_EQ(Camera::parseViews("eye 0 0 7\n", "c.txt", Camera{}).size(), 1u);
  auto message = [&](const std::string& t) {
    try {
      Camera::parseViews(t, "views.txt", Camera{});
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // Errors keep the line number of the file, whichever view they are in.
  EXPECT_EQ(message("view\neye 0 0 5\nview\nfov\n"), "views.txt:4: 'fov' needs a number");
  EXPECT_EQ(message("view 3\n"), "views.txt:1: 'view' takes nothing after it");
  EXPECT_EQ(message("view\neye 0 0 0\nlook_at 0 0 0\n"),
            "views.txt: camera: --eye and --look-at are the same point");
}

TEST(Camera, OrbitTurnsTheEyeAboutUpThroughLookAt) {
  Camera start;
  start.eye = {1, 2, 5};
  start.lookAt = {1, 2, 0};
  const std::vector<Camera> v = Camera::orbit(start, 4);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].eye, start.eye);
  // A quarter turn about +y takes +z to +x.
  EXPECT_NEAR(v[1].eye.x, 1 + 5, 1e-12);
  EXPECT_NEAR(v[1].eye.y, 2, 1e-12);
  EXPECT_NEAR(v[1].eye.z, 0, 1e-12);
  EXPECT_NEAR(v[2].eye.z, -5, 1e-12);
  for (const Camera& c : v) {
    const Vec3 d = c.eye - c.lookAt;
    EXPECT_NEAR(std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z), 5, 1e-12);
    EXPECT_EQ(c.lookAt, start.lookAt);
  }
  EXPECT_THROW(Camera::orbit(start, 0), UsageError);
}

TEST(Camera, TextFormRoundTripsExactly) {
  Camera c;
  c.eye = {0.1, -1.0 / 3, 7e-9};
  c.lookAt = {2, 3, 4};
  c.up = {0, 0, 1};
  c.ortho = true;
  c.orthoWidth = 1.0 / 7;
  c.width = 17;
  c.height = 5;
  const Camera r = Camera::parse(c.toText(), "t", Camera{});
  EXPECT_EQ(r.eye, c.eye);
  EXPECT_EQ(r.lookAt, c.lookAt);
  EXPECT_EQ(r.up, c.up);
  EXPECT_EQ(r.ortho, c.ortho);
  EXPECT_EQ(r.orthoWidth, c.orthoWidth);
  EXPECT_EQ(r.width, c.width);
  EXPECT_EQ(r.height, c.height);
}

}  // namespace
}  // namespace amrcast::render
