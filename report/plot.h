// Figures for the reports: a plot is a value (panels of series, in data units) written as
// NAME.plot.json beside the picture, and drawn into NAME.png by scripts/plot.py with
// matplotlib, so that every figure can be traced to the numbers it shows.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace amrcast::report {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string style = "o-";              // matplotlib format: "o" points, "-" line, "--" dashed
  std::vector<std::string> annotations;  // per point, or empty
  std::string color;                     // matplotlib colour ("C0"); empty: the next one
};

struct Panel {
  std::string title, xlabel, ylabel;
  bool xlog = false, ylog = false;
  std::vector<Series> series;
  std::vector<std::pair<double, std::string>> vlines;  // x, label
};

struct Plot {
  std::string title;
  std::vector<Panel> panels;
  std::string toJson() const;
};

// Writes pngPath's spec (pngPath with .png replaced by .plot.json) and draws the PNG; throws
// Error naming the file when matplotlib is missing or the drawing fails. The interpreter is
// $AMRCAST_PYTHON or /usr/bin/python3; the script $AMRCAST_PLOT_SCRIPT or scripts/plot.py.
void drawPlot(const Plot& plot, const std::string& pngPath);

}  // namespace amrcast::report
