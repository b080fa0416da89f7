// Synthetic datasets; see datasets.h.
#include "synth/datasets.h"

#include <cmath>
#include <random>

#include "common/error.h"
#include "synth/tree_builder.h"

namespace amrcast::synth {
namespace {

const Box3 kUnitDomain{{-1, -1, -1}, {1, 1, 1}};

double smoothStep(double x) {
  return 0.5 * (1.0 + std::tanh(x));
}

// Bow-shock geometry: wind flows along -x onto a sphere; the shock is the paraboloid
// x = nose - r²/(2 Rc) (r the distance from the x axis), upstream on its +x side.
struct BowShock {
  Vec3 body{-0.25, 0.0, 0.0};
  double bodyRadius = 0.2;
  double nose = 0.12;
  double curvature = 0.45;
  double thickness = 0.012;
  double ripple = 0.0;
  double ripplePhase = 0.0;

  // Signed distance-like function: > 0 upstream, < 0 downstream.
  double shock(Vec3 p) const {
    const double r2 = p.y * p.y + p.z * p.z;
    const double wobble =
        ripple * std::sin(9.0 * std::atan2(p.z, p.y) + ripplePhase) * std::sqrt(r2);
    return p.x - (nose - r2 / (2.0 * curvature)) - wobble;
  }
  // Downstream weight 0 (solar wind) → 1 (magnetosheath).
  double sheath(Vec3 p) const { return smoothStep(-shock(p) / thickness); }
  double bodyDistance(Vec3 p) const {
    const Vec3 d = p - body;
    return std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z) - bodyRadius;
  }
  double density(Vec3 p) const {
    const double s = sheath(p);
    // Rankine–Hugoniot-like jump (~3.9) rising further toward the body; a tenuous body.
    const double compress = 3.9 + 0.6 * std::exp(-std::max(0.0, bodyDistance(p)) / 0.15);
    const double rho = 1.0 + (compress - 1.0) * s;
    return rho * (0.05 + 0.95 * smoothStep(bodyDistance(p) / 0.01));
  }
};

// How strongly a block needs refinement for the shock: -1 if the shock does not cross it,
// otherwise higher nearer the nose.
double shockPriority(const BowShock& s, const Hierarchy& h, int b) {
  const Box3 box = h.blockBox(h.blocks[b]);
  const Vec3 e = box.extent();
  double lo = 1e300, hi = -1e300;
  constexpr int kN = 5;
  const bool flat = h.dims == 2;  // 2D: the plane through the box's centre
  for (int k = 0; k < (flat ? 1 : kN); ++k)
    for (int j = 0; j < kN; ++j)
      for (int i = 0; i < kN; ++i) {
        const Vec3 p{box.lo.x + e.x * i / (kN - 1), box.lo.y + e.y * j / (kN - 1),
                     flat ? box.center().z : box.lo.z + e.z * k / (kN - 1)};
        const double f = s.shock(p);
        lo = std::min(lo, f);
        hi = std::max(hi, f);
      }
  if (!(lo <= s.thickness && hi >= -s.thickness)) return -1;
  const Vec3 c = box.center(), nose{s.nose, 0, 0};
  const Vec3 d = c - nose;
  return 1.0 / (1e-3 + std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z));
}

void checkBlockCells(const Index3& n, int dims) {
  for (int a = 0; a < 3; ++a) {
    const bool refined = a < dims;
    if (refined && (n[a] < 2 || n[a] % 2)) {
      throw UsageError("--block-size: each refined axis needs an even number of cells >= 2");
    }
    if (!refined && n[a] != 1) throw UsageError("--block-size: unrefined axes must have 1 cell");
    if (n[a] > 4096) throw UsageError("--block-size: more than 4096 cells along an axis");
  }
  // FLASH's blocks hold 8 to 32 cells an axis; 256³ is far past any run's.
  if (n.i * n.j * n.k > (std::int64_t{1} << 24))
    throw UsageError("--block-size: " + std::to_string(n.i * n.j * n.k) +
                     " cells a block, more than 16777216 (256³)");
}

}  // namespace

Hierarchy bowShock(const BowShockOptions& o) {
  if (o.dims != 2 && o.dims != 3) throw UsageError("--dims: the bow shock is 2D or 3D");
  checkBlockCells(o.blockCells, o.dims);
  if (o.levels < 1 || o.levels > 20) throw UsageError("--levels must be between 1 and 20");
  const int children = 1 << o.dims;
  if (o.blocks < 1 || (o.blocks - 1) % children != 0) {
    throw UsageError("--blocks must be 1 + " + std::to_string(children) +
                     "k (one root block, each refinement adds " + std::to_string(children) +
                     " children)");
  }
  BowShock s;
  if (o.seed != 0) {
    std::mt19937_64 rng(o.seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    s.ripple = 0.02 + 0.05 * u(rng);
    s.ripplePhase = 6.283185307179586 * u(rng);
    s.nose += 0.04 * (u(rng) - 0.5);
  }
  Hierarchy h = makeRoots(o.dims, kUnitDomain, {1, 1, 1}, o.blockCells);
  refineByPriority(
      h, [&](const Hierarchy& hh, int b) { return shockPriority(s, hh, b); }, o.levels, o.blocks);
  // Too few shock blocks for the budget: spend the rest nearest the shock, coarse first.
  refineByPriority(
      h,
      [&](const Hierarchy& hh, int b) {
        const Vec3 c = hh.blockBox(hh.blocks[b]).center();
        return 1.0 / (1e-3 + std::fabs(s.shock(c))) / (1 + hh.blocks[b].level);
      },
      o.levels, o.blocks);
  if (static_cast<std::int64_t>(h.blocks.size()) != o.blocks || h.levelCount() != o.levels) {
    throw UsageError("cannot build a balanced bow shock of exactly " + std::to_string(o.blocks) +
                     " blocks in " + std::to_string(o.levels) + " levels (got " +
                     std::to_string(h.blocks.size()) + " blocks in " +
                     std::to_string(h.levelCount()) + "); change --blocks or --levels");
  }
  sortDepthFirst(h);

  const double v0 = 1.0, p0 = 0.05, b0 = 0.3;
  // Downstream the flow slows to a quarter and turns around the body.
  auto flow = [&](Vec3 p, int a) {
    const double w = s.sheath(p);
    const double r = std::sqrt(p.y * p.y + p.z * p.z) + 1e-9;
    const double up[3] = {-v0, 0, 0};
    const double turn = 0.25 * v0;
    const double down[3] = {-turn * (1.0 - std::exp(-r / 0.3)),
                            turn * p.y / r * std::exp(-std::fabs(p.x - s.nose) / 0.3),
                            turn * p.z / r * std::exp(-std::fabs(p.x - s.nose) / 0.3)};
    const double inBody = smoothStep(s.bodyDistance(p) / 0.01);
    return ((1 - w) * up[a] + w * down[a]) * inBody;
  };
  addField(h, "dens", [&](Vec3 p) { return s.density(p); });
  addField(h, "pres",
           [&](Vec3 p) { return p0 * (1.0 + 20.0 * s.sheath(p)) * (s.density(p) / 1.0); });
  addField(h, "velx", [&](Vec3 p) { return flow(p, 0); });
  addField(h, "vely", [&](Vec3 p) { return flow(p, 1); });
  addField(h, "velz", [&](Vec3 p) { return flow(p, 2); });
  // Interplanetary field along +y, its tangential part compressed with the density.
  addField(h, "magx", [&](Vec3 p) { return 0.1 * b0 * s.sheath(p) * p.y; });
  addField(h, "magy", [&](Vec3 p) { return b0 * (1.0 + 2.9 * s.sheath(p)); });
  addField(h, "magz", [&](Vec3 p) { return 0.05 * b0 * s.sheath(p) * p.z; });
  return h;
}

Hierarchy sedov(const SedovOptions& o) {
  if (o.dims < 1 || o.dims > 3) throw UsageError("--dims must be 1, 2 or 3");
  checkBlockCells(o.blockCells, o.dims);
  Box3 domain = kUnitDomain;
  for (int a = o.dims; a < 3; ++a) {
    domain.lo[a] = 0;
    domain.hi[a] = 1;
  }
  const int dims = o.dims;
  auto radius = [dims](Vec3 p) {
    double r2 = 0;
    for (int a = 0; a < dims; ++a) r2 += p[a] * p[a];
    return std::sqrt(r2);
  };
  const double rs = o.shellRadius, w = 0.02;
  Hierarchy h = makeRoots(o.dims, domain, {1, 1, 1}, o.blockCells);
  refineByPriority(
      h,
      [&](const Hierarchy& hh, int b) {
        const Box3 box = hh.blockBox(hh.blocks[b]);
        double lo = 1e300, hi = 0;
        for (int c = 0; c < 8; ++c) {
          Vec3 p;
          for (int a = 0; a < 3; ++a) p[a] = (c >> a) & 1 ? box.hi[a] : box.lo[a];
          lo = std::min(lo, radius(p));
          hi = std::max(hi, radius(p));
        }
        const Vec3 ctr = box.center();
        bool containsCentre = true;
        for (int a = 0; a < dims; ++a)
          containsCentre = containsCentre && box.lo[a] <= 0 && box.hi[a] >= 0;
        if (containsCentre) lo = 0;
        if (lo > rs + 2 * w || hi < rs - 2 * w) return -1.0;
        return 1.0 / (1 + hh.blocks[b].level) + 1e-3 / (1e-3 + radius(ctr));
      },
      o.levels, o.maxBlocks);
  sortDepthFirst(h);
  auto shell = [&](Vec3 p) { return std::exp(-std::pow((radius(p) - rs) / w, 2)); };
  const double s = o.shellStrength;
  addField(h, "dens", [&](Vec3 p) {
    return (radius(p) < rs ? 0.2 + 0.8 * std::pow(radius(p) / rs, 4) : 1.0) + 3.0 * s * shell(p);
  });
  addField(h, "pres", [&](Vec3 p) {
    return radius(p) < rs ? 2.0 + 3.0 * s * shell(p) : 1e-5 + 5.0 * s * shell(p);
  });
  addField(h, "temp",
           [&](Vec3 p) { return radius(p) < rs ? 1e4 / (0.2 + radius(p)) : 1e2 + 1e3 * shell(p); });
  return h;
}

Hierarchy slab(const SlabOptions& o) {
  checkBlockCells(o.blockCells, 3);
  if (o.levels < 1 || o.levels > 25) throw UsageError("--levels must be between 1 and 25");
  auto in = [&](Vec3 p) { return o.slab.contains(p); };
  Hierarchy h = makeRoots(3, kUnitDomain, {1, 1, 1}, o.blockCells);
  refineByPriority(
      h,
      [&](const Hierarchy& hh, int b) {
        const Box3 box = hh.blockBox(hh.blocks[b]);
        bool crosses = false;
        for (int a = 0; a < 3; ++a) {
          for (double f : {o.slab.lo[a], o.slab.hi[a]}) {
            crosses = crosses || (box.lo[a] <= f && f <= box.hi[a]);
          }
        }
        // Only blocks touching the slab's surface, coarse first.
        Vec3 c = box.center();
        bool near = true;
        for (int a = 0; a < 3; ++a)
          near = near && box.hi[a] >= o.slab.lo[a] && box.lo[a] <= o.slab.hi[a];
        (void)c;
        return crosses && near ? 1.0 / (1 + hh.blocks[b].level) : -1.0;
      },
      o.levels, 1 << 20);
  sortDepthFirst(h);
  addField(h, "dens", [&](Vec3 p) { return in(p) ? o.inside : o.outside; });
  return h;
}

Hierarchy randomTree(const RandomOptions& o) {
  if (o.dims < 1 || o.dims > 3) throw UsageError("--dims must be 1, 2 or 3");
  checkBlockCells(o.blockCells, o.dims);
  if (o.levels < 1 || o.levels > 30) throw UsageError("--levels must be between 1 and 30");
  Index3 roots = o.rootBlocks;
  for (int a = o.dims; a < 3; ++a) roots[a] = 1;
  // Checked before anything is allocated: a mistyped --roots 1000 would otherwise run for
  // minutes towards an out-of-memory error.
  constexpr std::int64_t kMaxRoots = std::int64_t{1} << 22;
  for (int a = 0; a < 3; ++a) {
    if (roots[a] < 1) throw UsageError("--roots: every axis needs at least one root block");
    if (roots[a] > kMaxRoots) throw UsageError("--roots: more than 4194304 root blocks");
  }
  if (roots.i * roots.j * roots.k > kMaxRoots)
    throw UsageError("--roots: " + std::to_string(roots.i * roots.j * roots.k) +
                     " root blocks, more than 4194304");
  Box3 domain;
  for (int a = 0; a < 3; ++a) {
    domain.lo[a] = a < o.dims ? -0.5 * roots[a] : 0;
    domain.hi[a] = a < o.dims ? 0.5 * roots[a] : 1;
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Hierarchy h = makeRoots(o.dims, domain, roots, o.blockCells);
  // Random priorities, fixed per block, so that the tree is a pure function of the seed.
  std::vector<double> prio;
  refineByPriority(
      h,
      [&](const Hierarchy& hh, int b) {
        while (prio.size() < hh.blocks.size()) prio.push_back(u(rng));
        return (prio[b] > 0.35 || hh.blocks[b].level == 0) ? prio[b] : -1.0;
      },
      o.levels, o.maxBlocks);
  sortDepthFirst(h);
  double k[2][3], ph[2][3];
  for (auto& row : k)
    for (double& x : row) x = 1.0 + 4.0 * u(rng);
  for (auto& row : ph)
    for (double& x : row) x = 6.283185307179586 * u(rng);
  addField(h, "dens", [&](Vec3 p) {
    return 2.0 + std::sin(k[0][0] * p.x + ph[0][0]) * std::cos(k[0][1] * p.y + ph[0][1]) *
                     std::sin(k[0][2] * p.z + ph[0][2]);
  });
  addField(h, "pres", [&](Vec3 p) {
    return 1.0 +
           0.5 * std::cos(k[1][0] * p.x + ph[1][0] + k[1][1] * p.y + k[1][2] * p.z + ph[1][2]);
  });
  return h;
}

}  // namespace amrcast::synth
