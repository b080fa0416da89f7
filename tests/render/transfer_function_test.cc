// Transfer function and camera files: parsing, errors naming the line, evaluation.
#include "render/transfer_function.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "render/camera.h"

namespace amrcast::render {
namespace {

TEST(TransferFunction, ParsesEvaluatesAndHoldsItsEnds) {
  TransferFunction tf =
      TransferFunction::parse("# value r g b a\n0.5 0 0 1 0.1\n\n1.5 1 0 0 0.3  # red\n", "tf.txt");
  ASSERT_EQ(tf.points().size(), 2u);
  EXPECT_FLOAT_EQ(tf.evaluate(1.0).a, 0.2f);
  EXPECT_FLOAT_EQ(tf.evaluate(1.0).r, 0.5f);
  EXPECT_FLOAT_EQ(tf.evaluate(-10).a, 0.1f);
  EXPECT_FLOAT_EQ(tf.evaluate(10).a, 0.3f);
  EXPECT_FLOAT_EQ(tf.evaluate(std::nan("")).a, 0.1f);
  EXPECT_FLOAT_EQ(tf.maxOpacity(0, 1), 0.2f);
  EXPECT_FLOAT_EQ(tf.maxOpacity(0, 5), 0.3f);
}

TEST(TransferFunction, BadFilesNameTheLine) {
  auto message = [](const std::string& text) {
    try {
      TransferFunction::parse(text, "tf.txt");
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("1 0 0 0\n"), "tf.txt:1: expected 'value r g b a'");
  EXPECT_EQ(message("1 0 0 0 0.5\n0.5 0 0 0 0\n"), "tf.txt:2: values must increase");
  EXPECT_EQ(message("1 0 0 0 1.5\n"), "tf.txt:1: colour and opacity must lie in [0, 1]");
  EXPECT_EQ(message("# nothing\n"), "tf.txt: no control points");
  EXPECT_EQ(message("x 0 0 0 0\n"), "tf.txt:1: expected 'value r g b a'");
  EXPECT_EQ(message("1 0 0 0 0 7\n"), "tf.txt:1: unexpected '7'");
  EXPECT_THROW(TransferFunction::load("/nonexistent.tf"), FormatError);
  EXPECT_THROW(TransferFunction::preset("rainbow", 0, 1), UsageError);
}

TEST(TransferFunction, PresetsSpanTheRange) {
  for (const char* name : {"density", "contrast"}) {
    TransferFunction tf = TransferFunction::preset(name, 2, 6);
    EXPECT_EQ(tf.points().front().value, 2);
    EXPECT_EQ(tf.points().back().value, 6);
    EXPECT_GT(tf.maxOpacity(2, 6), 0);
  }
}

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

TEST(Camera, DefaultFramesTheDomain) {
  const Box3 d{{-3, -1, 0}, {5, 2, 1e3}};
  Camera c = Camera::frame(d, 64, 48);
  for (int k = 0; k < 8; ++k) {
    const Vec3 p{(k & 1) ? d.hi.x : d.lo.x, (k & 2) ? d.hi.y : d.lo.y, (k & 4) ? d.hi.z : d.lo.z};
    double px, py;
    ASSERT_TRUE(c.project(p, &px, &py));
    EXPECT_GE(px, -0.5 * 64);  // inside, or not far out for a wide aspect
    EXPECT_LE(px, 1.5 * 64);
  }
}

}  // namespace
}  // namespace amrcast::render
