// Transfer functions; see transfer_function.h.
#include "render/transfer_function.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"

namespace amrcast::render {

float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linearToSrgb(float c) {
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

TransferFunction::TransferFunction(std::vector<ControlPoint> points, ValueScale scale)
    : points_(std::move(points)), linear_(points_), scale_(scale) {
  for (ControlPoint& p : linear_) {
    p.color.r = srgbToLinear(p.color.r);
    p.color.g = srgbToLinear(p.color.g);
    p.color.b = srgbToLinear(p.color.b);
  }
}

TransferFunction TransferFunction::parse(const std::string& text, const std::string& where) {
  std::vector<ControlPoint> pts;
  ValueScale scale = ValueScale::kLinear;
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
      std::string word, arg, extra;
      std::istringstream ws(line);
      if (!(ws >> word)) continue;  // blank or comment
      if (word == "scale" && pts.empty() && ws >> arg && (arg == "log" || arg == "linear") &&
          !(ws >> extra)) {
        scale = arg == "log" ? ValueScale::kLog : ValueScale::kLinear;
        continue;
      }
      throw FormatError(where + ":" + std::to_string(lineNo) +
                        ": expected 'value r g b a' (or a first line 'scale log|linear')");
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
    if (!pts.empty() && p.value < pts.back().value) {
      throw FormatError(where + ":" + std::to_string(lineNo) + ": values must not decrease");
    }
    if (pts.size() >= 2 && p.value == pts.back().value && pts[pts.size() - 2].value == p.value) {
      throw FormatError(where + ":" + std::to_string(lineNo) +
                        ": a step takes two points at one value, not three");
    }
    p.color = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
               static_cast<float>(c[3])};
    pts.push_back(p);
  }
  if (pts.empty()) throw FormatError(where + ": no control points");
  return TransferFunction(std::move(pts), scale);
}

TransferFunction TransferFunction::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw FormatError(path + ": " + (errno == ENOENT ? "no such file" : std::strerror(errno)) +
                      " (the transfer function)");
  }
  std::ostringstream s;
  s << in.rdbuf();
  return parse(s.str(), path);
}

bool TransferFunction::isPreset(const std::string& name) {
  return name == "density" || name == "contrast";
}

TransferFunction TransferFunction::preset(const std::string& name, double lo, double hi,
                                          ValueScale scale) {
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
                             {at(1.00), {0.95f, 0.20f, 0.10f, 0.0120f}}},
                            scale);
  }
  if (name == "contrast") {
    // Fig. 6: the lowest and the highest values enhanced, everything between clear.
    return TransferFunction({{at(0.00), {0.10f, 0.30f, 1.00f, 0.040f}},
                             {at(0.06), {0.20f, 0.60f, 1.00f, 0.004f}},
                             {at(0.10), {0.50f, 0.50f, 0.50f, 0.000f}},
                             {at(0.85), {0.60f, 0.60f, 0.40f, 0.000f}},
                             {at(0.93), {1.00f, 0.60f, 0.10f, 0.004f}},
                             {at(1.00), {1.00f, 0.20f, 0.05f, 0.040f}}},
                            scale);
  }
  throw UsageError("--tf: unknown preset '" + name + "' (density, contrast, or a file)");
}

double TransferFunction::toScale(double value) const {
  if (scale_ == ValueScale::kLinear) return value;
  return value > 0 ? std::log10(value) : -std::numeric_limits<double>::infinity();
}

double TransferFunction::fromScale(double x) const {
  return scale_ == ValueScale::kLinear ? x : std::pow(10.0, x);
}

Rgba TransferFunction::evaluate(double v) const {
  return evaluateAt(toScale(v));
}

namespace {

Rgba interpolate(const std::vector<ControlPoint>& pts, double x, bool fromAbove) {
  if (pts.empty()) return {};
  if (!(x > pts.front().value) && !(fromAbove && x == pts.front().value))
    return pts.front().color;  // also NaN
  if (x >= pts.back().value) return pts.back().color;
  // The interval (p, q] holding x, or [p, q) from above; p < q, so steps never divide by zero.
  std::size_t i = 1;
  while (fromAbove ? pts[i].value <= x : pts[i].value < x) ++i;
  const ControlPoint &p = pts[i - 1], &q = pts[i];
  const float t = static_cast<float>((x - p.value) / (q.value - p.value));
  return {p.color.r + t * (q.color.r - p.color.r), p.color.g + t * (q.color.g - p.color.g),
          p.color.b + t * (q.color.b - p.color.b), p.color.a + t * (q.color.a - p.color.a)};
}

}  // namespace

Rgba TransferFunction::evaluateAt(double x, bool fromAbove) const {
  return interpolate(linear_, x, fromAbove);
}

Rgba TransferFunction::displayColor(double value) const {
  return interpolate(points_, toScale(value), false);
}

// Opacity is piecewise linear: its extremes on [lo, hi] lie at the ends or at control points.
template <typename Pick>
float TransferFunction::extremeOpacity(double lo, double hi, Pick pick) const {
  const double a = toScale(lo), b = toScale(hi);
  float m = pick(evaluateAt(a).a, evaluateAt(b).a);
  for (const ControlPoint& p : points_) {
    if (p.value > a && p.value < b) m = pick(m, p.color.a);
  }
  return m;
}

float TransferFunction::maxOpacity(double lo, double hi) const {
  return extremeOpacity(lo, hi, [](float x, float y) { return std::max(x, y); });
}

float TransferFunction::minOpacity(double lo, double hi) const {
  return extremeOpacity(lo, hi, [](float x, float y) { return std::min(x, y); });
}

std::string TransferFunction::toText() const {
  std::ostringstream s;
  s.precision(9);
  if (scale_ == ValueScale::kLog) s << "scale log\n";
  for (const ControlPoint& p : points_) {
    s << p.value << " " << p.color.r << " " << p.color.g << " " << p.color.b << " " << p.color.a
      << "\n";
  }
  return s.str();
}

}  // namespace amrcast::render
