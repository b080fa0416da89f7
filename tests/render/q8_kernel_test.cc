// The 8-bit inner loop against a plain double-precision loop, its AVX2 and portable versions
// against each other, early termination, and bricks whose neighbours are unmapped pages.
#include "render/q8_kernel.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "render/raycaster.h"

namespace amrcast::render {
namespace {

struct Tables {
  std::vector<StepEntry> entries;
  std::vector<double> depth;
};

Tables randomTables(std::mt19937& rng, double maxAlpha) {
  std::uniform_real_distribution<float> u(0, 1);
  Tables t;
  for (int i = 0; i < 256; ++i) {
    const float a = static_cast<float>(maxAlpha) * u(rng);
    t.entries.push_back({u(rng), u(rng), u(rng), a});
    t.depth.push_back(-std::log1p(-static_cast<double>(a)));
  }
  return t;
}

// The trilinear value (quantized units) at t, in double precision.
double valueAt(const Q8Ray& r, double t) {
  const double p[3] = {r.ox + t * r.dx, r.oy + t * r.dy, r.oz + t * r.dz};
  const int dims[3] = {r.nx, r.ny, r.nz};
  int c[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const double x = std::min(std::max(p[a], 0.0), dims[a] - 1.0);
    c[a] = std::min(static_cast<int>(x), dims[a] - 2);
    f[a] = x - c[a];
  }
  auto at = [&](int di, int dj, int dk) {
    return static_cast<double>(
        r.brick[(static_cast<std::size_t>(c[2] + dk) * r.ny + c[1] + dj) * r.nx + c[0] + di]);
  };
  double v = 0;
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di)
        v += at(di, dj, dk) * (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) *
             (dk ? f[2] : 1 - f[2]);
  return v;
}

// The samples castQ8 takes, one at a time in double precision; returns the count.
std::int64_t reference(const Q8Ray& r, double k0, double k1, SegmentAccum* seg, double wFirst = 0,
                       double wLast = 0) {
  if (wFirst == 0) wFirst = r.step;
  if (wLast == 0) wLast = r.step;
  std::int64_t n = 0;
  for (double k = k0; k < k1; k += 1) {
    const double v = valueAt(r, k * r.step);
    const int i = std::min(static_cast<int>(v), 254);
    const double w = v - i;
    const StepEntry &e0 = r.table[i], &e1 = r.table[i + 1];
    // The run's ends stand for their own lengths: opacity from the optical depth.
    const double len = k == k0 ? wFirst : k + 1 >= k1 ? wLast : r.step;
    const double a = len == r.step
                         ? e0.a + w * (e1.a - e0.a)
                         : -std::expm1(-(r.depth[i] + w * (r.depth[i + 1] - r.depth[i])) * len);
    seg->add(a * (e0.r + w * (e1.r - e0.r)), a * (e0.g + w * (e1.g - e0.g)),
             a * (e0.b + w * (e1.b - e0.b)), a);
    ++n;
    if (seg->t <= r.stopT) break;
  }
  return n;
}

void expectNear(const SegmentAccum& a, const SegmentAccum& b, double tol, const char* what) {
  EXPECT_NEAR(a.r, b.r, tol) << what;
  EXPECT_NEAR(a.g, b.g, tol) << what;
  EXPECT_NEAR(a.b, b.b, tol) << what;
  EXPECT_NEAR(a.a, b.a, tol) << what;
  EXPECT_NEAR(a.t, b.t, tol) << what;
}

// A ray from a random point inside the brick in a random direction, in cell units.
Q8Ray randomRay(std::mt19937& rng, const std::uint8_t* brick, int n, const Tables& t) {
  std::uniform_real_distribution<double> u(0, 1);
  Q8Ray r;
  r.brick = brick;
  r.nx = r.ny = r.nz = n;
  r.ox = u(rng) * (n - 1), r.oy = u(rng) * (n - 1), r.oz = u(rng) * (n - 1);
  double d[3] = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  r.dx = d[0] / len, r.dy = d[1] / len, r.dz = d[2] / len;
  r.step = 0.05 + 0.5 * u(rng);
  r.table = t.entries.data();
  r.depth = t.depth.data();
  return r;
}

// The comparisons below pit the AVX2 kernel against the portable one; that means something only
// where the AVX2 kernel runs, which must be wherever the CPU has AVX2 and FMA.
TEST(Q8Kernel, SimdPathRunsWhereTheCpuHasIt) {
  const bool cpu = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  EXPECT_EQ(q8KernelSimd(), cpu);
  if (!cpu) GTEST_SKIP() << "no AVX2/FMA on this CPU: the SIMD comparisons test the portable path";
}

TEST(Q8Kernel, MatchesAPlainDoubleLoopInBothVersions) {
  std::mt19937 rng(7);
  for (int n : {2, 3, 9, 17}) {
    std::vector<std::uint8_t> brick(static_cast<std::size_t>(n) * n * n);
    for (auto& x : brick) x = static_cast<std::uint8_t>(rng());
    const Tables t = randomTables(rng, 0.05);
    for (int trial = 0; trial < 200; ++trial) {
      Q8Ray r = randomRay(rng, brick.data(), n, t);
      // Runs of every length around the packet size, starting anywhere (the ray leaves the
      // brick: positions are clamped to it).
      const double k0 = std::floor(std::uniform_real_distribution<double>(-20, 20)(rng));
      const double k1 = k0 + trial % 37;
      // Every third run has ends of their own length (a chord's first and last samples).
      const bool ends = trial % 3 == 0;
      const double wFirst = ends ? r.step * (0.5 + (trial % 7) / 7.0) : r.step;
      const double wLast = k1 - k0 == 1 ? wFirst : ends ? r.step * 0.3 : r.step;
      SegmentAccum ref, simd, portable;
      const std::int64_t nRef = reference(r, k0, k1, &ref, wFirst, wLast);
      EXPECT_EQ(castQ8(r, k0, k1, wFirst, wLast, &simd, true), nRef);
      EXPECT_EQ(castQ8(r, k0, k1, wFirst, wLast, &portable, false), nRef);
      expectNear(simd, ref, 2e-5, "simd vs double");
      expectNear(portable, ref, 2e-5, "portable vs double");
      // They differ by float rounding of positions (fused multiply-adds in one), which the
      // random tables amplify: ~1e-6 here, ~1e-8 with smooth ones.
      expectNear(simd, portable, 1e-5, "simd vs portable");
    }
  }
}

// A brick too large for the AVX2 kernel's 32-bit gather offsets (over 2^30 vertices) takes the
// portable path even when SIMD is asked for, with the same samples. The brick is mapped lazily,
// so only the pages the ray reads are ever allocated.
// Pre-integrated chords in both versions against one interval at a time in double precision:
// the values at t0, at each t_k and at t1, each interval through addInterval. The chords hold
// from 2 to 28 values, around one and two packets of eight, so that a packet's last value
// starts the next packet's first interval. The saturated bricks (every vertex 0 or 255) put
// values on the table's first and last node, where a position past the last cell would read
// past the table (which the sanitizer build would report).
TEST(Q8Kernel, PreintegratedChordsMatchOneIntervalAtATime) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::array<Rgba, 256> colors;
  for (Rgba& c : colors) {
    c = {static_cast<float>(u(rng)), static_cast<float>(u(rng)), static_cast<float>(u(rng)),
         static_cast<float>(0.08 * u(rng))};
  }
  const Preintegration table = Preintegration::forQ8(colors);
  int multiPacket = 0;
  // (brick size, every vertex's value; −1: random)
  for (auto [n, fill] : {std::pair{9, -1}, std::pair{17, -1}, std::pair{9, 0}, std::pair{9, 255}}) {
    std::vector<std::uint8_t> brick(static_cast<std::size_t>(n) * n * n);
    for (auto& x : brick) x = static_cast<std::uint8_t>(fill < 0 ? rng() : fill);
    const Tables t = randomTables(rng, 0.05);
    for (int trial = 0; trial < 300; ++trial) {
      Q8Ray r = randomRay(rng, brick.data(), n, t);
      r.stopT = trial % 4 == 0 ? 0.5 : -1;
      const double k0 = std::floor(std::uniform_real_distribution<double>(-5, 5)(rng));
      const double k1 = k0 + trial % 27;
      // t0 in ((k0 − 1)·step, k0·step), t1 after the last t_k and at most k1·step.
      const double t0 = (k0 - 0.01 - 0.98 * u(rng)) * r.step;
      const double t1 = k1 > k0 ? (k1 - 0.99 + 0.99 * u(rng)) * r.step
                                : t0 + (k0 * r.step - t0) * (0.01 + 0.99 * u(rng));
      const double invRef = 1 / (0.2 + u(rng));
      std::vector<double> ts{t0};
      for (double k = k0; k < k1; k += 1) ts.push_back(k * r.step);
      ts.push_back(t1);
      multiPacket += ts.size() > 8 ? 1 : 0;
      SegmentAccum ref;
      std::int64_t nRef = 1;
      Preintegration::Pos prev = table.locate(valueAt(r, t0));
      for (std::size_t i = 1; i < ts.size(); ++i) {
        const Preintegration::Pos p = table.locate(valueAt(r, ts[i]));
        table.addInterval(prev, p, (ts[i] - ts[i - 1]) * invRef, &ref);
        ++nRef;
        if (ref.t <= r.stopT) break;
        prev = p;
      }
      for (bool simd : {true, false}) {
        SegmentAccum seg;
        EXPECT_EQ(castQ8Preintegrated(r, table, t0, t1, k0, k1, invRef, &seg, simd), nRef)
            << trial << (simd ? " simd" : " portable");
        expectNear(seg, ref, 1e-4, simd ? "simd" : "portable");
      }
    }
  }
  EXPECT_GT(multiPacket, 100);
}

TEST(Q8Kernel, BricksTooLargeFor32BitOffsetsUseThePortablePath) {
  const std::size_t nx = 1024, ny = 1024, nz = 1025, bytes = nx * ny * nz;
  void* mem = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  ASSERT_NE(mem, MAP_FAILED);
  auto* brick = static_cast<std::uint8_t*>(mem);
  std::mt19937 rng(5);
  for (std::size_t z = 0; z < 2; ++z)
    for (std::size_t y = 0; y < 2; ++y)
      for (std::size_t x = 0; x < 200; ++x)
        brick[(z * ny + y) * nx + x] = static_cast<std::uint8_t>(rng());
  const Tables t = randomTables(rng, 0.05);
  std::vector<std::uint8_t> small(27);
  Q8Ray r = randomRay(rng, small.data(), 3, t);
  r.brick = brick;
  r.nx = static_cast<int>(nx), r.ny = static_cast<int>(ny), r.nz = static_cast<int>(nz);
  r.ox = 0.25, r.oy = 0.5, r.oz = 0.5;  // along x through the first rows, in cell units
  r.dx = 1, r.dy = 0.001, r.dz = 0.002;
  r.step = 0.5;
  SegmentAccum ref, simd, portable;
  const std::int64_t nRef = reference(r, 0, 300, &ref);
  EXPECT_EQ(castQ8(r, 0, 300, r.step, r.step, &simd, true), nRef);
  EXPECT_EQ(castQ8(r, 0, 300, r.step, r.step, &portable, false), nRef);
  expectNear(portable, ref, 2e-5, "portable vs double");
  EXPECT_EQ(simd.r, portable.r);  // the same path, bit for bit
  EXPECT_EQ(simd.a, portable.a);
  EXPECT_EQ(simd.t, portable.t);
  munmap(mem, bytes);
}

TEST(Q8Kernel, EarlyTerminationStopsAtTheSameSample) {
  std::mt19937 rng(11);
  const int n = 9;
  std::vector<std::uint8_t> brick(n * n * n);
  for (auto& x : brick) x = static_cast<std::uint8_t>(rng());
  const Tables t = randomTables(rng, 0.3);
  int stoppedEarly = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Q8Ray r = randomRay(rng, brick.data(), n, t);
    r.stopT = std::uniform_real_distribution<double>(0.01, 0.9)(rng);
    SegmentAccum ref, simd, portable;
    const std::int64_t nRef = reference(r, 0, 64, &ref);
    stoppedEarly += nRef < 64 ? 1 : 0;
    ASSERT_EQ(castQ8(r, 0, 64, r.step, r.step, &simd, true), nRef) << trial;
    ASSERT_EQ(castQ8(r, 0, 64, r.step, r.step, &portable, false), nRef) << trial;
    expectNear(simd, ref, 2e-5, "simd");
    if (nRef < 64) {
      EXPECT_LE(simd.t, r.stopT);
    }
  }
  EXPECT_GT(stoppedEarly, 100);  // the case under test happened
}

// A brick whose first byte starts a page and whose last byte ends one, with unmapped pages on
// both sides: a read outside it faults.
class GuardedBrick {
 public:
  GuardedBrick(std::size_t bytes, bool atEnd) {
    page_ = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    const std::size_t span = (bytes + page_ - 1) / page_ * page_;
    size_ = span + 2 * page_;
    void* m = mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    EXPECT_NE(m, MAP_FAILED);
    base_ = static_cast<std::uint8_t*>(m);
    mprotect(base_, page_, PROT_NONE);
    mprotect(base_ + page_ + span, page_, PROT_NONE);
    data_ = atEnd ? base_ + page_ + span - bytes : base_ + page_;
  }
  ~GuardedBrick() { munmap(base_, size_); }
  std::uint8_t* data() { return data_; }

 private:
  std::size_t page_ = 0, size_ = 0;
  std::uint8_t* base_ = nullptr;
  std::uint8_t* data_ = nullptr;
};

TEST(Q8Kernel, ReadsStayInsideTheBrickAtItsFirstAndLastVertex) {
  std::mt19937 rng(3);
  const Tables t = randomTables(rng, 0.05);
  for (int n : {2, 5, 9}) {
    for (bool atEnd : {false, true}) {
      const std::size_t bytes = static_cast<std::size_t>(n) * n * n;
      GuardedBrick g(bytes, atEnd);
      for (std::size_t i = 0; i < bytes; ++i) g.data()[i] = static_cast<std::uint8_t>(rng());
      // Rays through the brick's corners and along its edges, beyond them (clamped).
      for (double c : {0.0, static_cast<double>(n - 1)}) {
        for (int axis = 0; axis < 3; ++axis) {
          Q8Ray r;
          r.brick = g.data();
          r.nx = r.ny = r.nz = n;
          r.ox = r.oy = r.oz = c;
          (axis == 0 ? r.dx : axis == 1 ? r.dy : r.dz) = 1;
          r.step = 0.25;
          r.table = t.entries.data();
          r.depth = t.depth.data();
          SegmentAccum simd, portable, ref;
          const double k0 = -8, k1 = 4.0 * n + 8;
          const std::int64_t nRef = reference(r, k0, k1, &ref);
          EXPECT_EQ(castQ8(r, k0, k1, r.step, r.step, &simd, true), nRef);
          EXPECT_EQ(castQ8(r, k0, k1, r.step, r.step, &portable, false), nRef);
          expectNear(simd, ref, 2e-5, "guarded");
          sampleQ8(r, 0.3, 0.1, &portable);  // the chord-end sample too
          EXPECT_TRUE(std::isfinite(portable.a));
        }
      }
    }
  }
}

TEST(Q8Kernel, ChordEndSampleUsesTheOpticalDepth) {
  const int n = 2;
  std::vector<std::uint8_t> brick(8, 100);
  std::vector<StepEntry> entries(256, {0.5f, 0.25f, 1.0f, 0.0f});
  std::vector<double> depth(256, 3.0);  // per unit length
  Q8Ray r;
  r.brick = brick.data();
  r.nx = r.ny = r.nz = n;
  r.dz = 1;
  r.table = entries.data();
  r.depth = depth.data();
  for (double w : {1e-12, 1e-3, 0.5, 2.0, 1e3}) {
    SegmentAccum s;
    sampleQ8(r, 0.5, w, &s);
    const double a = -std::expm1(-3.0 * w);
    EXPECT_NEAR(s.a, a, 1e-15 + 1e-12 * a) << w;
    EXPECT_NEAR(s.r, 0.5 * a, 1e-12) << w;
    EXPECT_NEAR(s.t, 1 - a, 1e-15) << w;
  }
  // Entries of opacity 1 (depth at its cap) give opacity 1 at any positive length, and 0
  // length gives nothing.
  std::fill(depth.begin(), depth.end(), std::numeric_limits<double>::max());
  SegmentAccum s;
  sampleQ8(r, 0.5, 1e-30, &s);
  EXPECT_EQ(s.a, 1.0);
  SegmentAccum z;
  sampleQ8(r, 0.5, 0, &z);
  EXPECT_EQ(z.a, 0.0);
}

TEST(Q8Kernel, WholeImagesAgreeWithAndWithoutSimd) {
  Volume v;
  v.domain = {{0, 0, 0}, {1, 1, 1}};
  v.finestCell = 1.0 / 16;
  v.quantizer = dataset::Quantizer::make(dataset::Mapping::kLinear, 0, 1, 0);
  VolumeBlock b;
  b.box = v.domain;
  b.cell = {1.0 / 16, 1.0 / 16, 1.0 / 16};
  b.verts = {17, 17, 17};
  b.sampled = b.loaded = true;
  b.upperClosed[0] = b.upperClosed[1] = b.upperClosed[2] = true;
  std::vector<std::uint8_t> brick(17 * 17 * 17);
  std::mt19937 rng(5);
  for (auto& x : brick) x = static_cast<std::uint8_t>(rng());
  b.q8 = brick.data();
  v.blocks.push_back(b);
  v.roots = {0};
  const Camera cam = Camera::frame(v.domain, 48, 40);
  const TransferFunction tf = TransferFunction::preset("density", 0, 1);
  for (Sampling s : {Sampling::kUniform, Sampling::kAdaptive}) {
    for (double et : {1.0, 0.9}) {
      for (Integration integration : {Integration::kPoint, Integration::kPreintegrated}) {
        RenderOptions o;
        o.sampling = s;
        o.stepFactor = 0.3;
        o.earlyTermination = et;
        o.integration = integration;
        RenderStats withStats, withoutStats;
        const Image with = renderVolume(v, cam, tf, o, &withStats);
        o.simd = false;
        const Image without = renderVolume(v, cam, tf, o, &withoutStats);
        float worst = 0;
        for (std::size_t i = 0; i < with.rgba.size(); ++i)
          worst = std::max(worst, std::fabs(with.rgba[i] - without.rgba[i]));
        EXPECT_LT(worst, 1e-6) << int(s) << " " << et << " " << toString(integration);
        EXPECT_EQ(withStats.samples, withoutStats.samples);
        EXPECT_GT(withStats.samples, 10000u);
      }
    }
  }
}

}  // namespace
}  // namespace amrcast::render
