// Geometry → integer lattice placement and gid cross-checks; see block_table.h.
#include "flash/block_table.h"

#include <cmath>
#include <sstream>

namespace amrcast::flash {
namespace {

const char* kAxis[3] = {"x", "y", "z"};

std::string num(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

Violation fileViolation(std::string rule, std::string message) {
  Violation v;
  v.rule = std::move(rule);
  v.message = std::move(message);
  return v;
}

Violation blockViolation(int b, int level, Index3 c, std::string rule, std::string message) {
  Violation v;
  v.block = b;
  v.level = level;
  v.coord = c;
  v.rule = std::move(rule);
  v.message = std::move(message);
  return v;
}

// The gid layout: PARAMESH's for this dimensionality, or the 3D one (15 columns) that some
// writers use for every run.
int gidDims(const BlockTable& t) {
  return t.gidWidth == gidWidthFor(3) ? 3 : t.dims;
}

// Levels in range and finite bounding boxes; false when the table is too broken to place.
bool checkEntries(const BlockTable& t, BuildResult& r) {
  const int nb = static_cast<int>(t.refineLevel.size());
  bool fatal = false;
  for (int b = 0; b < nb; ++b) {
    const int l = t.refineLevel[b];
    if (l < 1 || l > kMaxLevel + 1) {
      r.violations.push_back(blockViolation(
          b, 0, {}, "level-range",
          "refine level " + std::to_string(l) + " is outside 1.." + std::to_string(kMaxLevel + 1)));
      fatal = true;
    }
    const Box3& box = t.bbox[b];
    for (int a = 0; a < t.dims; ++a) {
      // Deep blocks may have lo == hi in float32 files; the placement step judges those.
      // (rounding may even invert them), so only root boxes must have positive length here.
      const bool empty = l == 1 && !(box.hi[a] > box.lo[a]);
      if (!std::isfinite(box.lo[a]) || !std::isfinite(box.hi[a]) || empty) {
        r.violations.push_back(blockViolation(b, l - 1, {}, "bbox-invalid",
                                              std::string("bounding box along ") + kAxis[a] +
                                                  " is [" + num(box.lo[a]) + ", " + num(box.hi[a]) +
                                                  "], not a finite interval of positive length"));
        fatal = true;
        break;
      }
    }
  }
  return !fatal;
}

// The domain, the root-block grid and the geometry tolerance, from the level-1 blocks.
bool placeRoots(const BlockTable& t, Hierarchy& h, BuildResult& r, Vec3* tol) {
  const int nb = static_cast<int>(t.refineLevel.size());
  // Domain: the union of the level-1 (root) blocks.
  int firstRoot = -1;
  for (int b = 0; b < nb; ++b) {
    if (t.refineLevel[b] == 1) {
      if (firstRoot < 0) {
        firstRoot = b;
        h.domain = t.bbox[b];
      } else {
        h.domain.extend(t.bbox[b]);
      }
    }
  }
  if (firstRoot < 0) {
    r.violations.push_back(
        fileViolation("levels-contiguous", "no block has refine level 1: levels must start at 1"));
    return false;
  }
  for (int a = 0; a < 3; ++a) {
    const double mag = std::max(
        {std::fabs(h.domain.lo[a]), std::fabs(h.domain.hi[a]), h.domain.hi[a] - h.domain.lo[a]});
    (*tol)[a] = 8.0 * t.geometryEpsilon * mag;
  }
  const Vec3 rootExtent = t.bbox[firstRoot].extent();
  for (int a = 0; a < 3; ++a) {
    if (a >= t.dims) {
      h.rootBlocks[a] = 1;
      continue;
    }
    const double n = (h.domain.hi[a] - h.domain.lo[a]) / rootExtent[a];
    h.rootBlocks[a] = std::max<std::int64_t>(1, std::llround(n));
  }
  for (int a = t.dims; a < 3; ++a) {
    // Unrefined axes: FLASH writes the full (often unit) extent for every block.
    h.domain.lo[a] = t.bbox[firstRoot].lo[a];
    h.domain.hi[a] = t.bbox[firstRoot].hi[a];
  }
  return true;
}

// Each block's coordinates from its bounding box; blocks too deep for the stored precision are
// left in `deep`.
bool placeByGeometry(const BlockTable& t, Hierarchy& h, BuildResult& r, const Vec3& tol,
                     std::vector<bool>& placed, std::vector<int>& deep) {
  const int nb = static_cast<int>(t.refineLevel.size());
  bool fatal = false;
  h.blocks.resize(nb);
  for (int b = 0; b < nb; ++b) {
    Block& blk = h.blocks[b];
    blk.level = t.refineLevel[b] - 1;
    blk.leaf = t.nodeType.empty() ? true : t.nodeType[b] == 1;
    if (!t.nodeType.empty() && (t.nodeType[b] < 1 || t.nodeType[b] > 3)) {
      r.violations.push_back(blockViolation(
          b, blk.level, {}, "node-type",
          "node type " + std::to_string(t.nodeType[b]) + " is not 1 (leaf), 2 or 3 (parent)"));
    }
    const Vec3 ext = h.blockExtent(blk.level);
    const Box3& box = t.bbox[b];
    bool ok = true, unresolvable = false;
    for (int a = 0; a < t.dims && ok; ++a) {
      if (ext[a] <= 64.0 * tol[a]) {
        unresolvable = true;
        continue;
      }
      const double got = box.hi[a] - box.lo[a];
      if (std::fabs(got - ext[a]) > 2.0 * tol[a] + 1e-6 * ext[a]) {
        r.violations.push_back(
            blockViolation(b, blk.level, {}, "bbox-level",
                           std::string("bounding box extent ") + num(got) + " along " + kAxis[a] +
                               " does not match refine level " + std::to_string(blk.level + 1) +
                               " (expected " + num(ext[a]) + ")"));
        ok = false;
        break;
      }
      const double u = (box.lo[a] - h.domain.lo[a]) / ext[a];
      const std::int64_t c = std::llround(u);
      if (std::fabs(box.lo[a] - (h.domain.lo[a] + static_cast<double>(c) * ext[a])) >
          tol[a] + 1e-6 * ext[a]) {
        r.violations.push_back(blockViolation(
            b, blk.level, {}, "bbox-lattice",
            std::string("lower corner ") + num(box.lo[a]) + " along " + kAxis[a] +
                " is not on the refine level " + std::to_string(blk.level + 1) + " block lattice"));
        ok = false;
        break;
      }
      blk.coord[a] = c;
    }
    if (!ok) {
      fatal = true;
      continue;
    }
    if (unresolvable) {
      deep.push_back(b);
    } else {
      placed[b] = true;
    }
  }
  return !fatal;
}

bool placeDeep(const BlockTable& t, Hierarchy& h, BuildResult& r, std::vector<bool>& placed,
               std::vector<int>& deep) {
  // Deep blocks: the stored precision cannot tell their place, so follow the gid tree from
  // their parent (levels ascending, so each parent is placed before its children).
  std::sort(deep.begin(), deep.end(),
            [&](int x, int y) { return h.blocks[x].level < h.blocks[y].level; });
  const int dims = t.dims, nc = 1 << dims, nb = static_cast<int>(t.refineLevel.size());
  // The gid layout: PARAMESH's for this dimensionality, or the 3D one (15 columns) that some
  // writers use for every run.
  const int gd = gidDims(t);
  for (int b : deep) {
    Block& blk = h.blocks[b];
    const int p = t.gid.empty() ? -1 : t.gid[b * t.gidWidth + 2 * gd] - 1;
    int slot = -1;
    if (p >= 0 && p < nb && placed[p] && h.blocks[p].level == blk.level - 1) {
      for (int c = 0; c < nc; ++c) {
        if (t.gid[p * t.gidWidth + 2 * gd + 1 + c] == b + 1) slot = c;
      }
    }
    if (slot < 0) {
      r.violations.push_back(blockViolation(
          b, blk.level, {}, "geometry-precision",
          "the stored bounding box precision cannot place a block of refine level " +
              std::to_string(blk.level + 1) + ", and gid gives no parent to place it from"));
      return false;
    }
    const Index3 off = childOffset(slot);
    for (int a = 0; a < dims; ++a) blk.coord[a] = 2 * h.blocks[p].coord[a] + off[a];
    placed[b] = true;
  }
  return true;
}

void checkSizes(const BlockTable& t, const Hierarchy& h, BuildResult& r, const Vec3& tol) {
  const int nb = static_cast<int>(t.refineLevel.size());
  // "block size" and "coordinates" must agree with the bounding box.
  for (int b = 0; b < nb; ++b) {
    const Block& blk = h.blocks[b];
    const Box3& box = t.bbox[b];
    for (int a = 0; a < t.dims; ++a) {
      const double slack = 2.0 * tol[a] + 1e-6 * (box.hi[a] - box.lo[a]);
      if (!t.size.empty() && !(std::fabs(t.size[b][a] - (box.hi[a] - box.lo[a])) <= slack)) {
        r.violations.push_back(blockViolation(
            b, blk.level, blk.coord, "block-size",
            std::string("\"block size\" ") + num(t.size[b][a]) + " along " + kAxis[a] +
                " disagrees with its bounding box extent " + num(box.hi[a] - box.lo[a])));
        break;
      }
      if (!t.center.empty() &&
          !(std::fabs(t.center[b][a] - 0.5 * (box.lo[a] + box.hi[a])) <= slack)) {
        r.violations.push_back(blockViolation(b, blk.level, blk.coord, "coordinates",
                                              std::string("\"coordinates\" ") +
                                                  num(t.center[b][a]) + " along " + kAxis[a] +
                                                  " is not the centre of its bounding box"));
        break;
      }
    }
  }
}

// The Uniform Grid's gid: face entries are 0-based block ids (or boundary codes, < 0, or the
// block across a periodic boundary), each axis's pair in either order (FLASH writes y as
// (+y, -y)); the parent and child slots hold no link.
void checkUniformGridGid(const BlockTable& t, const Hierarchy& h, BuildResult& r) {
  const int nb = static_cast<int>(t.refineLevel.size());
  const int gd = gidDims(t);
  for (int b = 0; b < nb; ++b) {
    const Block& blk = h.blocks[b];
    const int* g = &t.gid[static_cast<std::size_t>(b) * t.gidWidth];
    const Index3 n = h.levelBlocks(blk.level);
    // What a face may hold: the neighbour's id, or across a boundary a code or the wrapped id.
    auto allowed = [&](int f, int got) {
      if (blk.neighbors[f] >= 0) return got == blk.neighbors[f];
      if (got < 0) return true;
      const int a = f / 2;
      Index3 across = blk.coord;
      across[a] = (f % 2) ? 0 : n[a] - 1;
      return got == h.find(blk.level, across);
    };
    for (int a = 0; a < t.dims; ++a) {
      const int lo = g[2 * a], hi = g[2 * a + 1];
      if ((allowed(2 * a, lo) && allowed(2 * a + 1, hi)) ||
          (allowed(2 * a, hi) && allowed(2 * a + 1, lo)))
        continue;
      const int want = blk.neighbors[2 * a + 1];
      r.violations.push_back(blockViolation(
          b, blk.level, blk.coord, "gid",
          "gid (Uniform Grid, 0-based ids) names " + std::to_string(lo) + ", " +
              std::to_string(hi) + " as its " + kAxis[a] + " neighbours, but the geometry says " +
              std::to_string(blk.neighbors[2 * a]) + ", " + std::to_string(want)));
      break;
    }
    for (int s = 2 * gd; s < t.gidWidth; ++s) {
      if (g[s] > 0) {
        r.violations.push_back(
            blockViolation(b, blk.level, blk.coord, "gid",
                           "gid (Uniform Grid) names block " + std::to_string(g[s]) +
                               " as a parent or child, but a Uniform Grid has one level"));
        break;
      }
    }
  }
  const Index3 p = t.processorGrid;
  const Index3 n = h.rootBlocks;
  if (p.i > 0 && (p.i != n.i || (t.dims > 1 && p.j != n.j) || (t.dims > 2 && p.k != n.k))) {
    r.violations.push_back(fileViolation(
        "processor-grid", "the blocks form a " + std::to_string(n.i) + "x" + std::to_string(n.j) +
                              "x" + std::to_string(n.k) +
                              " grid, but iprocs x jprocs x kprocs is " + std::to_string(p.i) +
                              "x" + std::to_string(p.j) + "x" + std::to_string(p.k)));
  }
}

}  // namespace

const char* toString(GridUnit unit) {
  return unit == GridUnit::kUniformGrid ? "Uniform Grid" : "PARAMESH";
}

GridUnit detectGridUnit(const BlockTable& t, bool hasLrefineMax, bool hasIprocs,
                        const std::string& setupCall) {
  for (int l : t.refineLevel) {
    if (l != 1) return GridUnit::kParamesh;
  }
  if (hasLrefineMax) return GridUnit::kParamesh;
  if (hasIprocs) return GridUnit::kUniformGrid;
  if (setupCall.find("+ug") != std::string::npos ||
      setupCall.find("GridMain/UG") != std::string::npos)
    return GridUnit::kUniformGrid;
  if (t.gid.empty() || t.refineLevel.empty()) return GridUnit::kParamesh;
  const int gd = gidDims(t);
  bool parameshParents = true;
  for (std::size_t b = 0; b < t.refineLevel.size(); ++b) {
    const int* g = &t.gid[b * static_cast<std::size_t>(t.gidWidth)];
    for (int f = 0; f < 2 * t.dims; ++f) {
      if (g[f] == 0) return GridUnit::kUniformGrid;
    }
    parameshParents = parameshParents && g[2 * gd] == -1;
  }
  return parameshParents ? GridUnit::kParamesh : GridUnit::kUniformGrid;
}

namespace {

void checkGid(const BlockTable& t, const Hierarchy& h, BuildResult& r) {
  const int nb = static_cast<int>(t.refineLevel.size());
  // gid must agree with the links derived from the geometry.
  if (t.gid.empty()) return;
  if (t.gridUnit == GridUnit::kUniformGrid) {
    checkUniformGridGid(t, h, r);
    return;
  }
  const int dims = t.dims, nc = 1 << dims, gd = gidDims(t);
  {
    for (int b = 0; b < nb; ++b) {
      const Block& blk = h.blocks[b];
      if (h.find(blk.level, blk.coord) != b) continue;
      const int* g = &t.gid[static_cast<std::size_t>(b) * t.gidWidth];
      auto report = [&](const std::string& what, int got, int want) {
        r.violations.push_back(blockViolation(
            b, blk.level, blk.coord, "gid",
            "gid names " + (got > 0 ? "block " + std::to_string(got) : std::string("no block")) +
                " as its " + what + ", but the geometry says " +
                (want > 0 ? "block " + std::to_string(want) : std::string("none"))));
      };
      const int wantParent = blk.parent >= 0 ? blk.parent + 1 : -1;
      if ((g[2 * gd] > 0 || wantParent > 0) && g[2 * gd] != wantParent) {
        report("parent", g[2 * gd], wantParent);
        continue;
      }
      bool bad = false;
      for (int c = 0; c < nc && !bad; ++c) {
        const int got = g[2 * gd + 1 + c];
        const int want = blk.children[c] >= 0 ? blk.children[c] + 1 : -1;
        if ((got > 0 || want > 0) && got != want) {
          report("child " + std::to_string(c + 1), got, want);
          bad = true;
        }
      }
      const Index3 n = h.levelBlocks(blk.level);
      for (int f = 0; f < 2 * dims && !bad; ++f) {
        const int got = g[f];
        const int want = blk.neighbors[f] >= 0 ? blk.neighbors[f] + 1 : -1;
        if (want > 0) {
          if (got != want) {
            report(std::string(f % 2 ? "+" : "-") + kAxis[f / 2] + " neighbour", got, want);
            bad = true;
          }
          continue;
        }
        if (got <= 0) continue;  // none, or a boundary code
        // A positive link where the geometry has no same-level neighbour: only a periodic
        // boundary may name the block across the domain (possibly the block itself).
        Index3 across = blk.coord;
        const int a = f / 2;
        const bool atBoundary = (f % 2) ? blk.coord[a] == n[a] - 1 : blk.coord[a] == 0;
        across[a] = (f % 2) ? 0 : n[a] - 1;
        const int wrap = atBoundary ? h.find(blk.level, across) : -1;
        if (wrap < 0 || got != wrap + 1) {
          report(std::string(f % 2 ? "+" : "-") + kAxis[f / 2] + " neighbour", got, -1);
          bad = true;
        }
      }
    }
  }
}

}  // namespace

BuildResult buildHierarchy(const BlockTable& t) {
  BuildResult r;
  Hierarchy& h = r.hierarchy;
  h.dims = t.dims;
  h.blockCells = t.blockCells;
  const int nb = static_cast<int>(t.refineLevel.size());
  if (nb == 0) {
    r.violations.push_back(fileViolation("no-blocks", "the file holds no blocks"));
    return r;
  }
  const bool paramesh = t.gridUnit == GridUnit::kParamesh;
  for (int a = 0; a < t.dims && paramesh; ++a) {
    if (t.blockCells[a] < 2 || t.blockCells[a] % 2 != 0) {
      r.violations.push_back(fileViolation(
          "block-cells", std::string("block size along ") + kAxis[a] + " is " +
                             std::to_string(t.blockCells[a]) +
                             " cells; PARAMESH blocks need an even count of at least 2"));
      return r;
    }
  }
  if (!paramesh) {
    // A Uniform Grid of blocks of unequal size is a stretched grid, which amrcast cannot place.
    for (int b = 1; b < nb; ++b) {
      for (int a = 0; a < t.dims; ++a) {
        const double e0 = t.bbox[0].hi[a] - t.bbox[0].lo[a], e = t.bbox[b].hi[a] - t.bbox[b].lo[a];
        if (std::fabs(e - e0) > 1e-5 * std::fabs(e0)) {
          r.violations.push_back(fileViolation(
              "stretched-grid", std::string("blocks 1 and ") + std::to_string(b + 1) +
                                    " differ in size along " + kAxis[a] + " (" + num(e0) + ", " +
                                    num(e) +
                                    "): a stretched grid, which amrcast does not support yet"));
          return r;
        }
      }
    }
  }
  Vec3 tol;
  std::vector<bool> placed(nb, false);
  std::vector<int> deep;  // blocks whose level the stored geometry cannot resolve
  if (!checkEntries(t, r) || !placeRoots(t, h, r, &tol) ||
      !placeByGeometry(t, h, r, tol, placed, deep) || !placeDeep(t, h, r, placed, deep)) {
    return r;
  }
  for (Violation& v : h.link()) r.violations.push_back(std::move(v));
  for (int b = 0; b < nb; ++b) {
    for (Violation& v : r.violations) {
      if (v.block == b) v.coord = h.blocks[b].coord;
    }
  }
  checkSizes(t, h, r, tol);
  checkGid(t, h, r);
  r.usable = true;
  return r;
}

}  // namespace amrcast::flash
