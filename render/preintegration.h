// Pre-integrated classification (Engel, Kraus & Ertl 2001), in the step-length-independent form
// of Lum, Wilson & Ma (2004): between two samples the value is taken as linear, and the interval's
// opacity is the exact integral of the transfer function's extinction over the values it
// crosses, read from one 1D table of running integrals, for an interval of any length.
//
// Over a coordinate x (the quantized value of 8-bit bricks, the scale coordinate of float data),
// the table holds at N + 1 evenly spaced nodes the extinction τ(x) = −ln(1 − a(x)) per reference
// length (a: the transfer function's opacity) and the colour-weighted c(x)·τ(x), and their running
// integrals T(x) and K(x); between nodes τ and c·τ are linear (T and K quadratic). An interval of
// L reference lengths from x_f to x_b then has
//   optical depth  D = L · (T(x_b) − T(x_f)) / (x_b − x_f)   (L · τ(x_f) when x_b = x_f),
//   opacity        α = 1 − exp(−D),
//   colour         α · (K(x_b) − K(x_f)) / (T(x_b) − T(x_f)),
// the colour being the extinction-weighted mean over the interval: the approximation is that the
// interval's own attenuation of its colour is left out (Lum et al.'s form). The differences are
// worked out cell by cell, so nearly equal ends never divide a rounding error by a tiny width.
//
// Opacity 1 has no finite τ: a cell whose transfer function reaches opacity 1 anywhere is opaque,
// stores no τ, and an interval that enters it ends the ray there (α = 1) with the colour there.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "dataset/q8_cache.h"
#include "render/over.h"
#include "render/transfer_function.h"

namespace amrcast::render {

enum class Integration { kPoint, kPreintegrated };

class Preintegration {
 public:
  // A position on the table: cell c (0 ≤ c < cells) and fraction f ∈ [0, 1] within it. An
  // aggregate without initializers, so that the casting loops' arrays of them cost nothing.
  struct Pos {
    int cell;
    double f;
  };

  // Nodes x0 + n·(x1 − x0)/cells for n = 0 … cells, with their linear-light colour and opacity
  // per reference length; for each cell, the colour where its transfer function reaches opacity 1
  // (opaqueColor[c].a ≥ 1), or opacity < 1 for a cell that does not.
  Preintegration(double x0, double x1, const std::vector<Rgba>& nodes,
                 const std::vector<Rgba>& opaqueColor);

  // The table of 8-bit data: x is the quantized value (0–255), the transfer function the 256
  // entries interpolated linearly (what point sampling classifies with), `perEntry` nodes per
  // entry.
  static Preintegration forQ8(const std::array<Rgba, 256>& table, int perEntry = 4);
  // The table of float data on the data values [lo, hi]: x is the scale coordinate
  // (tf.toScale), on the part of [toScale(lo), toScale(hi)] the control points span (the
  // transfer function is constant beyond them); the control points inside a cell decide whether
  // it reaches opacity 1.
  static Preintegration forFloat(const TransferFunction& tf, double lo, double hi,
                                 int cells = 4096);

  // Where x lies, clamped to the table (NaN: its start, as the transfer function holds its
  // first point for NaN).
  Pos locate(double x) const {
    double u = (x - x0_) * scale_;
    if (!(u > 0)) u = 0;
    if (u > cells_) u = cells_;
    const int c = std::min(static_cast<int>(u), cells_ - 1);
    return {c, u - c};
  }

  // Composites the interval from position a to position b, `length` reference lengths long,
  // behind what seg holds; the colour is scaled by `shade`.
  void addInterval(Pos a, Pos b, double length, SegmentAccum* seg, double shade = 1) const;
  // The n intervals pos[l] → pos[l + 1], length[l] reference lengths long, each as
  // addInterval without shading, with AVX2 and FMA (render/q8_kernel.cc, its only caller, defines
  // it; it runs only where the CPU has them): the same numbers but for the rounding of fused
  // multiply-adds and of libmvec's exp. Stops after the interval that leaves seg->t ≤ stopT;
  // returns the intervals taken. n ≤ 8.
  int addIntervalsAvx2(const Pos* pos, const double* length, int n, double stopT,
                       SegmentAccum* seg) const;

  // The running integrals at a position: T (x units × extinction per reference length) and K.
  double runningExtinction(Pos p) const;
  int cells() const { return cells_; }
  double x0() const { return x0_; }
  double scale() const { return scale_; }  // cells per x unit
  double x1() const { return x0_ + cells_ / scale_; }

 private:
  // Channel 0 is the extinction τ, channels 1–3 the colour-weighted c·τ; x in cells.
  struct Node {
    double cum[4];  // running integrals at the node
    double val[4];  // the integrands at the node (0 at an opaque node)
  };
  // Integrals over part of the line, and the width they cover (cells).
  struct Piece {
    double v[4] = {0, 0, 0, 0};
    double dx = 0;
  };
  Piece upper(Pos p) const;                       // from p up to its cell's upper node
  Piece lower(Pos p) const;                       // from its cell's lower node up to p
  Piece between(int fromNode, int toNode) const;  // whole cells
  void addOpaque(Pos a, Pos b, bool up, double dx, double length, SegmentAccum* seg,
                 double shade) const;

  double x0_ = 0, scale_ = 1, h_ = 1;  // scale_ = cells per x unit, h_ = 1 / scale_
  int cells_ = 1;
  bool anyOpaque_ = false;
  std::vector<Node> nodes_;
  std::vector<Rgba> opaque_;      // per cell: a ≥ 1 when opaque, with its colour
  std::vector<int> opaqueAbove_;  // per cell: the first opaque cell ≥ it, or cells_
  std::vector<int> opaqueBelow_;  // per cell: the last opaque cell ≤ it, or −1
};

// The hot part, inline: the casting loops call it per interval.

[[gnu::always_inline]] inline Preintegration::Piece Preintegration::upper(Pos p) const {
  // ∫_f^1 (v_n + s Δ) ds = (1 − f)(v_n + Δ(1 + f)/2)
  const Node &n = nodes_[p.cell], &m = nodes_[p.cell + 1];
  const double g = 0.5 * (1 + p.f);
  Piece r;
  r.dx = 1 - p.f;
  for (int c = 0; c < 4; ++c) r.v[c] = r.dx * (n.val[c] + g * (m.val[c] - n.val[c]));
  return r;
}

[[gnu::always_inline]] inline Preintegration::Piece Preintegration::lower(Pos p) const {
  // ∫_0^f (v_n + s Δ) ds = f (v_n + Δ f/2)
  const Node &n = nodes_[p.cell], &m = nodes_[p.cell + 1];
  const double g = 0.5 * p.f;
  Piece r;
  r.dx = p.f;
  for (int c = 0; c < 4; ++c) r.v[c] = r.dx * (n.val[c] + g * (m.val[c] - n.val[c]));
  return r;
}

[[gnu::always_inline]] inline Preintegration::Piece Preintegration::between(int fromNode,
                                                                            int toNode) const {
  Piece r;
  if (toNode <= fromNode) return r;
  const Node &n = nodes_[fromNode], &m = nodes_[toNode];
  r.dx = toNode - fromNode;
  for (int c = 0; c < 4; ++c) r.v[c] = m.cum[c] - n.cum[c];
  return r;
}

[[gnu::always_inline]] inline void Preintegration::addInterval(Pos a, Pos b, double length,
                                                               SegmentAccum* seg,
                                                               double shade) const {
  if (!(length > 0)) return;
  // Branch-free ordering: the value rises or falls at random from one interval to the next.
  const bool up = a.cell < b.cell || (a.cell == b.cell && a.f <= b.f);
  const int loCell = up ? a.cell : b.cell, hiCell = up ? b.cell : a.cell;
  const double loF = up ? a.f : b.f, hiF = up ? b.f : a.f;
  // The width in cells, from its parts so that nearly equal ends keep their precision.
  const double dx = (hiCell - loCell) + (hiF - loF);
  if (anyOpaque_ && (up ? opaqueAbove_[loCell] <= hiCell : opaqueBelow_[hiCell] >= loCell))
    return addOpaque(a, b, up, dx, length, seg, shade);
  double s[4];  // the integrals over the interval
  double width = dx;
  if (dx < 1e-3) {
    // Nearly equal ends: the integrands' values at the midpoint (the limit x_b → x_f), which in
    // one cell are exactly their means; no difference of nearly equal integrals.
    const double m = 0.5 * (loCell + loF + hiCell + hiF);
    const int c = std::min(static_cast<int>(m), cells_ - 1);
    const double g = m - c;
    const Node &p = nodes_[c], &q = nodes_[c + 1];
    s[0] = p.val[0] + g * (q.val[0] - p.val[0]);
    if (!(s[0] > 0)) return;  // transparent: no colour to weigh
    for (int i = 1; i < 4; ++i) s[i] = p.val[i] + g * (q.val[i] - p.val[i]);
    width = 1;
  } else {
    // The whole cells from lo's cell's lower node to hi's (none in one cell: exactly 0), and
    // the difference of the two ends' parts of their cells above those nodes, so that in one
    // cell it is a difference of that cell's integrals, not of running totals.
    const Node &n0 = nodes_[loCell], &m0 = nodes_[hiCell];
    const Node &n1 = nodes_[loCell + 1], &m1 = nodes_[hiCell + 1];
    const double gl = 0.5 * loF, gh = 0.5 * hiF;
    auto integral = [&](int i) {
      return (m0.cum[i] - n0.cum[i]) + (hiF * (m0.val[i] + gh * (m1.val[i] - m0.val[i])) -
                                        loF * (n0.val[i] + gl * (n1.val[i] - n0.val[i])));
    };
    // Extinction first: a transparent interval (most of them under a sharp transfer function)
    // ends here, before the colour integrals and the division.
    s[0] = integral(0);
    if (!(s[0] > 0)) return;
    for (int i = 1; i < 4; ++i) s[i] = integral(i);
  }
  const double depth = length * s[0] / width;
  if (!(depth > 0)) return;
  // 1 − exp(−D) loses relative precision for tiny D, but its absolute error stays ~1e-16.
  const double alpha = 1 - std::exp(-depth), r = alpha * shade / s[0];
  seg->add(r * s[1], r * s[2], r * s[3], alpha);
}

// Whether the transfer function's opacity is sharp over the quantized range `q`: it changes by
// more than 0.01 (per reference length) between two neighbouring 8-bit values somewhere, which
// point sampling misses between its samples (--integration auto then pre-integrates).
bool sharpOpacity(const TransferFunction& tf, const dataset::Quantizer& q);

const char* toString(Integration i);
Integration parseIntegration(const std::string& name);  // throws UsageError naming the option

}  // namespace amrcast::render
