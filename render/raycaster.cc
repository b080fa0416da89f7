// The ray caster; see raycaster.h.
#include "render/raycaster.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "common/error.h"
#include "common/thread_limit.h"
#include "common/trilinear.h"
#include "render/block_sample.h"
#include "render/occupancy.h"
#include "render/over.h"
#include "render/q8_kernel.h"
#include "render/visibility_order.h"

namespace amrcast::render {

double correctOpacity(double a, double w, double ref) {
  if (!(w > 0) || !(a > 0)) return 0;
  if (a >= 1) return 1;
  return -std::expm1(std::log1p(-a) * (w / ref));
}

namespace {

// A ray with its direction's reciprocals worked out once, for clipping it against many boxes.
struct ClipRay {
  ClipRay() = default;
  ClipRay(Vec3 origin, Vec3 direction) : o(origin), d(direction) {
    // A component so small that its reciprocal overflows is taken as parallel, like 0 (whose
    // reciprocal is infinite too). One division per axis.
    for (int a = 0; a < 3; ++a) {
      const double r = 1 / d[a];
      inv[a] = std::isfinite(r) ? r : 0;
    }
  }
  Vec3 o, d, inv;  // inv[a] = 1 / d[a]; 0 where the ray runs parallel to axis a
};

// ceil(x), as a first guess that callers correct: without SSE4.1 (this build targets plain
// x86-64) std::ceil is a libm call, about 23 instructions, twice per chord.
[[gnu::always_inline]] inline double ceilGuess(double x) {
  if (!(std::fabs(x) < 0x1p52)) return x;  // already whole, or not finite
  const double c = static_cast<double>(static_cast<std::int64_t>(x));
  return c < x ? c + 1 : c;
}

// One axis of the slab test; false if the ray runs parallel to it outside the box.
[[gnu::always_inline]] inline bool clipAxis(double o, double inv, double lo, double hi,
                                            bool upperClosed, double* t0, double* t1) {
  if (inv == 0) return !(o < lo || o > hi || (o == hi && !upperClosed));
  const double ta = (lo - o) * inv, tb = (hi - o) * inv;
  *t0 = std::max(*t0, std::min(ta, tb));
  *t1 = std::min(*t1, std::max(ta, tb));
  return true;
}

// The axes written out (Vec3's operator[] branches), for the tree walk's inner loop.
[[gnu::always_inline]] inline bool clip(const Box3& box, const bool upperClosed[3],
                                        const ClipRay& r, double* t0, double* t1) {
  double lo = -std::numeric_limits<double>::infinity(),
         hi = std::numeric_limits<double>::infinity();
  if (!clipAxis(r.o.x, r.inv.x, box.lo.x, box.hi.x, upperClosed[0], &lo, &hi) ||
      !clipAxis(r.o.y, r.inv.y, box.lo.y, box.hi.y, upperClosed[1], &lo, &hi) ||
      !clipAxis(r.o.z, r.inv.z, box.lo.z, box.hi.z, upperClosed[2], &lo, &hi))
    return false;
  *t0 = lo;
  *t1 = hi;
  return hi > lo;
}

}  // namespace

bool clipRay(const Box3& box, const bool upperClosed[3], Vec3 o, Vec3 d, double* t0, double* t1) {
  return clip(box, upperClosed, ClipRay(o, d), t0, t1);
}

namespace {

// A pixel's ray and its chord through the domain [T0, T1); under uniform sampling, the first and
// last sample indices of the chord, or that it holds none (sampled once, at its midpoint).
struct PixelRay {
  ClipRay ray;
  double T0 = 0, T1 = 0, kFirst = 0, kLast = 0;
  bool hit = false, midpointOnly = false;
};

// What a render works out once and shares between its tracers: the 8-bit transfer function
// table and its optical depths, the table of each step blocks are point-sampled with, the
// pre-integration tables (the 8-bit one if any loaded block is 8-bit, the float one if any is
// float), and the boxes that hold each 8-bit block's visible cells
// (occupancy.h).
struct Tables {
  std::array<Rgba, 256> entries;  // tableFor(tf, quantizer)
  std::array<double, 256> depth;  // optical depth per unit length of each entry
  // Per step: the entries with the opacity of a sample standing for exactly that step.
  std::vector<std::pair<double, std::array<StepEntry, 256>>> steps;
  std::optional<Preintegration> q8, flt;
  // Per block: where its chord is sampled, padded by a thousandth of a cell so that no sample
  // the kernel's float positions put in a visible cell falls outside; none: the whole block.
  std::shared_ptr<const std::vector<std::optional<Box3>>> occupied;  // none: no skipping
};

// The step block b is sampled with.
double stepOf(const Volume& v, const VolumeBlock& b, const RenderOptions& o) {
  return o.sampling == Sampling::kUniform ? v.finestCell * o.stepFactor
                                          : std::min({b.cell.x, b.cell.y, b.cell.z}) * o.stepFactor;
}

// The entries with their opacities corrected for a sample standing for exactly `step`.
std::array<StepEntry, 256> stepEntries(const std::array<Rgba, 256>& table, double step,
                                       double ref) {
  std::array<StepEntry, 256> t;
  for (int i = 0; i < 256; ++i) {
    const Rgba& c = table[i];
    t[i] = {c.r, c.g, c.b, static_cast<float>(correctOpacity(c.a, step, ref))};
  }
  return t;
}

// The visible cells' box of every loaded 8-bit block whose value range holds a transparent
// entry (the others are visible throughout); an empty box where none is visible.
std::vector<std::optional<Box3>> occupiedBoxes(const Volume& v,
                                               const std::array<Rgba, 256>& table) {
  std::vector<std::optional<Box3>> boxes(v.blocks.size());
  tbb::parallel_for(std::size_t{0}, v.blocks.size(), [&](std::size_t id) {
    const VolumeBlock& b = v.blocks[id];
    if (!b.loaded || !b.q8) return;
    bool anyTransparent = false;
    for (int q = b.qmin; q <= b.qmax; ++q) anyTransparent = anyTransparent || !(table[q].a > 0);
    if (!anyTransparent) return;
    const CellBox c = occupiedCells(b.q8, b.verts, table);
    if (c.lo == Index3{0, 0, 0} && c.hi == Index3{b.verts.i - 1, b.verts.j - 1, b.verts.k - 1})
      return;  // visible throughout
    if (c.empty()) {
      boxes[id] = Box3{b.box.lo, b.box.lo};
      return;
    }
    Box3 box;
    for (int a = 0; a < 3; ++a) {
      const double pad = 1e-3 * b.cell[a];
      box.lo[a] = b.box.lo[a] + static_cast<double>(c.lo[a]) * b.cell[a] - pad;
      box.hi[a] = b.box.lo[a] + static_cast<double>(c.hi[a]) * b.cell[a] + pad;
    }
    boxes[id] = box;
  });
  return boxes;
}

// `boxes`: the volume's boxes of visible cells under this transfer function, if known.
Tables tablesFor(const Volume& v, const TransferFunction& tf, const RenderOptions& o,
                 std::shared_ptr<const std::vector<std::optional<Box3>>> boxes = nullptr) {
  Tables t;
  t.entries = tableFor(tf, v.quantizer);
  const double ref = o.referenceLength > 0 ? o.referenceLength : v.finestCell;
  for (int i = 0; i < 256; ++i) {
    const double a = t.entries[i].a;
    t.depth[i] = a >= 1 ? std::numeric_limits<double>::max() : -std::log1p(-a) / ref;
  }
  bool q8 = false, flt = false;
  for (const VolumeBlock& b : v.blocks) {
    if (b.loaded) (b.q8 ? q8 : flt) = true;
  }
  // Both integrations: an interval between two samples outside the box lies in invisible cells,
  // so every value it passes has opacity 0 and so has its pre-integrated extinction.
  if (o.skipEmpty)
    t.occupied =
        boxes
            ? std::move(boxes)
            : std::make_shared<const std::vector<std::optional<Box3>>>(occupiedBoxes(v, t.entries));
  if (o.integration != Integration::kPreintegrated) {
    if (o.shade) return t;
    for (const VolumeBlock& b : v.blocks) {
      if (!b.loaded || !b.q8) continue;
      const double step = stepOf(v, b, o);
      if (std::none_of(t.steps.begin(), t.steps.end(),
                       [&](const auto& s) { return s.first == step; }))
        t.steps.emplace_back(step, stepEntries(t.entries, step, ref));
    }
    return t;
  }
  if (q8) t.q8.emplace(Preintegration::forQ8(t.entries));
  const bool known = v.valueMin <= v.valueMax;
  const double inf = std::numeric_limits<double>::infinity();
  if (flt)
    t.flt.emplace(
        Preintegration::forFloat(tf, known ? v.valueMin : -inf, known ? v.valueMax : inf));
  return t;
}

}  // namespace

// The last render's tables, the boxes of visible cells (which depend on the volume and the
// transfer function alone, so renders with other options share them too) and what they were
// built from. Renders may run side by side (--target-psnr's probes): the lock guards the state,
// never the building, which runs parallel loops (a thread waiting in one may take up another
// render that wants the lock).
struct RenderCache::State {
  std::mutex mutex;
  const Volume* volume = nullptr;
  std::size_t blocks = 0;
  std::vector<ControlPoint> points;
  ValueScale scale = ValueScale::kLinear;
  std::shared_ptr<const std::vector<std::optional<Box3>>> boxes;
  Integration integration = Integration::kPoint;
  Sampling sampling = Sampling::kAdaptive;
  double stepFactor = 0, referenceLength = 0;
  bool shade = false, skipEmpty = false;
  std::shared_ptr<const Tables> tables;

  bool sameScene(const Volume& v, const TransferFunction& tf) const {
    auto same = [](const ControlPoint& a, const ControlPoint& b) {
      return a.value == b.value && a.color.r == b.color.r && a.color.g == b.color.g &&
             a.color.b == b.color.b && a.color.a == b.color.a;
    };
    return volume == &v && blocks == v.blocks.size() && scale == tf.scale() &&
           points.size() == tf.points().size() &&
           std::equal(points.begin(), points.end(), tf.points().begin(), same);
  }
  bool sameOptions(const RenderOptions& o) const {
    return integration == o.integration && sampling == o.sampling && stepFactor == o.stepFactor &&
           referenceLength == o.referenceLength && shade == o.shade && skipEmpty == o.skipEmpty;
  }
};

RenderCache::RenderCache() : state_(std::make_unique<State>()) {}
RenderCache::~RenderCache() = default;

namespace {

// The render's tables: the cache's when they were built from the same inputs, else new ones
// (kept in the cache, if any).
std::shared_ptr<const Tables> tablesFor(const Volume& v, const TransferFunction& tf,
                                        const RenderOptions& o, RenderCache* cache) {
  if (!cache) return std::make_shared<const Tables>(tablesFor(v, tf, o));
  RenderCache::State& s = cache->state();
  std::shared_ptr<const std::vector<std::optional<Box3>>> boxes;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (s.sameScene(v, tf)) {
      if (s.tables && s.sameOptions(o)) return s.tables;
      boxes = s.boxes;
    }
  }
  auto t = std::make_shared<const Tables>(tablesFor(v, tf, o, boxes));
  const std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.sameScene(v, tf)) {
    s.volume = &v, s.blocks = v.blocks.size();
    s.points = tf.points(), s.scale = tf.scale();
    s.boxes = nullptr;
  }
  if (t->occupied) s.boxes = t->occupied;
  s.tables = t;
  s.integration = o.integration, s.sampling = o.sampling, s.stepFactor = o.stepFactor;
  s.referenceLength = o.referenceLength, s.shade = o.shade, s.skipEmpty = o.skipEmpty;
  return t;
}

class Tracer {
 public:
  Tracer(const Volume& v, const Camera& c, const TransferFunction& tf, const RenderOptions& o,
         const Tables& tables)
      : v_(v), cam_(c), rays_(c), tf_(tf), o_(o), tables_(tables), table_(tables.entries) {
    ref_ = o.referenceLength > 0 ? o.referenceLength : v.finestCell;
    uniformStep_ = v.finestCell * o.stepFactor;
    // The overlay's colour premultiplied, in linear light.
    const float a = o.overlay.color[3];
    for (int i = 0; i < 3; ++i) overlay_.rgba[i] = srgbToLinear(o.overlay.color[i]) * a;
    overlay_.rgba[3] = a;
  }

  double stepFor(const VolumeBlock& b) const { return stepOf(v_, b, o_); }

  // The ray through pixel (x, y) and its domain chord (computed once per pixel and view).
  PixelRay prepare(int x, int y) const {
    PixelRay p;
    Vec3 o, d;
    rays_.ray(x, y, &o, &d);
    p.ray = ClipRay(o, d);
    const bool closed[3] = {true, true, true};
    if (!clip(v_.domain, closed, p.ray, &p.T0, &p.T1)) return p;
    p.T0 = std::max(p.T0, 0.0);
    if (!(p.T1 > p.T0)) return p;
    p.hit = true;
    if (o_.sampling != Sampling::kUniform) return p;
    // Uniform sampling: a chord holding no t_k is sampled once, at its midpoint.
    const double step = uniformStep_;
    p.kFirst = std::ceil(p.T0 / step);
    while (p.kFirst * step < p.T0) p.kFirst += 1;
    while (p.kFirst > 0 && (p.kFirst - 1) * step >= p.T0) p.kFirst -= 1;
    p.kLast = std::ceil(p.T1 / step) - 1;
    if (!(p.kLast * step < p.T1)) p.kLast -= 1;
    while ((p.kLast + 1) * step < p.T1) p.kLast += 1;
    p.midpointOnly = !(p.kFirst * step < p.T1);
    return p;
  }

  int segments(int x, int y, int id, RaySegment out[2], std::uint64_t* samples,
               std::uint64_t* segs) {
    return segments(prepare(x, y), id, out, samples, segs);
  }

  const Volume& volume() const { return v_; }

  // A buffer of n rays (a tile's), kept for the thread's life: a render makes a tracer per
  // range of tiles, and a probe's ranges are single tiles, so a buffer per tracer cost an
  // allocation and a 112 KiB clear per tile. A tile is cast without a break on its thread, so
  // no other tile takes the buffer meanwhile.
  static PixelRay* tileRays(int n) {
    thread_local std::vector<PixelRay> rays;
    if (rays.size() < static_cast<std::size_t>(n)) rays.resize(static_cast<std::size_t>(n));
    return rays.data();
  }

  // The ray segments one block gives pixel (x, y): the block-edge overlay (if any) and the
  // block's own, each at the block's entry depth. Returns how many were written (0–2).
  int segments(const PixelRay& p, int id, RaySegment out[2], std::uint64_t* samples,
               std::uint64_t* segs) {
    double t0, t1, live0, live1;
    const VolumeBlock& b = v_.blocks[static_cast<std::size_t>(id)];
    if (!chord(p, b, &t0, &t1)) return 0;
    if (!visible(p, id, &live0, &live1)) live0 = live1 = -1;  // samples nothing
    return segments(p, id, t0, t1, out, samples, segs, live0, live1);
  }

  // The chord [t0, t1) of a pixel's ray through a block, within the domain; false if empty.
  [[gnu::always_inline]] static bool chord(const PixelRay& p, const VolumeBlock& b, double* t0,
                                           double* t1) {
    if (!p.hit || !clip(b.box, b.upperClosed, p.ray, t0, t1)) return false;
    *t0 = std::max(*t0, p.T0);
    *t1 = std::min(*t1, p.T1);
    return *t1 > *t0;
  }

  // Where a pixel's ray meets block id's visible cells (Tables::occupied): [*live0, *live1],
  // unbounded when the block has no such box; false when the ray misses them.
  bool visible(const PixelRay& p, int id, double* live0, double* live1) const {
    *live0 = -std::numeric_limits<double>::infinity();
    *live1 = std::numeric_limits<double>::infinity();
    if (!tables_.occupied) return true;
    const std::optional<Box3>& box = (*tables_.occupied)[static_cast<std::size_t>(id)];
    if (!box) return true;
    const bool closed[3] = {true, true, true};
    return clip(*box, closed, p.ray, live0, live1);
  }

  // segments() for a chord already found, sampled only in [live0, live1] (visible()).
  int segments(const PixelRay& p, int id, double t0, double t1, RaySegment out[2],
               std::uint64_t* samples, std::uint64_t* segs,
               double live0 = -std::numeric_limits<double>::infinity(),
               double live1 = std::numeric_limits<double>::infinity()) {
    pr_ = &p;
    samples_ = samples;
    const VolumeBlock& b = v_.blocks[static_cast<std::size_t>(id)];
    int n = 0;
    if (o_.overlay.draws(b) && t0 > pr_->T0 && onEdge(b, t0)) {
      out[n] = overlay_;
      out[n++].depth = t0;
    }
    const SegmentAccum seg = block(b, t0, t1, live0, live1);
    if (seg.a > 0) {
      out[n++] = {t0,
                  {static_cast<float>(seg.r), static_cast<float>(seg.g), static_cast<float>(seg.b),
                   static_cast<float>(seg.a)}};
    }
    *segs += static_cast<std::uint64_t>(n);
    return n;
  }

 private:
  // Whether the ray enters the block within half the overlay's width of one of its edges.
  bool onEdge(const VolumeBlock& b, double t) const {
    const Vec3 p = pr_->ray.o + pr_->ray.d * t;
    const double w = 0.5 * o_.overlay.width * cam_.pixelWidth(t);
    int near = 0;
    for (int a = 0; a < 3; ++a)
      near += (std::fabs(p[a] - b.box.lo[a]) < w || std::fabs(p[a] - b.box.hi[a]) < w) ? 1 : 0;
    return near >= 2;
  }

  // Value (data units, or fractional quantized value for q8) and optional gradient at p.
  static double sample(const VolumeBlock& b, Vec3 p, Vec3* grad) { return sampleBlock(b, p, grad); }

  Rgba classify(const VolumeBlock& b, double value) const {
    if (!b.q8) return tf_.evaluate(value);
    const double q = std::min(std::max(value, 0.0), 255.0);
    const int i = std::min(static_cast<int>(q), 254);
    const float f = static_cast<float>(q - i);
    const Rgba &p = table_[i], &n = table_[i + 1];
    return {p.r + f * (n.r - p.r), p.g + f * (n.g - p.g), p.b + f * (n.b - p.b),
            p.a + f * (n.a - p.a)};
  }

  void addSample(const VolumeBlock& b, double t, double w, SegmentAccum& seg) {
    Vec3 grad;
    const Vec3 p = pr_->ray.o + pr_->ray.d * t;
    const double value = sample(b, p, o_.shade ? &grad : nullptr);
    const Rgba c = classify(b, value);
    const double a = correctOpacity(c.a, w, ref_);
    if (a <= 0) return;
    const double shade = o_.shade ? shadeFactor(grad) : 1;
    seg.add(a * c.r * shade, a * c.g * shade, a * c.b * shade, a);
  }

  // Calls single(t, w) or run(k0, k1, wFirst, wLast, whole) for the samples of the block's
  // chord [t0, t1): single for one sample at t standing for length w; run for the samples
  // t_k = k·step, k0 ≤ k < k1, each standing for one step except the first (wFirst) and the
  // last (wLast), part of a run of `whole` samples. Both return true to stop (early
  // termination). Only the samples in [live0, live1] are taken (the rest are known to be
  // transparent); they stand for the same lengths as when all are taken.
  template <typename Single, typename Run>
  [[gnu::always_inline]] inline void forEachSample(double t0, double t1, double step, double live0,
                                                   double live1, Single&& single, Run&& run) {
    const bool uniform = o_.sampling == Sampling::kUniform;
    auto live = [&](double t) { return t >= live0 && t <= live1; };
    if (uniform && pr_->midpointOnly) {
      const double tm = 0.5 * (pr_->T0 + pr_->T1);
      if (tm >= t0 && tm < t1 && live(tm)) single(tm, pr_->T1 - pr_->T0);
      return;
    }
    double kBegin, kEnd;
    samplesIn(t0, t1, step, bc_.inverseStep, &kBegin, &kEnd);
    if (!(kEnd > kBegin)) {
      // Adaptive sampling: a chord holding no t_k is sampled once, at its midpoint.
      const double tm = 0.5 * (t0 + t1);
      if (!uniform && live(tm)) single(tm, t1 - t0);
      return;
    }
    // The first and last samples of the chord (the domain's under uniform sampling, so that
    // a block edge changes nothing; the block's under adaptive sampling) also stand for the
    // chord's ends, so that the samples' intervals tile it whatever its length.
    const double firstK = uniform ? pr_->kFirst : kBegin, lastK = uniform ? pr_->kLast : kEnd - 1;
    const double lo = uniform ? pr_->T0 : t0, hi = uniform ? pr_->T1 : t1;
    auto length = [&](double k) {
      const double t = k * step;
      if (k != firstK && k != lastK) return step;
      return (k == lastK ? hi : t + 0.5 * step) - (k == firstK ? lo : t - 0.5 * step);
    };
    double k0 = kBegin, k1 = kEnd;
    if (live0 > t0 || live1 < t1) {
      samplesIn(live0, live1, step, bc_.inverseStep, &k0, &k1);
      while (k1 * step <= live1) k1 += 1;  // live1 itself is live
      k0 = std::max(k0, kBegin), k1 = std::min(k1, kEnd);
      if (!(k1 > k0)) return;
    }
    run(k0, k1, length(k0), k1 - k0 == 1 ? length(k0) : length(k1 - 1), kEnd - kBegin);
  }

  // What casting a block needs that does not depend on the ray, worked out when the block
  // changes (a tile casts one block's pixels in a row).
  struct BlockConstants {
    const VolumeBlock* block = nullptr;
    double step = 0, inverseStep = 0;
    const StepEntry* table = nullptr;  // q8 without shading: the step's table
    Vec3 inverseCell;
  };

  const BlockConstants& constantsFor(const VolumeBlock& b) {
    if (bc_.block == &b) return bc_;
    bc_.block = &b;
    bc_.step = stepFor(b);
    bc_.inverseStep = 1 / bc_.step;
    const bool point = o_.integration != Integration::kPreintegrated;
    bc_.table = point && b.q8 && !o_.shade ? stepTable(bc_.step) : nullptr;
    bc_.inverseCell = {1 / b.cell.x, 1 / b.cell.y, 1 / b.cell.z};
    return bc_;
  }

  // The current ray in the 8-bit brick's cell coordinates.
  // Every field written once (no zero-fill first: a `rep stos` per segment showed in profiles).
  Q8Ray q8Ray(const VolumeBlock& b, const BlockConstants& bk, double stopT) const {
    const Vec3& inv = bk.inverseCell;
    const Vec3 &o = pr_->ray.o, &d = pr_->ray.d, &lo = b.box.lo;
    return {b.q8,
            static_cast<int>(b.verts.i),
            static_cast<int>(b.verts.j),
            static_cast<int>(b.verts.k),
            (o.x - lo.x) * inv.x,
            (o.y - lo.y) * inv.y,
            (o.z - lo.z) * inv.z,
            d.x * inv.x,
            d.y * inv.y,
            d.z * inv.z,
            bk.step,
            nullptr,
            nullptr,
            stopT,
            0};
  }

  // The block's own segment of the current ray over [t0, t1), sampled in [live0, live1].
  SegmentAccum block(const VolumeBlock& b, double t0, double t1, double live0, double live1) {
    SegmentAccum seg;
    if (!b.loaded) return seg;  // culled: invisible under this transfer function, or out of view
    live0 = std::max(t0, live0), live1 = std::min(t1, live1);
    if (!(live1 >= live0)) return seg;
    const BlockConstants& bk = constantsFor(b);
    const double step = bk.step;
    // Early termination within the segment: its own opacity reaches et (what lies in front of
    // it is the compositor's business, so that every path gives the same segments).
    const double et = o_.earlyTermination;
    const double stopT = et < 1 ? 1 - et : -1;
    if (o_.integration == Integration::kPreintegrated) {
      double kBegin, kEnd;
      samplesIn(t0, t1, step, bc_.inverseStep, &kBegin, &kEnd);
      if (!liveIntervals(step, live0, live1, &t0, &t1, &kBegin, &kEnd)) return seg;
      if (b.q8 && !o_.shade) {
        *samples_ += static_cast<std::uint64_t>(castQ8Preintegrated(
            q8Ray(b, bk, stopT), *tables_.q8, t0, t1, kBegin, kEnd, 1 / ref_, &seg, o_.simd));
      } else {
        preintegrated(b, t0, t1, kBegin, kEnd, step, stopT, &seg);
      }
      return seg;
    }
    if (const StepEntry* table = bk.table) {
      Q8Ray r = q8Ray(b, bk, stopT);
      r.table = table;
      r.depth = tables_.depth.data();
      std::uint64_t count = 0;
      forEachSample(
          t0, t1, step, live0, live1,
          [&](double t, double w) {
            sampleQ8(r, t, w, &seg);
            ++count;
            return seg.t <= stopT;
          },
          [&](double k0, double k1, double wFirst, double wLast, double whole) {
            r.runSamples = whole;
            count += static_cast<std::uint64_t>(castQ8(r, k0, k1, wFirst, wLast, &seg, o_.simd));
            return seg.t <= stopT;
          });
      *samples_ += count;
    } else {
      auto single = [&](double t, double w) {
        addSample(b, t, w, seg);
        ++*samples_;
        return seg.t <= stopT;
      };
      forEachSample(t0, t1, step, live0, live1, single,
                    [&](double k0, double k1, double wFirst, double wLast, double) {
                      for (double k = k0; k < k1; k += 1) {
                        if (single(k * step, k == k0 ? wFirst : k + 1 < k1 ? step : wLast))
                          return true;
                      }
                      return false;
                    });
    }
    return seg;
  }

  // Pre-integration's intervals of the chord [*t0, *t1) with the samples k·step, k in
  // [*kBegin, *kEnd), that meet [live0, live1] (visible()): from the last of the chord's points
  // (its entry and its samples) at or before live0 to the first at or after live1. The
  // intervals left out lie outside the visible cells' box (its padding is far above the
  // kernel's rounding of positions): every value along them is in a cell that is transparent
  // for all its values, so their extinction integral is 0 and the segment is the same to the
  // bit. False when no interval is left.
  static bool liveIntervals(double step, double live0, double live1, double* t0, double* t1,
                            double* kBegin, double* kEnd) {
    if (!(*kEnd > *kBegin)) return true;  // one interval, entry to exit
    if (live0 >= *kBegin * step) {
      double a = std::floor(live0 / step);
      while ((a + 1) * step <= live0) a += 1;
      while (a * step > live0) a -= 1;
      a = std::min(a, *kEnd - 1);
      *t0 = a * step, *kBegin = a + 1;
    }
    if (live1 <= (*kEnd - 1) * step) {
      double e = std::ceil(live1 / step);
      while (e * step < live1) e += 1;
      while ((e - 1) * step >= live1) e -= 1;
      e = std::max(e, *kBegin - 1);
      *t1 = e * step, *kEnd = e;
    }
    return *t1 > *t0;
  }

  // The t_k = k·step in [t0, t1): k in [*kBegin, *kEnd), decided with the same products as the
  // positions (the reciprocal only gives the first guess, so it may be off by one).
  static void samplesIn(double t0, double t1, double step, double inverseStep, double* kBegin,
                        double* kEnd) {
    double b = ceilGuess(t0 * inverseStep);
    while (b * step < t0) b += 1;
    while (b > 0 && (b - 1) * step >= t0) b -= 1;
    double e = std::max(b, ceilGuess(t1 * inverseStep));
    while (e * step < t1) e += 1;
    while (e > b && (e - 1) * step >= t1) e -= 1;
    *kBegin = b, *kEnd = e;
  }

  // Pre-integration over the chord [t0, t1) with the samples t_k = k·step, k in [kBegin, kEnd),
  // between: the field at t0, at every t_k and at t1, and each interval between them integrated
  // (preintegration.h), so that the chord is covered exactly and no sample stands for any length
  // outside it.
  void preintegrated(const VolumeBlock& b, double t0, double t1, double kBegin, double kEnd,
                     double step, double stopT, SegmentAccum* seg) {
    const Preintegration& table = b.q8 ? *tables_.q8 : *tables_.flt;
    const double invRef = 1 / ref_;
    double shade = 1;
    auto at = [&](double t) {
      Vec3 grad;
      const Vec3 p = pr_->ray.o + pr_->ray.d * t;
      const double value = sample(b, p, o_.shade ? &grad : nullptr);
      if (o_.shade) shade = shadeFactor(grad);
      return table.locate(b.q8 ? value : tf_.toScale(value));
    };
    Preintegration::Pos prev = at(t0);
    double prevT = t0, prevShade = shade;
    std::uint64_t count = 1;
    for (double k = kBegin;; k += 1) {
      const bool last = !(k < kEnd);
      const double t = last ? t1 : k * step;
      const Preintegration::Pos cur = at(t);
      ++count;
      table.addInterval(prev, cur, (t - prevT) * invRef, seg, 0.5 * (prevShade + shade));
      if (last || seg->t <= stopT) break;
      prev = cur, prevT = t, prevShade = shade;
    }
    *samples_ += count;
  }

  // The headlight's factor for a gradient: 1 where the field does not change.
  double shadeFactor(Vec3 grad) const {
    const double g = std::sqrt(grad.x * grad.x + grad.y * grad.y + grad.z * grad.z);
    if (!(g > 0)) return 1;
    return 0.25 +
           0.75 * std::fabs(
                      (grad.x * pr_->ray.d.x + grad.y * pr_->ray.d.y + grad.z * pr_->ray.d.z) / g);
  }

  // The transfer function table with opacities corrected for a sample standing for exactly
  // `step` (one per step: adaptive sampling has one per level), from Tables::steps, which has
  // the step of every loaded 8-bit block under point integration without shading.
  const StepEntry* stepTable(double step) const {
    for (const auto& [s, t] : tables_.steps) {
      if (s == step) return t.data();
    }
    throw std::logic_error("the render's tables have no table for a step it samples");
  }

  const Volume& v_;
  const Camera& cam_;
  BlockConstants bc_;
  RayGenerator rays_;
  const TransferFunction& tf_;
  const RenderOptions& o_;
  const Tables& tables_;
  const std::array<Rgba, 256>& table_;
  double ref_ = 1, uniformStep_ = 1;
  RaySegment overlay_;
  const PixelRay* pr_ = nullptr;  // the current ray
  std::uint64_t* samples_ = nullptr;
};

}  // namespace

void footprint(const Camera& cam, const Box3& b, int* x0, int* y0, int* x1, int* y1) {
  double fx0, fy0, fx1, fy1;
  if (cam.screenBounds(b, &fx0, &fy0, &fx1, &fy1) < 8) {
    *x0 = 0, *y0 = 0, *x1 = cam.width, *y1 = cam.height;
    return;
  }
  *x0 = std::max(0, static_cast<int>(std::floor(fx0)) - 1);
  *y0 = std::max(0, static_cast<int>(std::floor(fy0)) - 1);
  *x1 = std::min(cam.width, static_cast<int>(std::ceil(fx1)) + 1);
  *y1 = std::min(cam.height, static_cast<int>(std::ceil(fy1)) + 1);
}

namespace {

// The image in square tiles, each with the blocks whose footprint meets it, front to back: the
// unit of work of both renderers. A tile is cast by one thread from its first block to its last,
// so the image does not depend on the thread count, and each of its pixels' rays is made once.
struct Tiles {
  static constexpr int kSize = 32;
  struct Entry {
    int block, x0, y0, x1, y1;  // the block's footprint (of its visible cells, if inner)
    bool inner;                 // only rays that meet its visible cells take anything from it
  };
  int width = 0, height = 0, across = 0, down = 0;
  std::vector<std::vector<Entry>> lists;
  int count() const { return across * down; }
};

// The tiles of the blocks `take` accepts, among those loaded or drawn by the overlay.
template <typename Take>
Tiles binBlocks(const Volume& volume, const Camera& camera, const RenderOptions& options,
                const Tables& tables, Take&& take) {
  Tiles t;
  t.width = camera.width, t.height = camera.height;
  t.across = (camera.width + Tiles::kSize - 1) / Tiles::kSize;
  t.down = (camera.height + Tiles::kSize - 1) / Tiles::kSize;
  t.lists.resize(static_cast<std::size_t>(t.count()));
  // Blocks not loaded (culled) may still draw their edges under the overlay.
  const std::vector<int> order = frontToBack(volume, camera, [&](const VolumeBlock& b) {
    return (b.loaded || options.overlay.draws(b)) && take(static_cast<int>(&b - &volume.blocks[0]));
  });
  for (int id : order) {
    Tiles::Entry e{id, 0, 0, 0, 0, false};
    const VolumeBlock& b = volume.blocks[static_cast<std::size_t>(id)];
    // Rays that miss a block's visible cells take nothing from it (unless its edges are drawn).
    const std::optional<Box3>* occupied =
        tables.occupied ? &(*tables.occupied)[static_cast<std::size_t>(id)] : nullptr;
    const bool inner = occupied && occupied->has_value() && !options.overlay.draws(b);
    if (inner && !((*occupied)->hi.x > (*occupied)->lo.x)) continue;
    e.inner = inner;
    footprint(camera, inner ? **occupied : b.box, &e.x0, &e.y0, &e.x1, &e.y1);
    if (e.x0 >= e.x1 || e.y0 >= e.y1) continue;
    for (int ty = e.y0 / Tiles::kSize; ty <= (e.y1 - 1) / Tiles::kSize; ++ty) {
      for (int tx = e.x0 / Tiles::kSize; tx <= (e.x1 - 1) / Tiles::kSize; ++tx)
        t.lists[static_cast<std::size_t>(ty * t.across + tx)].push_back(e);
    }
  }
  return t;
}

// A tile's pixels within the image, and the rays of those its blocks' footprints meet (made once
// per tile: a rank of the parallel path with one small block in a tile makes only its few).
struct TileRays {
  int x0, y0, x1, y1;      // the tile's pixels in the image: [x0, x1) × [y0, y1)
  int rx0, ry0, rx1, ry1;  // those with a ray: the footprints' bounding rectangle in the tile
  PixelRay* rays;          // pixel (x, y) at (y − y0)·kSize + (x − x0)
  int hit = 0;             // how many rays meet the domain
  static int at(int x, int y, int x0, int y0) { return (y - y0) * Tiles::kSize + (x - x0); }
  bool made(int x, int y) const { return x >= rx0 && x < rx1 && y >= ry0 && y < ry1; }
};

TileRays tileRays(Tracer& tr, const Tiles& tiles, int tile) {
  constexpr int S = Tiles::kSize;
  TileRays t;
  t.x0 = (tile % tiles.across) * S, t.y0 = (tile / tiles.across) * S;
  t.x1 = std::min(t.x0 + S, tiles.width), t.y1 = std::min(t.y0 + S, tiles.height);
  t.rx0 = t.x1, t.ry0 = t.y1, t.rx1 = t.x0, t.ry1 = t.y0;
  for (const Tiles::Entry& e : tiles.lists[static_cast<std::size_t>(tile)]) {
    t.rx0 = std::min(t.rx0, std::max(e.x0, t.x0)), t.rx1 = std::max(t.rx1, std::min(e.x1, t.x1));
    t.ry0 = std::min(t.ry0, std::max(e.y0, t.y0)), t.ry1 = std::max(t.ry1, std::min(e.y1, t.y1));
  }
  t.rays = tr.tileRays(S * S);
  for (int y = t.ry0; y < t.ry1; ++y) {
    for (int x = t.rx0; x < t.rx1; ++x) {
      PixelRay& r = t.rays[TileRays::at(x, y, t.x0, t.y0)];
      r = tr.prepare(x, y);
      t.hit += r.hit ? 1 : 0;
    }
  }
  return t;
}

// How many pixels of entry e's footprint lie in the tile.
double pixelsIn(const Tiles::Entry& e, const TileRays& t) {
  const int w = std::min(e.x1, t.rx1) - std::max(e.x0, t.rx0);
  const int h = std::min(e.y1, t.ry1) - std::max(e.y0, t.ry0);
  return w > 0 && h > 0 ? static_cast<double>(w) * h : 0;
}

// For each pixel of the tile in entry e's footprint whose ray crosses the block and that `skip`
// does not exclude: the segments it gives the pixel (Tracer::segments), handed to take(p, out, n)
// with p the pixel's index in the tile.
template <typename Skip, typename Take>
[[gnu::always_inline]] inline void castEntry(Tracer& tr, const TileRays& t, const Tiles::Entry& e,
                                             std::uint64_t* samples, std::uint64_t* segments,
                                             Skip&& skip, Take&& take) {
  const VolumeBlock& block = tr.volume().blocks[static_cast<std::size_t>(e.block)];
  const int x0 = std::max(e.x0, t.rx0), x1 = std::min(e.x1, t.rx1);
  const int y0 = std::max(e.y0, t.ry0), y1 = std::min(e.y1, t.ry1);
  RaySegment out[2];
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const int p = TileRays::at(x, y, t.x0, t.y0);
      if (skip(p)) continue;
      // An inner block's visible cells first (the cheaper miss), then the block's chord.
      double live0 = -std::numeric_limits<double>::infinity(),
             live1 = std::numeric_limits<double>::infinity(), t0, t1;
      if ((e.inner && !tr.visible(t.rays[p], e.block, &live0, &live1)) ||
          !Tracer::chord(t.rays[p], block, &t0, &t1))
        continue;
      const int n = tr.segments(t.rays[p], e.block, t0, t1, out, samples, segments, live0, live1);
      if (n > 0) take(p, out, n);
    }
  }
}

// Casts one tile block by block, front to back: each block's segment is composited "over" its
// pixels' running colour, and a pixel whose opacity has reached the early-termination threshold
// takes no further segment: the rule the segment compositor of the parallel path applies too.
void castTile(Tracer& tr, const Tiles& tiles, int tile, const RenderOptions& options, Image* img,
              int imgX0, int imgY0, std::uint64_t* rayCount, std::uint64_t* samples,
              std::uint64_t* segments) {
  constexpr int S = Tiles::kSize;
  if (tiles.lists[static_cast<std::size_t>(tile)].empty()) return;  // the image starts clear
  const TileRays t = tileRays(tr, tiles, tile);
  // Only the pixels of the tile inside the image are ever read: set as their rays are made.
  double acc[S * S][4];
  bool done[S * S];
  for (int y = t.y0; y < t.y1; ++y) {
    for (int x = t.x0; x < t.x1; ++x) {
      const int p = TileRays::at(x, y, t.x0, t.y0);
      acc[p][0] = acc[p][1] = acc[p][2] = acc[p][3] = 0;
      done[p] = !t.made(x, y) || !t.rays[p].hit;
    }
  }
  int live = t.hit;
  *rayCount += static_cast<std::uint64_t>(live);
  const double et = options.earlyTermination;
  for (const Tiles::Entry& e : tiles.lists[static_cast<std::size_t>(tile)]) {
    castEntry(
        tr, t, e, samples, segments, [&](int p) { return done[p]; },
        [&](int p, const RaySegment* out, int n) {
          for (int i = 0; i < n; ++i) {
            over(acc[p], out[i].rgba, acc[p]);
            if (et < 1 && acc[p][3] >= et) {
              done[p] = true;
              --live;
              break;
            }
          }
        });
    if (live == 0) break;  // every pixel opaque: the blocks behind are skipped
  }
  for (int y = t.y0; y < t.y1; ++y) {
    for (int x = t.x0; x < t.x1; ++x) {
      float* d = img->pixel(x - imgX0, y - imgY0);
      const double* a = acc[TileRays::at(x, y, t.x0, t.y0)];
      for (int c = 0; c < 4; ++c) d[c] = static_cast<float>(a[c]);
    }
  }
}

}  // namespace

namespace {

// The segments a thread casts in a batch of tiles, (pixel, segment) in casting order, kept for
// the thread's batches (faults of fresh pages serialize the threads: a buffer per tile made two
// threads no faster than one).
using SegmentBuffer = SegmentRecords;

// One tile of the parallel path: where its segments are, and what each of its blocks cost.
struct alignas(64) TileCast {  // a cache line of its own: each is written by one thread
  const SegmentBuffer* buffer = nullptr;
  std::size_t begin = 0, end = 0;  // its segments: (*buffer)[begin, end)
  std::vector<BlockCost> blocks;   // one per entry of the tile cast, in order
  std::uint64_t samples = 0;
};

// How far above the early-termination threshold a rank's own opacity of a pixel must be before
// it casts no more of that pixel: far above the rounding of any compositing order (below 1e-14
// over a few hundred segments).
constexpr double kOwnOpacityMargin = 1e-9;

// The segments of one tile's blocks, front to back. A pixel whose opacity from this rank's own
// segments so far has reached the early-termination threshold (with kOwnOpacityMargin) takes no
// further segment from this rank: in the owner's depth order this rank's segments in front of
// any later one are among all ranks' (ties keep arrival order, and a rank's own segments arrive
// in casting order), so the opacity composited in front of it is at least as large, and the
// owner, which takes no segment once that reaches the threshold, would drop it. The image is the
// same; with one rank the work is the one-process renderer's.
void castTileSegments(Tracer& tr, const Tiles& tiles, int tile, const RenderOptions& options,
                      SegmentBuffer* segments, TileCast* out) {
  out->buffer = segments;
  out->begin = segments->size();
  out->blocks.clear();
  out->samples = 0;
  const std::vector<Tiles::Entry>& list = tiles.lists[static_cast<std::size_t>(tile)];
  const auto tr0 = std::chrono::steady_clock::now();
  const TileRays t = tileRays(tr, tiles, tile);
  // The rays' time is shared among the tile's blocks by the pixels of theirs in it, so that the
  // blocks' costs add up to the whole cast.
  const double raySeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - tr0).count();
  double pixels = 0;
  for (const Tiles::Entry& e : list) pixels += pixelsIn(e, t);
  const double et = options.earlyTermination;
  const double stop = et < 1 ? et + kOwnOpacityMargin : std::numeric_limits<double>::infinity();
  double alpha[Tiles::kSize * Tiles::kSize];  // this rank's own opacity of each pixel so far
  std::fill_n(alpha, Tiles::kSize * Tiles::kSize, 0.0);
  int live = t.hit;
  std::uint64_t segs = 0;
  for (const Tiles::Entry& e : list) {
    if (live == 0) break;  // every pixel opaque from this rank alone: skip the blocks behind
    const auto tb = std::chrono::steady_clock::now();
    const std::uint64_t samples0 = out->samples;
    const std::size_t produced0 = segments->size();
    castEntry(
        tr, t, e, &out->samples, &segs, [&](int p) { return !t.rays[p].hit || alpha[p] >= stop; },
        [&](int p, const RaySegment* seg, int n) {
          const int pixel = (t.y0 + p / Tiles::kSize) * tiles.width + t.x0 + p % Tiles::kSize;
          for (int i = 0; i < n; ++i) {
            segments->emplace_back(pixel, seg[i]);
            alpha[p] += (1 - alpha[p]) * seg[i].rgba[3];
          }
          if (alpha[p] >= stop) --live;
        });
    out->blocks.push_back(
        {e.block,
         std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count() +
             (pixels > 0 ? raySeconds * pixelsIn(e, t) / pixels : 0),
         out->samples - samples0, segments->size() - produced0});
  }
  out->end = segments->size();
}

}  // namespace

// Tile by tile, as renderVolume casts, so that each pixel's ray is made once per tile rather than
// once per block (this path made it per pixel and block, and tested every pixel of a block's whole
// footprint: 2.9× the one-process time on one thread for the same samples and segments). Each
// block's cost is the sum over its tiles, with its share of their rays (castTileSegments).
void castBlocks(const Volume& volume, const std::vector<int>& blocks, const Camera& camera,
                const TransferFunction& tf, const RenderOptions& options, const SegmentSink& emit,
                const std::function<void()>& poll, RenderStats* stats, RenderCache* cache) {
  camera.validate();
  const auto t0 = std::chrono::steady_clock::now();
  // A rank keeps to its --threads (under mpirun, 1 unless given).
  const auto limit = limitThreads(options.threads);
  const std::shared_ptr<const Tables> shared = tablesFor(volume, tf, options, cache);
  const Tables& tables = *shared;
  // Where each block of this rank sits in `blocks` (-1: not this rank's, or not loaded).
  std::vector<int> slot(volume.blocks.size(), -1);
  std::vector<BlockCost> costs;
  for (int id : blocks) {
    if (!volume.blocks[static_cast<std::size_t>(id)].loaded) continue;
    slot[static_cast<std::size_t>(id)] = static_cast<int>(costs.size());
    costs.push_back({id, 0, 0, 0});
  }
  const Tiles tiles = binBlocks(volume, camera, options, tables,
                                [&](int id) { return slot[static_cast<std::size_t>(id)] >= 0; });
  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Tiles are cast in batches, in parallel on the rank's --threads; each tile keeps its segments
  // and its blocks' costs, which are then handed on in tile order, as one thread would, so the
  // order segments arrive in does not depend on the thread count. The exchange polls between
  // batches.
  std::vector<int> work;
  for (int tile = 0; tile < tiles.count(); ++tile) {
    if (!tiles.lists[static_cast<std::size_t>(tile)].empty()) work.push_back(tile);
  }
  const int threads = static_cast<int>(std::max<std::size_t>(
      1, tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  const std::size_t batch = static_cast<std::size_t>(threads == 1 ? 1 : 16 * threads);
  std::vector<TileCast> cast(batch);
  tbb::enumerable_thread_specific<SegmentBuffer> buffers;
  std::uint64_t samples = 0, produced = 0;
  for (std::size_t first = 0; first < work.size(); first += batch) {
    const std::size_t n = std::min(batch, work.size() - first);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          SegmentBuffer& mine = buffers.local();
          if (mine.capacity() == 0) mine.reserve((std::size_t{2} << 20) / sizeof(mine[0]));
          Tracer tr(volume, camera, tf, options, tables);
          for (std::size_t i = range.begin(); i < range.end(); ++i)
            castTileSegments(tr, tiles, work[first + i], options, &mine, &cast[i]);
        },
        tbb::simple_partitioner());
    for (std::size_t i = 0; i < n; ++i) {
      const TileCast& tc = cast[i];
      if (tc.end > tc.begin) emit(tc.buffer->data() + tc.begin, tc.end - tc.begin);
      produced += tc.end - tc.begin;
      samples += tc.samples;
      for (const BlockCost& e : tc.blocks) {
        BlockCost& c = costs[static_cast<std::size_t>(slot[static_cast<std::size_t>(e.block)])];
        c.seconds += e.seconds, c.samples += e.samples, c.segments += e.segments;
      }
    }
    for (SegmentBuffer& b : buffers) b.clear();
    if (poll) poll();
  }
  if (stats) {
    stats->blocks = std::move(costs);
    stats->samples = samples;
    stats->segments = produced;
    stats->setupSeconds = setup;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

ThreadPoolWarmUp::ThreadPoolWarmUp(int threads) {
  if (threads == 1) return;
  thread_ = std::thread([] { tbb::parallel_for(0, 2, [](int) {}); });
}

ThreadPoolWarmUp::~ThreadPoolWarmUp() {
  if (thread_.joinable()) thread_.join();
}

namespace {

// renderVolume into the frame, or (window) into the bounding rectangle of the tiles that hold
// blocks, at (*x0, *y0).
Image render(const Volume& volume, const Camera& camera, const TransferFunction& tf,
             const RenderOptions& options, RenderStats* stats, RenderCache* cache, bool window,
             int* x0, int* y0) {
  camera.validate();
  if (!(options.stepFactor > 0) || !std::isfinite(options.stepFactor)) {
    throw UsageError("--step-factor must be a positive number");
  }
  // Refuse before working when the step would need too many samples.
  const Vec3 e = volume.domain.extent();
  const double diag = std::sqrt(e.x * e.x + e.y * e.y + e.z * e.z);
  double coarsest = volume.finestCell;
  if (options.sampling == Sampling::kAdaptive) {
    for (const VolumeBlock& b : volume.blocks) {
      if (b.loaded) coarsest = std::min(coarsest, std::min({b.cell.x, b.cell.y, b.cell.z}));
    }
  }
  const double perRay = diag / (coarsest * options.stepFactor) + 2;
  const double estimate = perRay * camera.width * static_cast<double>(camera.height);
  if (estimate > options.maxSamples) {
    char msg[256];
    std::snprintf(
        msg, sizeof msg,
        "--step-factor %g would need up to %.3g samples for this view, more than the limit %.3g "
        "(use a larger step or a smaller image)",
        options.stepFactor, estimate, options.maxSamples);
    throw UsageError(msg);
  }
  const auto limit = limitThreads(options.threads);
  const auto t0 = std::chrono::steady_clock::now();
  const std::shared_ptr<const Tables> shared = tablesFor(volume, tf, options, cache);
  const Tables& tables = *shared;
  const Tiles tiles = binBlocks(volume, camera, options, tables, [](int) { return true; });
  int wx0 = 0, wy0 = 0, wx1 = camera.width, wy1 = camera.height;
  if (window) {
    wx0 = camera.width, wy0 = camera.height, wx1 = 0, wy1 = 0;
    for (int t = 0; t < tiles.count(); ++t) {
      if (tiles.lists[static_cast<std::size_t>(t)].empty()) continue;
      const int tx = (t % tiles.across) * Tiles::kSize, ty = (t / tiles.across) * Tiles::kSize;
      wx0 = std::min(wx0, tx), wy0 = std::min(wy0, ty);
      wx1 = std::max(wx1, std::min(tx + Tiles::kSize, camera.width));
      wy1 = std::max(wy1, std::min(ty + Tiles::kSize, camera.height));
    }
    if (wx1 <= wx0 || wy1 <= wy0) wx0 = wy0 = wx1 = wy1 = 0;  // nothing in view
  }
  *x0 = wx0, *y0 = wy0;
  Image img(wx1 - wx0, wy1 - wy0);
  const auto serialEnd = std::chrono::steady_clock::now();
  std::atomic<std::uint64_t> rays{0}, samples{0}, segments{0};
  std::atomic<std::int64_t> tileNs{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles.count()),
                    [&](const tbb::blocked_range<int>& range) {
                      // The thread's ray buffer, grown (and its pages touched) once per thread,
                      // outside the tiles' time, which the --target-psnr probes scale.
                      Tracer::tileRays(Tiles::kSize * Tiles::kSize);
                      const auto start = std::chrono::steady_clock::now();
                      Tracer tr(volume, camera, tf, options, tables);
                      std::uint64_t r = 0, s = 0, g = 0;
                      for (int t = range.begin(); t < range.end(); ++t)
                        castTile(tr, tiles, t, options, &img, wx0, wy0, &r, &s, &g);
                      rays += r;
                      samples += s;
                      segments += g;
                      tileNs += std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::steady_clock::now() - start)
                                    .count();
                    });
  if (stats) {
    stats->setupSeconds = std::chrono::duration<double>(serialEnd - t0).count();
    stats->tileSeconds = 1e-9 * static_cast<double>(tileNs.load());
    stats->rays = rays.load();
    stats->samples = samples.load();
    stats->segments = segments.load();
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return img;
}

}  // namespace

Image renderVolume(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                   const RenderOptions& options, RenderStats* stats, RenderCache* cache) {
  int x0 = 0, y0 = 0;
  return render(volume, camera, tf, options, stats, cache, false, &x0, &y0);
}

Image renderVolumeWindow(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                         const RenderOptions& options, int* x0, int* y0, RenderStats* stats,
                         RenderCache* cache) {
  return render(volume, camera, tf, options, stats, cache, true, x0, y0);
}

}  // namespace amrcast::render
