// Transfer function files: parsing, errors naming the line, evaluation.
#include "render/transfer_function.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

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

}  // namespace
}  // namespace amrcast::render
