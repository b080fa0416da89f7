// Transfer functions (DESIGN §5): piecewise-linear control points, opacity given per reference
// length, the text format, presets for the paper's two looks, and the 256-entry table over a
// quantized range.
//
// Colours are sRGB display values, as in matplotlib and ParaView; the renderer composites in
// linear light, so evaluate() returns linearized colours (interpolated in linear light between
// control points) and the PNG writer encodes back to sRGB. A value scale of log places the
// control points at log10 of the data value.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace amrcast::render {

struct Rgba {
  float r = 0, g = 0, b = 0, a = 0;
};

struct ControlPoint {
  double value = 0;  // data units, or log10 of them under the log scale
  Rgba color;        // sRGB display colour in [0,1], not premultiplied; a = opacity per ref. length
};

enum class ValueScale { kLinear, kLog };

// sRGB display value ↔ linear light (IEC 61966-2-1).
float srgbToLinear(float c);
float linearToSrgb(float c);

class TransferFunction {
 public:
  TransferFunction() = default;
  explicit TransferFunction(std::vector<ControlPoint> points,
                            ValueScale scale = ValueScale::kLinear);

  // "value r g b a" per line, '#' starts a comment, values not decreasing (two equal values
  // make a step), and an optional "scale log" line first (values are log10 of the data).
  // `where` names the source.
  static TransferFunction parse(const std::string& text, const std::string& where);
  static TransferFunction load(const std::string& path);
  // "density" (the paper's Fig. 5 look) or "contrast" (Fig. 6: low and high values
  // enhanced), spread over [lo, hi] (in scale coordinates).
  static TransferFunction preset(const std::string& name, double lo, double hi,
                                 ValueScale scale = ValueScale::kLinear);
  static bool isPreset(const std::string& name);

  // Linear-light colour and opacity at a data value. Piecewise-linear in scale coordinates;
  // below the first and above the last point the end points hold (also for values ≤ 0 under
  // the log scale, and NaN).
  Rgba evaluate(double value) const;
  // The same at a scale coordinate; `fromAbove` takes the upper side of a step.
  Rgba evaluateAt(double x, bool fromAbove = false) const;
  // The sRGB display colour at a data value, interpolated between the points as given (the
  // colour bar's colours).
  Rgba displayColor(double value) const;
  // The largest and the smallest opacity anywhere on the data values [lo, hi].
  float maxOpacity(double lo, double hi) const;
  float minOpacity(double lo, double hi) const;
  // A data value's scale coordinate, and back.
  double toScale(double value) const;
  double fromScale(double x) const;
  ValueScale scale() const { return scale_; }
  const std::vector<ControlPoint>& points() const { return points_; }
  std::string toText() const;

 private:
  template <typename Pick>
  float extremeOpacity(double lo, double hi, Pick pick) const;

  std::vector<ControlPoint> points_;  // as given: sRGB
  std::vector<ControlPoint> linear_;  // the same, colours linearized
  ValueScale scale_ = ValueScale::kLinear;
};

}  // namespace amrcast::render
