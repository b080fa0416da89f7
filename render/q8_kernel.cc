// The 8-bit inner loop; see q8_kernel.h. Both versions take the samples in packets of eight:
// positions, corner fetches, trilinear weights and table indices for the whole packet first
// (the part that vectorizes), then the table lookups and the front-to-back compositing one
// sample at a time (a dependent chain), with early termination checked after every sample.
#include "render/q8_kernel.h"

#include "common/trilinear.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define AMRCAST_HAVE_AVX2_KERNEL 1
// glibc's libmvec: exp in four double lanes, the AVX2 variant (linked through libm).
extern "C" __attribute__((target("avx2"))) __m256d _ZGVdN4v_exp(__m256d x);
#endif

namespace amrcast::render {

namespace {

constexpr int kPacket = 8;
constexpr double kShortRun = 3;  // runs of up to this many samples skip the packets
constexpr int kShortPacket = 2;  // pre-integration: packets of up to this many values, too

// The block-local position of sample k, worked out in double from k and rounded to float, for
// every lane alike (the AVX2 packet does the same in its lanes), so that a sample's value
// depends on k alone, not on where its run or packet starts: the ray caster may skip the
// transparent ends of a run and get the same image. (A run is always cast by one of the paths,
// chosen by its whole length: Q8Ray::runSamples.)
struct Position {
  float u, v, w;
};

[[gnu::always_inline]] inline Position positionOf(const Q8Ray& r, double k) {
  const double t = k * r.step;
  return {static_cast<float>(r.ox + t * r.dx), static_cast<float>(r.oy + t * r.dy),
          static_cast<float>(r.oz + t * r.dz)};
}

// A sample at table position (i, f) standing for length w ≠ step: opacity 1 − exp(−depth·w).
[[gnu::always_inline]] inline void addEnd(const Q8Ray& r, int i, float f, double w,
                                          SegmentAccum* seg) {
  const double d0 = r.depth[i], d1 = r.depth[i + 1];
  const double depth = f == 0 ? d0 : d0 + f * (d1 - d0);
  // 1 − exp(−x) loses relative precision for tiny x, but its absolute error stays ~1e-16.
  const double a = w > 0 && depth > 0 ? 1 - std::exp(-depth * w) : 0;
  if (!(a > 0)) return;
  const StepEntry &p = r.table[i], &n = r.table[i + 1];
  seg->add(a * (p.r + f * (n.r - p.r)), a * (p.g + f * (n.g - p.g)), a * (p.b + f * (n.b - p.b)),
           a);
}

// A sample at table position (i, f) standing for exactly one step: the table's opacity.
[[gnu::always_inline]] inline void addStep(const Q8Ray& r, int i, float f, SegmentAccum* seg) {
  const StepEntry &p = r.table[i], &q = r.table[i + 1];
  const double a = p.a + f * (q.a - p.a);
  seg->add(a * (p.r + f * (q.r - p.r)), a * (p.g + f * (q.g - p.g)), a * (p.b + f * (q.b - p.b)),
           a);
}

// The lanes of a packet that are the run's first or last sample standing for a length other
// than one step (−1: none), and that length.
struct Ends {
  int first = -1, last = -1;
  double wFirst = 0, wLast = 0;
};

Ends endsOf(double k, int n, double k0, double k1, double step, double wFirst, double wLast) {
  Ends e;
  if (k == k0 && wFirst != step) e.first = 0, e.wFirst = wFirst;
  if (k + n == k1 && wLast != step) e.last = n - 1, e.wLast = wLast;
  return e;
}

// Composites lanes [0, n) of a packet (table index and fraction per lane); returns how many
// were taken before early termination.
[[gnu::always_inline]] inline int compositePacket(const Q8Ray& r, const int* ti, const float* tf,
                                                  int n, const Ends& e, SegmentAccum* seg) {
  for (int l = 0; l < n; ++l) {
    if (l == e.first || l == e.last) {
      addEnd(r, ti[l], tf[l], l == e.first ? e.wFirst : e.wLast, seg);
      if (seg->t <= r.stopT) return l + 1;
      continue;
    }
    addStep(r, ti[l], tf[l], seg);
    if (seg->t <= r.stopT) return l + 1;
  }
  return n;
}

// The cell and fractions of block-local position (u, v, w), clamped into the brick.
struct Cell {
  const std::uint8_t* c;
  float u, v, w;
};

[[gnu::always_inline]] inline Cell cellAt(const Q8Ray& r, float u, float v, float w) {
  u = std::min(std::max(u, 0.0f), static_cast<float>(r.nx - 1));
  v = std::min(std::max(v, 0.0f), static_cast<float>(r.ny - 1));
  w = std::min(std::max(w, 0.0f), static_cast<float>(r.nz - 1));
  const int i = std::min(static_cast<int>(u), r.nx - 2),
            j = std::min(static_cast<int>(v), r.ny - 2),
            k = std::min(static_cast<int>(w), r.nz - 2);
  const std::int64_t sy = r.nx, sz = static_cast<std::int64_t>(r.nx) * r.ny;
  return {r.brick + (k * sz + j * sy + i), u - static_cast<float>(i), v - static_cast<float>(j),
          w - static_cast<float>(k)};
}

// The trilinear value (quantized units, 0–255) at a cell.
[[gnu::always_inline]] inline float trilinear(const Q8Ray& r, const Cell& p) {
  const std::int64_t sy = r.nx, sz = static_cast<std::int64_t>(r.nx) * r.ny;
  const std::uint8_t* c = p.c;
  const std::int64_t off[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
  float corners[8];
  for (int k = 0; k < 8; ++k) corners[k] = c[off[k]];
  return amrcast::trilinear(corners, p.u, p.v, p.w);
}

std::int64_t castPortable(const Q8Ray& r, double k0, double k1, double wFirst, double wLast,
                          SegmentAccum* seg) {
  std::int64_t count = 0;
  int ti[kPacket];
  float tf[kPacket];
  for (double k = k0; k < k1; k += kPacket) {
    const int n = static_cast<int>(std::min<double>(kPacket, k1 - k));
    for (int l = 0; l < n; ++l) {
      const Position s = positionOf(r, k + l);
      const float q = trilinear(r, cellAt(r, s.u, s.v, s.w));
      ti[l] = std::min(static_cast<int>(q), 254);
      tf[l] = q - static_cast<float>(ti[l]);
    }
    const int taken =
        compositePacket(r, ti, tf, n, endsOf(k, n, k0, k1, r.step, wFirst, wLast), seg);
    count += taken;
    if (taken < n || seg->t <= r.stopT) break;
  }
  return count;
}

#ifdef AMRCAST_HAVE_AVX2_KERNEL

// Eight lanes of (x, y, z) → cell index and fraction along one axis.
__attribute__((target("avx2,fma"))) inline __m256 cellOf(__m256 x, __m256 hi, __m256i maxCell,
                                                         __m256i* cell) {
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_setzero_ps()), hi);
  *cell = _mm256_min_epi32(_mm256_cvttps_epi32(x), maxCell);
  return _mm256_sub_ps(x, _mm256_cvtepi32_ps(*cell));
}

// Byte n of each lane's word, as a float.
template <int n>
__attribute__((target("avx2,fma"))) inline __m256 byteOf(__m256i g) {
  const __m256i b = n == 0 ? g : _mm256_srli_epi32(g, 8 * n);
  return _mm256_cvtepi32_ps(n == 3 ? b : _mm256_and_si256(b, _mm256_set1_epi32(0xff)));
}

__attribute__((target("avx2,fma"))) inline __m256 lerp(__m256 a, __m256 b, __m256 t) {
  return _mm256_fmadd_ps(_mm256_sub_ps(b, a), t, a);
}

// The same for four lanes.
__attribute__((target("avx2,fma"))) inline __m128 cellOf(__m128 x, __m128 hi, __m128i maxCell,
                                                         __m128i* cell) {
  x = _mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), hi);
  *cell = _mm_min_epi32(_mm_cvttps_epi32(x), maxCell);
  return _mm_sub_ps(x, _mm_cvtepi32_ps(*cell));
}

template <int n>
__attribute__((target("avx2,fma"))) inline __m128 byteOf(__m128i g) {
  const __m128i b = n == 0 ? g : _mm_srli_epi32(g, 8 * n);
  return _mm_cvtepi32_ps(n == 3 ? b : _mm_and_si128(b, _mm_set1_epi32(0xff)));
}

__attribute__((target("avx2,fma"))) inline __m128 lerp(__m128 a, __m128 b, __m128 t) {
  return _mm_fmadd_ps(_mm_sub_ps(b, a), t, a);
}

// compositePacket with the four channels in one register: entries q and q + 1 in one load.
__attribute__((target("avx2,fma"))) inline int compositePacketAvx2(const Q8Ray& r, const int* ti,
                                                                   const float* tf, int n,
                                                                   const Ends& e,
                                                                   SegmentAccum* seg) {
  static_assert(sizeof(StepEntry) == 4 * sizeof(float), "entries are four packed floats");
  static_assert(offsetof(SegmentAccum, a) == 3 * sizeof(double), "r, g, b, a are packed");
  const __m256d one = _mm256_set1_pd(1);
  __m256d acc = _mm256_loadu_pd(&seg->r);
  double t = seg->t;
  int l = 0;
  while (l < n) {
    if (__builtin_expect(l == e.first || l == e.last, 0)) {
      _mm256_storeu_pd(&seg->r, acc);
      seg->t = t;
      addEnd(r, ti[l], tf[l], l == e.first ? e.wFirst : e.wLast, seg);
      acc = _mm256_loadu_pd(&seg->r);
      t = seg->t;
      ++l;
      if (t <= r.stopT) break;
      continue;
    }
    const __m256 pq = _mm256_loadu_ps(&r.table[ti[l]].r);
    const __m128 p = _mm256_castps256_ps128(pq);
    const __m128 c =
        _mm_fmadd_ps(_mm_set1_ps(tf[l]), _mm_sub_ps(_mm256_extractf128_ps(pq, 1), p), p);
    const __m256d cd = _mm256_cvtps_pd(c);  // r g b a
    const __m256d a = _mm256_permute4x64_pd(cd, 0xff);
    acc = _mm256_fmadd_pd(_mm256_set1_pd(t), _mm256_mul_pd(_mm256_blend_pd(cd, one, 8), a), acc);
    t -= t * _mm256_cvtsd_f64(a);
    ++l;
    if (t <= r.stopT) break;
  }
  _mm256_storeu_pd(&seg->r, acc);
  seg->t = t;
  return l;
}

// The first half of the packet for eight lanes: positions, gathered corners, trilinear value,
// table index and fraction.
class Avx2Classifier {
 public:
  __attribute__((target("avx2,fma"))) explicit Avx2Classifier(const Q8Ray& r) : r_(r) {
    const int sy = r.nx, sz = r.nx * r.ny;
    sy_ = _mm256_set1_epi32(sy), sz_ = _mm256_set1_epi32(sz);
    // Each gather reads four bytes; the pair a cell needs from the last row sits in the upper
    // half of a word read two bytes early, so that no read passes the brick's last vertex.
    row00_ = reinterpret_cast<const int*>(r.brick);
    row01_ = reinterpret_cast<const int*>(r.brick + sy);
    row10_ = reinterpret_cast<const int*>(r.brick + sz);
    row11_ = reinterpret_cast<const int*>(r.brick + sz + sy - 2);
  }

  __attribute__((target("avx2,fma"))) void operator()(double k, int* ti, float* tf) const {
    const __m256 q = values(k);
    const __m256i qi = _mm256_min_epi32(_mm256_cvttps_epi32(q), _mm256_set1_epi32(254));
    _mm256_store_si256(reinterpret_cast<__m256i*>(ti), qi);
    _mm256_store_ps(tf, _mm256_sub_ps(q, _mm256_cvtepi32_ps(qi)));
  }

  // The trilinear values (quantized units) at t = (k + lane)·step, positions as positionOf.
  __attribute__((target("avx2,fma"))) __m256 values(double k) const {
    const __m256d step = _mm256_set1_pd(r_.step), kk = _mm256_set1_pd(k);
    const __m256d t0 = _mm256_mul_pd(_mm256_add_pd(kk, _mm256_setr_pd(0, 1, 2, 3)), step);
    const __m256d t1 = _mm256_mul_pd(_mm256_add_pd(kk, _mm256_setr_pd(4, 5, 6, 7)), step);
    return valuesAt(axis(t0, t1, r_.ox, r_.dx), axis(t0, t1, r_.oy, r_.dy),
                    axis(t0, t1, r_.oz, r_.dz));
  }

  // o + t·d for the eight ray parameters t0 (lanes 0–3) and t1 (4–7), rounded to float.
  __attribute__((target("avx2,fma"))) static __m256 axis(__m256d t0, __m256d t1, double o,
                                                         double d) {
    const __m256d ov = _mm256_set1_pd(o), dv = _mm256_set1_pd(d);
    return _mm256_set_m128(_mm256_cvtpd_ps(_mm256_fmadd_pd(t1, dv, ov)),
                           _mm256_cvtpd_ps(_mm256_fmadd_pd(t0, dv, ov)));
  }

  // The values at the ray parameters t0 (lanes 0–3) and t1 (4–7), positions as in values().
  __attribute__((target("avx2,fma"))) __m256 valuesAt(__m256d t0, __m256d t1) const {
    return valuesAt(axis(t0, t1, r_.ox, r_.dx), axis(t0, t1, r_.oy, r_.dy),
                    axis(t0, t1, r_.oz, r_.dz));
  }

  // The values at the four ray parameters t, as valuesAt gives them for lanes 0–3.
  __attribute__((target("avx2,fma"))) __m128 valuesAt4(__m256d t) const {
    const __m128 pu = axis4(t, r_.ox, r_.dx), pv = axis4(t, r_.oy, r_.dy),
                 pw = axis4(t, r_.oz, r_.dz);
    __m128i i, j, kk;
    const __m128 fu =
        cellOf(pu, _mm_set1_ps(static_cast<float>(r_.nx - 1)), _mm_set1_epi32(r_.nx - 2), &i);
    const __m128 fv =
        cellOf(pv, _mm_set1_ps(static_cast<float>(r_.ny - 1)), _mm_set1_epi32(r_.ny - 2), &j);
    const __m128 fw =
        cellOf(pw, _mm_set1_ps(static_cast<float>(r_.nz - 1)), _mm_set1_epi32(r_.nz - 2), &kk);
    const __m128i at = _mm_add_epi32(_mm_add_epi32(_mm_mullo_epi32(kk, _mm256_castsi256_si128(sz_)),
                                                   _mm_mullo_epi32(j, _mm256_castsi256_si128(sy_))),
                                     i);
    const __m128i g00 = _mm_i32gather_epi32(row00_, at, 1);
    const __m128i g01 = _mm_i32gather_epi32(row01_, at, 1);
    const __m128i g10 = _mm_i32gather_epi32(row10_, at, 1);
    const __m128i g11 = _mm_i32gather_epi32(row11_, at, 1);
    const __m128 x0 = lerp(byteOf<0>(g00), byteOf<1>(g00), fu);
    const __m128 x1 = lerp(byteOf<0>(g01), byteOf<1>(g01), fu);
    const __m128 x2 = lerp(byteOf<0>(g10), byteOf<1>(g10), fu);
    const __m128 x3 = lerp(byteOf<2>(g11), byteOf<3>(g11), fu);
    return lerp(lerp(x0, x1, fv), lerp(x2, x3, fv), fw);
  }

  // o + t·d for four ray parameters, rounded to float.
  __attribute__((target("avx2,fma"))) static __m128 axis4(__m256d t, double o, double d) {
    return _mm256_cvtpd_ps(_mm256_fmadd_pd(t, _mm256_set1_pd(d), _mm256_set1_pd(o)));
  }

  // The values at block-local positions (cell units).
  __attribute__((target("avx2,fma"))) __m256 valuesAt(__m256 pu, __m256 pv, __m256 pw) const {
    __m256i i, j, kk;
    const __m256 fu =
        cellOf(pu, _mm256_set1_ps(static_cast<float>(r_.nx - 1)), _mm256_set1_epi32(r_.nx - 2), &i);
    const __m256 fv =
        cellOf(pv, _mm256_set1_ps(static_cast<float>(r_.ny - 1)), _mm256_set1_epi32(r_.ny - 2), &j);
    const __m256 fw = cellOf(pw, _mm256_set1_ps(static_cast<float>(r_.nz - 1)),
                             _mm256_set1_epi32(r_.nz - 2), &kk);
    const __m256i at = _mm256_add_epi32(
        _mm256_add_epi32(_mm256_mullo_epi32(kk, sz_), _mm256_mullo_epi32(j, sy_)), i);
    const __m256i g00 = _mm256_i32gather_epi32(row00_, at, 1);
    const __m256i g01 = _mm256_i32gather_epi32(row01_, at, 1);
    const __m256i g10 = _mm256_i32gather_epi32(row10_, at, 1);
    const __m256i g11 = _mm256_i32gather_epi32(row11_, at, 1);
    const __m256 x0 = lerp(byteOf<0>(g00), byteOf<1>(g00), fu);
    const __m256 x1 = lerp(byteOf<0>(g01), byteOf<1>(g01), fu);
    const __m256 x2 = lerp(byteOf<0>(g10), byteOf<1>(g10), fu);
    const __m256 x3 = lerp(byteOf<2>(g11), byteOf<3>(g11), fu);
    return lerp(lerp(x0, x1, fv), lerp(x2, x3, fv), fw);
  }

 private:
  const Q8Ray& r_;
  __m256i sy_, sz_;
  const int *row00_, *row01_, *row10_, *row11_;
};

// Software-pipelined: packet p + 1 is classified before packet p is composited, so that the
// compositing chain does not wait on the gathers' latency.
__attribute__((target("avx2,fma"))) std::int64_t castAvx2(const Q8Ray& r, double k0, double k1,
                                                          double wFirst, double wLast,
                                                          SegmentAccum* seg) {
  if (!(k0 < k1)) return 0;
  const Avx2Classifier classify(r);
  alignas(32) int ti[2][kPacket];
  alignas(32) float tf[2][kPacket];
  classify(k0, ti[0], tf[0]);
  std::int64_t count = 0;
  int cur = 0;
  for (double k = k0; k < k1; k += kPacket, cur ^= 1) {
    if (k + kPacket < k1) classify(k + kPacket, ti[cur ^ 1], tf[cur ^ 1]);
    const int n = static_cast<int>(std::min<double>(kPacket, k1 - k));
    const int taken = compositePacketAvx2(r, ti[cur], tf[cur], n,
                                          endsOf(k, n, k0, k1, r.step, wFirst, wLast), seg);
    count += taken;
    if (taken < n || seg->t <= r.stopT) break;
  }
  return count;
}

#endif

// The value (quantized units) at t.
[[gnu::always_inline]] inline float valueAt(const Q8Ray& r, double t) {
  return trilinear(
      r, cellAt(r, static_cast<float>(r.ox + t * r.dx), static_cast<float>(r.oy + t * r.dy),
                static_cast<float>(r.oz + t * r.dz)));
}

// castQ8Preintegrated, with `fill(i, t, pos)` filling t[0 … 8) with the ray parameters of the
// chord's values i … i + 7 (its entry, its t_k and its exit, in packets of eight; the last packet,
// of n < 8, padded with the exit, so that the AVX2 version may take all eight) and pos[0 … n)
// with where those values lie on the table; `add(pos, length, m, seg)` composites the m intervals
// pos[l] → pos[l + 1], length[l] reference lengths long, stopping after one that leaves
// seg->t ≤ ray.stopT, and returns how many it took. Software-pipelined like castAvx2: the values
// of packet p + 1 are found before packet p is composited.
template <typename Fill, typename Add>
[[gnu::always_inline]] inline std::int64_t preintegrate(const Q8Ray& r, double t0, double k0,
                                                        double k1, double invRef, SegmentAccum* seg,
                                                        Fill&& fill, Add&& add) {
  alignas(32) double t[2][kPacket];
  double length[kPacket];
  Preintegration::Pos pos[2][kPacket + 1];  // pos[c][0]: the value before the packet
  const double total = k1 - k0 + 2;         // entry, t_k, exit
  fill(0.0, t[0], pos[0] + 1);
  double prevT = t0;
  std::int64_t count = 0;
  int cur = 0;
  for (double i = 0; i < total; i += kPacket, cur ^= 1) {
    if (i + kPacket < total) fill(i + kPacket, t[cur ^ 1], pos[cur ^ 1] + 1);
    const int n = static_cast<int>(std::min<double>(kPacket, total - i));
    const double* tc = t[cur];
    for (int l = 0; l < n; ++l) length[l] = (tc[l] - (l == 0 ? prevT : tc[l - 1])) * invRef;
    const int first = i == 0 ? 1 : 0;  // the entry ends no interval
    const int taken = add(pos[cur] + first, length + first, n - first, seg);
    count += first + taken;
    if (taken < n - first || seg->t <= r.stopT) return count;
    pos[cur ^ 1][0] = pos[cur][n];
    prevT = tc[n - 1];
  }
  return count;
}

#ifdef AMRCAST_HAVE_AVX2_KERNEL
// preintegrate's `fill` with AVX2: the ray parameters, values and table positions of a packet of
// eight, as the portable version finds them (a packet of up to kShortPacket values one at a time,
// of up to four in one four-lane gather per corner pair).
class PreintegrationPackets {
 public:
  __attribute__((target("avx2,fma")))
  PreintegrationPackets(const Q8Ray& r, const Preintegration& table, double t0, double t1,
                        double k0, double k1)
      : r_(r), table_(table), classify_(r), total_(k1 - k0 + 2) {
    first_ = _mm256_set1_pd(t0), last_ = _mm256_set1_pd(t1);
    step_ = _mm256_set1_pd(r.step), base_ = _mm256_set1_pd(k0 - 1);
    x0_ = _mm256_set1_pd(table.x0()), scale_ = _mm256_set1_pd(table.scale());
    top_ = _mm256_set1_pd(table.cells()), topCell_ = _mm_set1_epi32(table.cells() - 1);
  }

  __attribute__((target("avx2,fma"))) void fill(double i, double* t,
                                                Preintegration::Pos* pos) const {
    const __m256d m = _mm256_set1_pd(i);
    const __m256d ta = tOf(_mm256_add_pd(m, _mm256_setr_pd(0, 1, 2, 3)));
    const __m256d tb = tOf(_mm256_add_pd(m, _mm256_setr_pd(4, 5, 6, 7)));
    _mm256_store_pd(t, ta);
    _mm256_store_pd(t + 4, tb);
    const int n = static_cast<int>(std::min<double>(kPacket, total_ - i));
    if (n <= kShortPacket) {
      for (int l = 0; l < n; ++l) pos[l] = table_.locate(valueAt(r_, t[l]));
      return;
    }
    if (n <= 4) {
      locate(classify_.valuesAt4(ta), pos);
      return;
    }
    const __m256 q = classify_.valuesAt(ta, tb);
    locate(_mm256_castps256_ps128(q), pos);
    if (n > 4) locate(_mm256_extractf128_ps(q, 1), pos + 4);
  }

 private:
  // Value m's ray parameter: t0, then (k0 + m − 1)·step, then t1 (from m + 1 ≥ total on).
  __attribute__((target("avx2,fma"))) __m256d tOf(__m256d m) const {
    const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1);
    const __m256d t = _mm256_mul_pd(_mm256_add_pd(base_, m), step_);
    const __m256d atFirst = _mm256_cmp_pd(m, zero, _CMP_EQ_OQ);
    const __m256d atLast = _mm256_cmp_pd(_mm256_add_pd(m, one), _mm256_set1_pd(total_), _CMP_GE_OQ);
    return _mm256_blendv_pd(_mm256_blendv_pd(t, first_, atFirst), last_, atLast);
  }

  // Four values' table positions, as Preintegration::locate finds them.
  __attribute__((target("avx2,fma"))) void locate(__m128 q, Preintegration::Pos* pos) const {
    const __m256d zero = _mm256_setzero_pd();
    __m256d u = _mm256_mul_pd(_mm256_sub_pd(_mm256_cvtps_pd(q), x0_), scale_);
    u = _mm256_min_pd(_mm256_max_pd(u, zero), top_);  // max(NaN, 0) is 0
    const __m128i c = _mm_min_epi32(_mm256_cvttpd_epi32(u), topCell_);
    alignas(16) int ci[4];
    alignas(32) double f[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(ci), c);
    _mm256_store_pd(f, _mm256_sub_pd(u, _mm256_cvtepi32_pd(c)));
    for (int l = 0; l < 4; ++l) pos[l] = {ci[l], f[l]};
  }

  const Q8Ray& r_;
  const Preintegration& table_;
  const Avx2Classifier classify_;
  double total_;
  __m256d first_, last_, step_, base_, x0_, scale_, top_;
  __m128i topCell_;
};

__attribute__((target("avx2,fma"))) std::int64_t preintegrateAvx2(const Q8Ray& r,
                                                                  const Preintegration& table,
                                                                  double t0, double t1, double k0,
                                                                  double k1, double invRef,
                                                                  SegmentAccum* seg) {
  const PreintegrationPackets packets(r, table, t0, t1, k0, k1);
  return preintegrate(
      r, t0, k0, k1, invRef, seg,
      [&](double i, double* t, Preintegration::Pos* pos) { packets.fill(i, t, pos); },
      [&](const Preintegration::Pos* pos, const double* length, int m, SegmentAccum* s) {
        return table.addIntervalsAvx2(pos, length, m, r.stopT, s);
      });
}
#endif

// The gathers index with 32-bit offsets.
bool fitsInt32(const Q8Ray& r) {
  return static_cast<double>(r.nx) * r.ny * r.nz < std::numeric_limits<std::int32_t>::max() / 2;
}

}  // namespace

#ifdef AMRCAST_HAVE_AVX2_KERNEL
// addInterval for up to eight intervals at once, in passes. First, per position, the four
// integrals (τ and the three c·τ, which Node holds as four packed doubles, in one register) from
// its cell's lower node up to it: each position ends one interval and starts the next. Then per
// interval its integrals from those and the nodes' running integrals, as addInterval finds them.
// Then the depths, the exponentials (glibc's libmvec, four lanes) and the colour weights for
// all of them, with no branch on their values: an interval that addInterval would leave out
// gets α = 0, which composites to the same bits as leaving it out (t·0 adds +0; t − t·0 = t).
// Last, the compositing, one interval after the other. An interval that reaches an opaque
// table cell takes addOpaque, as in addInterval.
__attribute__((target("avx2,fma"))) int Preintegration::addIntervalsAvx2(const Pos* pos,
                                                                         const double* length,
                                                                         int n, double stopT,
                                                                         SegmentAccum* seg) const {
  constexpr int kMax = 8;
  alignas(32) double s[kMax][4];  // the integrals over each interval
  alignas(32) double s0[kMax] = {}, width[kMax], len[kMax] = {};
  int opaque[kMax];  // −1, or 1 (rising) / 0 (falling) for an interval that reaches an opaque cell
  double opaqueDx[kMax];
  for (int l = 0; l < kMax; ++l) width[l] = 1;
  __m256d part[kMax + 1];  // from pos[l]'s cell's lower node up to pos[l]
  for (int l = 0; l <= n; ++l) {
    const Node &p0 = nodes_[pos[l].cell], &p1 = nodes_[pos[l].cell + 1];
    const __m256d v0 = _mm256_loadu_pd(p0.val), v1 = _mm256_loadu_pd(p1.val);
    const __m256d f = _mm256_set1_pd(pos[l].f);
    part[l] = _mm256_mul_pd(
        f, _mm256_fmadd_pd(_mm256_mul_pd(_mm256_set1_pd(0.5), f), _mm256_sub_pd(v1, v0), v0));
  }
  for (int l = 0; l < n; ++l) {
    const Pos a = pos[l], b = pos[l + 1];
    const bool up = a.cell < b.cell || (a.cell == b.cell && a.f <= b.f);
    const int loCell = up ? a.cell : b.cell, hiCell = up ? b.cell : a.cell;
    const double loF = up ? a.f : b.f, hiF = up ? b.f : a.f;
    const double dx = (hiCell - loCell) + (hiF - loF);
    opaque[l] = -1;
    if (anyOpaque_ && length[l] > 0 &&
        (up ? opaqueAbove_[loCell] <= hiCell : opaqueBelow_[hiCell] >= loCell)) {
      opaque[l] = up ? 1 : 0, opaqueDx[l] = dx;
      continue;
    }
    __m256d v;
    if (dx < 1e-3) {
      // Nearly equal ends: the integrands at the midpoint (see addInterval).
      const double m = 0.5 * (loCell + loF + hiCell + hiF);
      const int c = std::min(static_cast<int>(m), cells_ - 1);
      const __m256d p = _mm256_loadu_pd(nodes_[c].val), q = _mm256_loadu_pd(nodes_[c + 1].val);
      v = _mm256_fmadd_pd(_mm256_set1_pd(m - c), _mm256_sub_pd(q, p), p);
    } else {
      const __m256d cells =
          _mm256_sub_pd(_mm256_loadu_pd(nodes_[hiCell].cum), _mm256_loadu_pd(nodes_[loCell].cum));
      const __m256d parts =
          up ? _mm256_sub_pd(part[l + 1], part[l]) : _mm256_sub_pd(part[l], part[l + 1]);
      v = _mm256_add_pd(cells, parts);
      width[l] = dx;
    }
    _mm256_store_pd(s[l], v);
    s0[l] = _mm256_cvtsd_f64(v), len[l] = length[l];  // not read back from s: no store stall
  }
  alignas(32) double alpha[kMax], weight[kMax];
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1);
  for (int h = 0; h < n; h += 4) {
    // One division for both quotients, before the exponential: r = 1 / (∫τ · width) gives
    // 1 / width = ∫τ · r, so depth = L · ∫τ · (∫τ · r), and 1 / ∫τ = width · r.
    const __m256d x = _mm256_load_pd(s0 + h), L = _mm256_load_pd(len + h);
    if (_mm256_movemask_pd(_mm256_cmp_pd(x, zero, _CMP_GT_OQ)) == 0) {
      // Four transparent intervals (common under a sharp transfer function): α = 0.
      _mm256_store_pd(alpha + h, zero);
      _mm256_store_pd(weight + h, zero);
      continue;
    }
    const __m256d w = _mm256_load_pd(width + h);
    const __m256d r = _mm256_div_pd(one, _mm256_mul_pd(x, w));
    const __m256d depth = _mm256_mul_pd(_mm256_mul_pd(L, x), _mm256_mul_pd(x, r));
    // addInterval's tests: ∫τ > 0 and depth > 0 (false for NaN; so for a length ≤ 0 too). A
    // lane that fails them gets depth 0, so α = 1 − exp(0) = 0, and weight 0 (its r may be
    // infinite).
    const __m256d live =
        _mm256_and_pd(_mm256_cmp_pd(x, zero, _CMP_GT_OQ), _mm256_cmp_pd(depth, zero, _CMP_GT_OQ));
    const __m256d a =
        _mm256_sub_pd(one, _ZGVdN4v_exp(_mm256_sub_pd(zero, _mm256_and_pd(live, depth))));
    _mm256_store_pd(alpha + h, a);
    _mm256_store_pd(weight + h, _mm256_and_pd(live, _mm256_mul_pd(a, _mm256_mul_pd(w, r))));
  }
  __m256d acc = _mm256_loadu_pd(&seg->r);
  double t = seg->t;
  for (int l = 0; l < n; ++l) {
    if (__builtin_expect(opaque[l] >= 0, 0)) {
      _mm256_storeu_pd(&seg->r, acc);
      seg->t = t;
      addOpaque(pos[l], pos[l + 1], opaque[l] == 1, opaqueDx[l], length[l], seg, 1);
      acc = _mm256_loadu_pd(&seg->r);
      t = seg->t;
    } else {
      // s · α/∫τ is (α, R, G, B): rotated to (R, G, B, ·) and α put back exactly.
      const __m256d v = _mm256_mul_pd(_mm256_load_pd(s[l]), _mm256_set1_pd(weight[l]));
      const __m256d c =
          _mm256_blend_pd(_mm256_permute4x64_pd(v, 0x39), _mm256_set1_pd(alpha[l]), 8);
      acc = _mm256_fmadd_pd(_mm256_set1_pd(t), c, acc);
      t -= t * alpha[l];
    }
    if (t <= stopT) {
      n = l + 1;
      break;
    }
  }
  _mm256_storeu_pd(&seg->r, acc);
  seg->t = t;
  return n;
}
#endif

void sampleQ8(const Q8Ray& r, double t, double w, SegmentAccum* seg) {
  const float q = trilinear(
      r, cellAt(r, static_cast<float>(r.ox + t * r.dx), static_cast<float>(r.oy + t * r.dy),
                static_cast<float>(r.oz + t * r.dz)));
  const int i = std::min(static_cast<int>(q), 254);
  addEnd(r, i, q - static_cast<float>(i), w, seg);
}

bool q8KernelSimd() {
#ifdef AMRCAST_HAVE_AVX2_KERNEL
  static const bool have = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return have;
#else
  return false;
#endif
}

namespace {

// A run of a few samples, one at a time: a packet of eight would cost as much as eight.
std::int64_t castShort(const Q8Ray& r, double k0, double k1, double wFirst, double wLast,
                       SegmentAccum* seg) {
  std::int64_t count = 0;
  for (double k = k0; k < k1; k += 1) {
    const Position s = positionOf(r, k);
    const float q = trilinear(r, cellAt(r, s.u, s.v, s.w));
    const int i = std::min(static_cast<int>(q), 254);
    const float f = q - static_cast<float>(i);
    const double w = k == k0 ? wFirst : k + 1 == k1 ? wLast : r.step;
    ++count;
    if (w != r.step) {
      addEnd(r, i, f, w, seg);
    } else {
      addStep(r, i, f, seg);
    }
    if (seg->t <= r.stopT) break;
  }
  return count;
}

}  // namespace

std::int64_t castQ8Preintegrated(const Q8Ray& r, const Preintegration& table, double t0, double t1,
                                 double k0, double k1, double invRef, SegmentAccum* seg,
                                 bool simd) {
#ifdef AMRCAST_HAVE_AVX2_KERNEL
  if (simd && q8KernelSimd() && fitsInt32(r))
    return preintegrateAvx2(r, table, t0, t1, k0, k1, invRef, seg);
#else
  (void)simd;
#endif
  const double total = k1 - k0 + 2;
  return preintegrate(
      r, t0, k0, k1, invRef, seg,
      [&](double i, double* t, Preintegration::Pos* pos) {
        for (int l = 0; l < kPacket; ++l) {
          const double m = i + l;
          t[l] = m == 0 ? t0 : m + 1 >= total ? t1 : (k0 + m - 1) * r.step;
        }
        const int n = static_cast<int>(std::min<double>(kPacket, total - i));
        for (int l = 0; l < n; ++l) pos[l] = table.locate(valueAt(r, t[l]));
      },
      [&](const Preintegration::Pos* pos, const double* length, int m, SegmentAccum* s) {
        for (int l = 0; l < m; ++l) {
          table.addInterval(pos[l], pos[l + 1], length[l], s);
          if (s->t <= r.stopT) return l + 1;
        }
        return m;
      });
}

std::int64_t castQ8(const Q8Ray& ray, double k0, double k1, double wFirst, double wLast,
                    SegmentAccum* seg, bool simd) {
  if (std::max(ray.runSamples, k1 - k0) <= kShortRun)
    return castShort(ray, k0, k1, wFirst, wLast, seg);
#ifdef AMRCAST_HAVE_AVX2_KERNEL
  if (simd && q8KernelSimd() && fitsInt32(ray)) return castAvx2(ray, k0, k1, wFirst, wLast, seg);
#else
  (void)simd;
#endif
  return castPortable(ray, k0, k1, wFirst, wLast, seg);
}

}  // namespace amrcast::render
