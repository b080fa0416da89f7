// Transfer functions (DESIGN §5): piecewise-linear control points in data units, opacity given
// per reference length, the text format, presets for the paper's two looks, and the 256-entry
// table over a quantized range.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace amrcast::render {

struct Rgba {
  float r = 0, g = 0, b = 0, a = 0;
};

struct ControlPoint {
  double value = 0;
  Rgba color;  // colour in [0,1], not premultiplied; a = opacity per reference length
};

class TransferFunction {
 public:
  TransferFunction() = default;
  explicit TransferFunction(std::vector<ControlPoint> points);

  // "value r g b a" per line, '#' starts a comment, values increasing. `where` names the source.
  static TransferFunction parse(const std::string& text, const std::string& where);
  static TransferFunction load(const std::string& path);
  // "density" (the paper's Fig. 5 look) or "contrast" (Fig. 6: low and high values
  // enhanced), spread over [lo, hi].
  static TransferFunction preset(const std::string& name, double lo, double hi);
  static bool isPreset(const std::string& name);

  // Piecewise-linear; below the first and above the last point the end points hold.
  Rgba evaluate(double value) const;
  // The largest opacity anywhere on [lo, hi].
  float maxOpacity(double lo, double hi) const;
  const std::vector<ControlPoint>& points() const { return points_; }
  std::string toText() const;

 private:
  std::vector<ControlPoint> points_;
};

}  // namespace amrcast::render
