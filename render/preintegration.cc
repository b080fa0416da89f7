// Pre-integration tables; see preintegration.h.
#include "render/preintegration.h"

#include <algorithm>
#include <stdexcept>

#include "common/error.h"

namespace amrcast::render {

const char* toString(Integration i) {
  return i == Integration::kPreintegrated ? "preintegrated" : "point";
}

Integration parseIntegration(const std::string& name) {
  if (name == "point") return Integration::kPoint;
  if (name == "preintegrated") return Integration::kPreintegrated;
  throw UsageError("--integration: unknown method '" + name + "' (point or preintegrated)");
}

bool sharpOpacity(const TransferFunction& tf, const dataset::Quantizer& q) {
  float last = tf.evaluate(q.dequantize(0)).a;
  for (int i = 1; i < 256; ++i) {
    const float a = tf.evaluate(q.dequantize(static_cast<std::uint8_t>(i))).a;
    if (std::fabs(a - last) > 0.01f) return true;
    last = a;
  }
  return false;
}

Preintegration::Preintegration(double x0, double x1, const std::vector<Rgba>& nodes,
                               const std::vector<Rgba>& opaqueColor) {
  if (nodes.size() < 2 || opaqueColor.size() + 1 != nodes.size())
    throw std::invalid_argument("Preintegration: cells + 1 nodes and one colour per cell");
  cells_ = static_cast<int>(nodes.size()) - 1;
  const double width = x1 > x0 && std::isfinite(x1 - x0) ? x1 - x0 : 1.0;
  x0_ = x0;
  scale_ = cells_ / width;
  h_ = width / cells_;
  nodes_.resize(nodes.size());
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const Rgba& c = nodes[n];
    Node& d = nodes_[n];
    // Opacity 1 has no finite extinction: the node is opaque, and so are its cells.
    const double a = std::max(0.0f, c.a);
    const double tau = a < 1 ? -std::log1p(-a) : 0;
    d.val[0] = tau, d.val[1] = c.r * tau, d.val[2] = c.g * tau, d.val[3] = c.b * tau;
  }
  opaque_ = opaqueColor;
  for (int c = 0; c < cells_; ++c) {
    if (opaque_[c].a >= 1) continue;
    if (nodes[c].a >= 1) {
      opaque_[c] = nodes[c];
    } else if (nodes[c + 1].a >= 1) {
      opaque_[c] = nodes[c + 1];
    }
  }
  // The running integrals (x in cells): the trapezoid of each cell, exact for integrands linear
  // within it; an opaque cell adds nothing, since no interval that touches it reads them.
  for (double& v : nodes_[0].cum) v = 0;
  for (int c = 0; c < cells_; ++c) {
    const Node& p = nodes_[c];
    Node& q = nodes_[c + 1];
    const bool opaque = opaque_[c].a >= 1;
    anyOpaque_ = anyOpaque_ || opaque;
    for (int i = 0; i < 4; ++i) q.cum[i] = p.cum[i] + (opaque ? 0 : 0.5 * (p.val[i] + q.val[i]));
  }
  opaqueAbove_.assign(static_cast<std::size_t>(cells_), cells_);
  opaqueBelow_.assign(static_cast<std::size_t>(cells_), -1);
  for (int c = cells_ - 1, next = cells_; c >= 0; --c) {
    if (opaque_[c].a >= 1) next = c;
    opaqueAbove_[c] = next;
  }
  for (int c = 0, last = -1; c < cells_; ++c) {
    if (opaque_[c].a >= 1) last = c;
    opaqueBelow_[c] = last;
  }
}

Preintegration Preintegration::forQ8(const std::array<Rgba, 256>& table, int perEntry) {
  const int cells = 255 * perEntry;
  std::vector<Rgba> nodes(static_cast<std::size_t>(cells) + 1);
  for (int n = 0; n <= cells; ++n) {
    const int i = std::min(n / perEntry, 254);
    const float f = static_cast<float>(n - i * perEntry) / static_cast<float>(perEntry);
    const Rgba &p = table[i], &q = table[i + 1];
    nodes[n] = {p.r + f * (q.r - p.r), p.g + f * (q.g - p.g), p.b + f * (q.b - p.b),
                p.a + f * (q.a - p.a)};
  }
  return Preintegration(0, 255, nodes, std::vector<Rgba>(static_cast<std::size_t>(cells)));
}

Preintegration Preintegration::forFloat(const TransferFunction& tf, double lo, double hi,
                                        int cells) {
  const std::vector<ControlPoint>& pts = tf.points();
  if (pts.empty()) return Preintegration(0, 1, {{}, {}}, {{}});
  double a = std::max(tf.toScale(lo), pts.front().value);
  double b = std::min(tf.toScale(hi), pts.back().value);
  if (!(a < b)) {
    // The transfer function is constant over the data (or the data one value): one cell.
    const double x = std::isfinite(a) ? a : pts.front().value;
    const Rgba c = tf.evaluateAt(x);
    return Preintegration(x, x + 1, {c, c}, {c.a >= 1 ? c : Rgba{}});
  }
  std::vector<Rgba> nodes(static_cast<std::size_t>(cells) + 1);
  for (int n = 0; n <= cells; ++n) nodes[n] = tf.evaluateAt(a + (b - a) * n / cells);
  // A control point of opacity 1 strictly inside a cell (a peak between nodes) makes it opaque.
  std::vector<Rgba> opaque(static_cast<std::size_t>(cells));
  for (const ControlPoint& p : pts) {
    if (!(p.color.a >= 1) || !(p.value > a && p.value < b)) continue;
    const int c = std::min(static_cast<int>((p.value - a) / (b - a) * cells), cells - 1);
    Rgba below = tf.evaluateAt(p.value), above = tf.evaluateAt(p.value, true);
    opaque[c] = below.a >= 1 ? below : above;
  }
  return Preintegration(a, b, nodes, opaque);
}

double Preintegration::runningExtinction(Pos p) const {
  return h_ * (nodes_[p.cell].cum[0] + (opaque_[p.cell].a >= 1 ? 0 : lower(p).v[0]));
}

// The interval reaches an opaque cell: what lies before it, then the opaque colour with α = 1.
void Preintegration::addOpaque(Pos a, Pos b, bool up, double dx, double length, SegmentAccum* seg,
                               double shade) const {
  const Pos &lo = up ? a : b, &hi = up ? b : a;
  const int stop = up ? opaqueAbove_[lo.cell] : opaqueBelow_[hi.cell];
  Piece before;
  if (up && stop > lo.cell) {
    const Piece u = upper(lo), m = between(lo.cell + 1, stop);
    for (int c = 0; c < 4; ++c) before.v[c] = u.v[c] + m.v[c];
  } else if (!up && stop < hi.cell) {
    const Piece w = lower(hi), m = between(stop + 1, hi.cell);
    for (int c = 0; c < 4; ++c) before.v[c] = w.v[c] + m.v[c];
  }
  if (dx > 0 && before.v[0] > 0) {
    // Its share of the length is its width over dx, its mean extinction v[0] over its width.
    const double alpha = -std::expm1(-length * before.v[0] / dx), s = alpha * shade / before.v[0];
    seg->add(s * before.v[1], s * before.v[2], s * before.v[3], alpha);
  }
  const Rgba& c = opaque_[stop];
  seg->add(c.r * shade, c.g * shade, c.b * shade, 1);
}

}  // namespace amrcast::render
