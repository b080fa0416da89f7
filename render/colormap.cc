// Colour maps and composed transfer functions; see colormap.h.
#include "render/colormap.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "common/error.h"

namespace amrcast::render {
namespace {

Colormap parseTable(const ColormapTable& t) {
  Colormap m;
  m.name = t.name;
  std::istringstream in(t.text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("# Source: ", 0) == 0) m.source = line.substr(10);
    if (line.empty() || line[0] == '#') continue;
    std::array<float, 3> c{};
    std::istringstream ls(line);
    if (!(ls >> c[0] >> c[1] >> c[2])) throw Error("colour map " + m.name + ": bad line " + line);
    m.colors.push_back(c);
  }
  if (m.colors.size() < 2) throw Error("colour map " + m.name + ": fewer than two colours");
  return m;
}

const std::map<std::string, Colormap>& maps() {
  static const std::map<std::string, Colormap> all = [] {
    std::map<std::string, Colormap> m;
    for (const ColormapTable& t : colormapTables()) m.emplace(t.name, parseTable(t));
    return m;
  }();
  return all;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

double number(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw UsageError(option + ": '" + text + "' is not a number");
  return v;
}

// An opacity shape over [lo, hi] (scale coordinates): its breakpoints and its value anywhere.
struct OpacityShape {
  enum Kind { kRamp, kFlat, kPeaks } kind = kRamp;
  double amount = 0.02;       // ramp top, flat level, peak height
  std::vector<double> peaks;  // scale coordinates
  double halfWidth = 0;       // of a peak, scale coordinates
  double lo = 0, hi = 1;

  double at(double x) const {
    switch (kind) {
      case kFlat:
        return amount;
      case kRamp:
        return amount * std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
      case kPeaks: {
        double a = 0;
        for (double p : peaks) a = std::max(a, amount * (1 - std::abs(x - p) / halfWidth));
        return a;
      }
    }
    return 0;
  }
  std::vector<double> breakpoints() const {
    std::vector<double> b{lo, hi};
    for (double p : peaks) b.insert(b.end(), {p - halfWidth, p, p + halfWidth});
    return b;
  }
};

const char* kOpacityForms = "ramp[:A], flat:A or peaks:V1,V2,...[@WIDTH]";

OpacityShape parseOpacity(const std::string& text, const TransferFunction& scaleOf, double lo,
                          double hi) {
  OpacityShape s;
  s.lo = lo;
  s.hi = hi;
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string arg = colon == std::string::npos ? "" : text.substr(colon + 1);
  auto opacity = [&](const std::string& a) {
    const double v = number(a, "--opacity");
    if (v < 0 || v > 1) throw UsageError("--opacity: " + a + " is not an opacity in [0, 1]");
    return v;
  };
  if (kind == "ramp") {
    s.kind = OpacityShape::kRamp;
    if (colon != std::string::npos) s.amount = opacity(arg);
  } else if (kind == "flat" && colon != std::string::npos) {
    s.kind = OpacityShape::kFlat;
    s.amount = opacity(arg);
  } else if (kind == "peaks" && !arg.empty()) {
    s.kind = OpacityShape::kPeaks;
    s.amount = 0.5;
    const std::size_t at = arg.find('@');
    double width = 0.02;
    if (at != std::string::npos) {
      width = number(arg.substr(at + 1), "--opacity");
      if (!(width > 0 && width <= 1))
        throw UsageError("--opacity: the peak width " + arg.substr(at + 1) +
                         " must lie in (0, 1] (a fraction of --range)");
    }
    s.halfWidth = width * (hi - lo) / 2;
    std::istringstream in(arg.substr(0, at));
    std::string v;
    while (std::getline(in, v, ',')) {
      const double value = number(v, "--opacity");
      const double x = scaleOf.toScale(value);
      if (!std::isfinite(x))
        throw UsageError("--opacity: the peak " + v + " is not positive, as --scale log needs");
      s.peaks.push_back(x);
    }
    if (s.peaks.empty()) throw UsageError("--opacity: '" + text + "' names no peak");
  } else {
    throw UsageError("--opacity: '" + text + "' is not " + kOpacityForms);
  }
  return s;
}

// The --tf part of a spec: a preset spread over [lo, hi], or a file (FILE:log for log10 values).
TransferFunction baseFunction(const TransferFunctionSpec& spec, ValueScale scale, double lo,
                              double hi) {
  const std::string name = spec.tf.empty() ? "density" : spec.tf;
  if (TransferFunction::isPreset(name)) return TransferFunction::preset(name, lo, hi, scale);
  std::string path = name;
  bool logValues = false;
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ":log") == 0) {
    path.resize(path.size() - 4);
    logValues = true;
  }
  // A bare word that is no file was meant as a preset.
  if (access(path.c_str(), F_OK) != 0 && path.find('/') == std::string::npos &&
      path.find('.') == std::string::npos) {
    throw UsageError("--tf: '" + name +
                     "' is neither a preset (density, contrast) nor a file (no such file)");
  }
  TransferFunction f = TransferFunction::load(path);
  if (logValues) {
    if (f.scale() == ValueScale::kLog)
      throw UsageError("--tf: " + path + " already says 'scale log'; drop the ':log'");
    return TransferFunction(f.points(), ValueScale::kLog);
  }
  if (f.scale() == scale) return f;
  if (f.scale() == ValueScale::kLog) {
    throw UsageError("--tf: " + path + " holds log10 values ('scale log'): use --scale log");
  }
  // Data-unit points placed on the log scale.
  std::vector<ControlPoint> pts = f.points();
  for (ControlPoint& p : pts) {
    if (!(p.value > 0))
      throw UsageError("--tf: " + path + " has the value " + std::to_string(p.value) +
                       ", which --scale log cannot place (or write it as FILE:log in log10)");
    p.value = std::log10(p.value);
  }
  return TransferFunction(std::move(pts), ValueScale::kLog);
}

}  // namespace

std::array<float, 3> Colormap::at(double t) const {
  const double x = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, 1.0) * (colors.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(x), colors.size() - 2);
  const float f = static_cast<float>(x - i);
  const std::array<float, 3>&a = colors[i], &b = colors[i + 1];
  return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])};
}

std::vector<std::string> colormapNames() {
  std::vector<std::string> names;
  for (const auto& [name, map] : maps()) names.push_back(name);
  return names;
}

const Colormap& colormap(const std::string& name) {
  const auto it = maps().find(name);
  if (it == maps().end())
    throw UsageError("--cmap: no colour map '" + name + "' (" + joined(colormapNames()) + ")");
  return it->second;
}

TransferFunction buildTransferFunction(const TransferFunctionSpec& spec, const std::string& var,
                                       double cellMin, double cellMax) {
  if (spec.scale != "linear" && spec.scale != "log")
    throw UsageError("--scale: '" + spec.scale + "' is not linear or log");
  const ValueScale scale = spec.scale == "log" ? ValueScale::kLog : ValueScale::kLinear;
  double lo = cellMin, hi = cellMax;
  if (spec.range) {
    std::tie(lo, hi) = *spec.range;
    if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi))
      throw UsageError("--range: LO must be less than HI");
  }
  if (scale == ValueScale::kLog && !(lo > 0)) {
    std::ostringstream s;
    s << "--scale log: '" << var << "' has cell values in [" << cellMin << ", " << cellMax << "]";
    if (spec.range) s << " and --range starts at " << lo;
    s << "; a log scale needs positive values (give --range LO,HI with LO > 0)";
    throw UsageError(s.str());
  }
  const TransferFunction scaleOf({}, scale);
  double a = scaleOf.toScale(lo), b = scaleOf.toScale(hi);
  if (!(b > a)) a -= 0.5, b = a + 1;  // a constant field sits in the middle of the map
  const bool fileOrPreset = !spec.tf.empty();
  const TransferFunction base = baseFunction(spec, scale, a, b);
  if (spec.cmap.empty() && spec.opacity.empty()) return base;

  // Colours from the map (or the base), opacity from the shape (or the base): sampled at the
  // map's entries and at every breakpoint of either, both sides of the base's steps.
  const Colormap* map = spec.cmap.empty() ? nullptr : &colormap(spec.cmap);
  std::optional<OpacityShape> shape;
  if (!spec.opacity.empty()) shape = parseOpacity(spec.opacity, scaleOf, a, b);
  if (!shape && !fileOrPreset) shape = parseOpacity("ramp", scaleOf, a, b);
  std::vector<double> xs;
  for (int i = 0; i < 256; ++i) xs.push_back(a + (b - a) * i / 255.0);
  if (shape) {
    for (double x : shape->breakpoints()) xs.push_back(x);
  }
  for (const ControlPoint& p : base.points()) xs.push_back(p.value);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<ControlPoint> pts;
  for (double x : xs) {
    for (bool above : {false, true}) {
      const Rgba linear = base.evaluateAt(x, above);
      ControlPoint p;
      p.value = x;
      if (map) {
        const std::array<float, 3> c = map->at((x - a) / (b - a));
        p.color = {c[0], c[1], c[2], 0};
      } else {
        p.color = {linearToSrgb(linear.r), linearToSrgb(linear.g), linearToSrgb(linear.b), 0};
      }
      p.color.a = shape ? static_cast<float>(shape->at(x)) : linear.a;
      // A second point only where the base steps.
      if (above && !pts.empty() && pts.back().color.a == p.color.a &&
          pts.back().color.r == p.color.r && pts.back().color.g == p.color.g &&
          pts.back().color.b == p.color.b)
        continue;
      pts.push_back(p);
    }
  }
  return TransferFunction(std::move(pts), scale);
}

}  // namespace amrcast::render
