// The colour bar beside a rendered image (amrcast-render --colorbar): a panel added to the
// right of the PNG holding the variable's name, the transfer function's colours from --range's
// low end (bottom) to its high end (top), and tick labels in its scale. Text is set with
// FreeType in DejaVu Sans (Debian's fonts-dejavu-core); nothing is downloaded.
#pragma once

#include <string>

#include "common/image.h"
#include "render/transfer_function.h"

namespace amrcast::render {

// Where the panel and its bar lie in an image of the rendered size width × height: the panel
// spans columns [width, width + panelWidth); the bar, columns [barX0, barX1) and rows
// [barY0, barY1], row barY0 showing the range's high end and row barY1 its low end.
struct ColorbarLayout {
  int panelWidth = 0, barX0 = 0, barX1 = 0, barY0 = 0, barY1 = 0, fontPixels = 0;
};
ColorbarLayout colorbarLayout(int width, int height);

// The image with the panel added: the bar's colours are the transfer function's sRGB colours
// (opacity ignored) between `lo` and `hi` (data units) in its scale; the panel's background is
// `background` (sRGB bytes), or transparent when the image has alpha. `title` names the
// variable. Throws Error naming the font when it cannot be read.
Image8 addColorbar(const Image8& image, const TransferFunction& tf, double lo, double hi,
                   const std::string& title, const unsigned char background[3]);

// Axes around a map (amrcast-render --axes): margins to the left of and below the image with
// ticks at nice coordinates and the coordinates' names. The image spans [u0, u1] left to right
// and [v0, v1] bottom to top; column x shows u = u0 + (x + ½)·(u1 − u0)/width, as the map's pixel
// centres do. Text as the colour bar's, in ink that stands out from `background`.
struct MapAxes {
  std::string uName, vName;
  double u0 = 0, u1 = 1, v0 = 0, v1 = 1;
};
// Where the map lies in the annotated image: columns [left, left + width), rows [top, top +
// height).
struct AxesLayout {
  int left = 0, top = 0, right = 0, bottom = 0, fontPixels = 0, tick = 0;
};
AxesLayout axesLayout(int width, int height, const MapAxes& axes);
Image8 addAxes(const Image8& image, const MapAxes& axes, const unsigned char background[3]);

// The tick values for [lo, hi]: "nice" numbers (1, 2, 5 × 10^k) on a linear scale, decades
// (with 2 and 5 between when fewer than three fit) on a log scale.
std::vector<double> colorbarTicks(double lo, double hi, ValueScale scale);
// A tick's label: three significant digits, no trailing zeros.
std::string tickLabel(double value);

}  // namespace amrcast::render
