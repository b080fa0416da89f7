// Transfer functions; see transfer_function.h.
#include "render/transfer_function.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace amrcast::render {

TransferFunction::TransferFunction(std::vector<ControlPoint> points) : points_(std::move(points)) {}

TransferFunction TransferFunction::parse(const std::string& text, const std::string& where) {
  std::vector<ControlPoint> pts;
  std::istringstream in(text);
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    ControlPoint p;
    double c[4];
    if (!(ls >> p.value)) {
      std::string rest;
      if (std::istringstream(line) >> rest) {
        throw FormatError(where + ":" + std::to_string(lineNo) + ": expected 'value r g b a'");
      }
      continue;  // blank or comment
    }
    for (double& x : c) {
      if (!(ls >> x))
        throw FormatError(where + ":" + std::to_string(lineNo) + ": expected 'value r g b a'");
    }
    std::string extra;
    if (ls >> extra)
      throw FormatError(where + ":" + std::to_string(lineNo) + ": unexpected '" + extra + "'");
    if (!std::isfinite(p.value))
      throw FormatError(where + ":" + std::to_string(lineNo) + ": value is not finite");
    for (double x : c) {
      if (!(x >= 0 && x <= 1)) {
        throw FormatError(where + ":" + std::to_string(lineNo) +
                          ": colour and opacity must lie in [0, 1]");
      }
    }
    if (!pts.empty() && !(p.value > pts.back().value)) {
      throw FormatError(where + ":" + std::to_string(lineNo) + ": values must increase");
    }
    p.color = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
               static_cast<float>(c[3])};
    pts.push_back(p);
  }
  if (pts.empty()) throw FormatError(where + ": no control points");
  return TransferFunction(std::move(pts));
}

TransferFunction TransferFunction::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FormatError(path + ": cannot read the transfer function");
  std::ostringstream s;
  s << in.rdbuf();
  return parse(s.str(), path);
}

bool TransferFunction::isPreset(const std::string& name) {
  return name == "density" || name == "contrast";
}

TransferFunction TransferFunction::preset(const std::string& name, double lo, double hi) {
  if (!(hi > lo)) hi = lo + 1;
  auto at = [&](double f) { return lo + f * (hi - lo); };
  // Opacities are per reference length (the finest cell by default), so they are small: a ray
  // crosses hundreds of finest cells.
  if (name == "density") {
    // Fig. 5: the low-density background clear, rising opacity from blue through green to red.
    return TransferFunction({{at(0.00), {0.10f, 0.20f, 0.60f, 0.0000f}},
                             {at(0.30), {0.10f, 0.30f, 0.90f, 0.0000f}},
                             {at(0.55), {0.10f, 0.80f, 0.60f, 0.0008f}},
                             {at(0.80), {0.95f, 0.85f, 0.15f, 0.0030f}},
                             {at(1.00), {0.95f, 0.20f, 0.10f, 0.0120f}}});
  }
  if (name == "contrast") {
    // Fig. 6: the lowest and the highest values enhanced, everything between clear.
    return TransferFunction({{at(0.00), {0.10f, 0.30f, 1.00f, 0.040f}},
                             {at(0.06), {0.20f, 0.60f, 1.00f, 0.004f}},
                             {at(0.10), {0.50f, 0.50f, 0.50f, 0.000f}},
                             {at(0.85), {0.60f, 0.60f, 0.40f, 0.000f}},
                             {at(0.93), {1.00f, 0.60f, 0.10f, 0.004f}},
                             {at(1.00), {1.00f, 0.20f, 0.05f, 0.040f}}});
  }
  throw UsageError("--tf: unknown preset '" + name + "' (density, contrast, or a file)");
}

Rgba TransferFunction::evaluate(double v) const {
  if (points_.empty()) return {};
  if (!(v > points_.front().value)) return points_.front().color;  // also NaN
  if (v >= points_.back().value) return points_.back().color;
  std::size_t i = 1;
  while (points_[i].value < v) ++i;
  const ControlPoint &p = points_[i - 1], &q = points_[i];
  const float t = static_cast<float>((v - p.value) / (q.value - p.value));
  return {p.color.r + t * (q.color.r - p.color.r), p.color.g + t * (q.color.g - p.color.g),
          p.color.b + t * (q.color.b - p.color.b), p.color.a + t * (q.color.a - p.color.a)};
}

float TransferFunction::maxOpacity(double lo, double hi) const {
  float m = std::max(evaluate(lo).a, evaluate(hi).a);
  for (const ControlPoint& p : points_) {
    if (p.value > lo && p.value < hi) m = std::max(m, p.color.a);
  }
  return m;
}

std::string TransferFunction::toText() const {
  std::ostringstream s;
  s.precision(9);
  for (const ControlPoint& p : points_) {
    s << p.value << " " << p.color.r << " " << p.color.g << " " << p.color.b << " " << p.color.a
      << "\n";
  }
  return s.str();
}

}  // namespace amrcast::render
