// Transfer function files: parsing, errors naming the line, evaluation.
#include "render/transfer_function.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "render/colormap.h"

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
  EXPECT_EQ(message("1 0 0 0 0.5\n0.5 0 0 0 0\n"), "tf.txt:2: values must not decrease");
  EXPECT_EQ(message("1 0 0 0 0\n1 0 0 0 1\n1 0 0 0 0\n"),
            "tf.txt:3: a step takes two points at one value, not three");
  EXPECT_EQ(message("1 0 0 0 0\nscale log\n"),
            "tf.txt:2: expected 'value r g b a' (or a first line 'scale log|linear')");
  EXPECT_EQ(message("1 0 0 0 1.5\n"), "tf.txt:1: colour and opacity must lie in [0, 1]");
  EXPECT_EQ(message("# nothing\n"), "tf.txt: no control points");
  EXPECT_EQ(message("x 0 0 0 0\n"),
            "tf.txt:1: expected 'value r g b a' (or a first line 'scale log|linear')");
  EXPECT_EQ(message("1 0 0 0 0 7\n"), "tf.txt:1: unexpected '7'");
  EXPECT_THROW(TransferFunction::load("/nonexistent.tf"), FormatError);
  EXPECT_THROW(TransferFunction::preset("rainbow", 0, 1), UsageError);
}

TEST(TransferFunction, StepsLogScalesAndLinearLight) {
  // A step: two points at one value; below it the lower side, above it the upper.
  const TransferFunction step =
      TransferFunction::parse("0 0 0 0 0\n1 0 0 0 0\n1 1 1 1 1\n2 1 1 1 1\n", "step");
  EXPECT_FLOAT_EQ(step.evaluate(0.999).a, 0.0f);
  EXPECT_FLOAT_EQ(step.evaluate(1.001).a, 1.0f);
  EXPECT_FLOAT_EQ(step.evaluateAt(1, true).a, 1.0f);
  EXPECT_FLOAT_EQ(step.evaluateAt(1, false).a, 0.0f);
  // Colours are sRGB display values; evaluate() gives linear light (0.5 -> 0.214).
  const TransferFunction grey = TransferFunction::parse("0 0.5 0.5 0.5 1\n", "grey");
  EXPECT_NEAR(grey.evaluate(0).r, 0.2140, 1e-4);
  EXPECT_FLOAT_EQ(grey.displayColor(0).r, 0.5f);
  EXPECT_NEAR(linearToSrgb(srgbToLinear(0.3f)), 0.3f, 1e-6);
  // Under "scale log" the values are log10 of the data: 100 lies halfway between 10 and 1000.
  const TransferFunction log = TransferFunction::parse("scale log\n1 0 0 0 0\n3 0 0 0 1\n", "log");
  EXPECT_EQ(log.scale(), ValueScale::kLog);
  EXPECT_NEAR(log.evaluate(100).a, 0.5, 1e-6);
  EXPECT_FLOAT_EQ(log.evaluate(-5).a, 0.0f);  // non-positive values take the low end
  EXPECT_NEAR(log.maxOpacity(10, 100), 0.5, 1e-6);
  EXPECT_NEAR(log.minOpacity(100, 1000), 0.5, 1e-6);
  EXPECT_EQ(TransferFunction::parse(log.toText(), "again").toText(), log.toText());
}

TEST(TransferFunction, ComposedFromAMapARangeAScaleAndAnOpacity) {
  TransferFunctionSpec spec;
  spec.cmap = "viridis";
  spec.scale = "log";
  spec.opacity = "peaks:10@0.1";
  spec.range = std::pair{1.0, 100.0};
  const TransferFunction tf = buildTransferFunction(spec, "dens", 0.5, 200);
  const Colormap& viridis = colormap("viridis");
  auto channels = [](Rgba c) { return std::array<float, 3>{c.r, c.g, c.b}; };
  for (int c = 0; c < 3; ++c) {
    EXPECT_FLOAT_EQ(channels(tf.displayColor(1))[c], viridis.colors.front()[c]);
    EXPECT_FLOAT_EQ(channels(tf.displayColor(100))[c], viridis.colors.back()[c]);
    EXPECT_NEAR(channels(tf.displayColor(10))[c], viridis.at(0.5)[c], 1e-6);
  }
  EXPECT_NEAR(tf.evaluate(10).a, 0.5, 1e-6);                  // the peak's top, at log10 = 1
  EXPECT_FLOAT_EQ(tf.evaluate(std::pow(10.0, 1.2)).a, 0.0f);  // beyond its half width 0.1
  // The default opacity is a ramp over the range, the default range the cell range.
  spec = {};
  spec.cmap = "grey";
  const TransferFunction ramp = buildTransferFunction(spec, "dens", 2, 4);
  EXPECT_NEAR(ramp.evaluate(3).a, 0.01, 1e-7);
  EXPECT_NEAR(ramp.displayColor(3).r, 0.5, 1e-6);
  spec.scale = "log";
  try {
    buildTransferFunction(spec, "velx", -1, 2);
    ADD_FAILURE() << "a log scale over negative values";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--scale log: 'velx' has cell values in [-1, 2]; a log scale needs positive values "
              "(give --range LO,HI with LO > 0)");
  }
}

TEST(TransferFunction, PresetsSpanTheRange) {
  for (const char* name : {"density", "contrast"}) {
    TransferFunction tf = TransferFunction::preset(name, 2, 6);
    EXPECT_EQ(tf.points().front().value, 2);
    EXPECT_EQ(tf.points().back().value, 6);
    EXPECT_GT(tf.maxOpacity(2, 6), 0);
  }
}

}  // namespace
}  // namespace amrcast::render
