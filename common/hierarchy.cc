// Links and validation of the AMR hierarchy; see hierarchy.h for the rules.
#include "common/hierarchy.h"

#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>

namespace amrcast {
namespace {

Violation makeViolation(const Hierarchy& h, int b, std::string rule, std::string message) {
  Violation v;
  v.block = b;
  if (b >= 0) {
    v.level = h.blocks[b].level;
    v.coord = h.blocks[b].coord;
  }
  v.rule = std::move(rule);
  v.message = std::move(message);
  return v;
}

bool insideLattice(Index3 c, Index3 n) {
  for (int a = 0; a < 3; ++a) {
    if (c[a] < 0 || c[a] >= n[a]) return false;
  }
  return true;
}

}  // namespace

std::size_t Hierarchy::KeyHash::operator()(const Key& k) const {
  // splitmix64 over the four values.
  std::uint64_t h = static_cast<std::uint64_t>(k.level);
  for (int a = 0; a < 3; ++a) {
    h ^= static_cast<std::uint64_t>(k.c[a]) + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
    h ^= h >> 30;
    h *= 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 27;
    h *= 0x94D049BB133111EBULL;
    h ^= h >> 31;
  }
  return static_cast<std::size_t>(h);
}

std::string Violation::toString() const {
  std::ostringstream s;
  if (block >= 0) {
    s << "block " << block + 1 << " (refine level " << level + 1 << ", at " << coord.i << ","
      << coord.j << "," << coord.k << "): ";
  }
  s << message << " [" << rule << "]";
  return s.str();
}

int Hierarchy::levelCount() const {
  int n = 0;
  for (const Block& b : blocks) n = std::max(n, b.level + 1);
  return n;
}

Index3 Hierarchy::levelBlocks(int level) const {
  Index3 n = rootBlocks;
  for (int a = 0; a < dims; ++a) n[a] <<= level;
  return n;
}

Vec3 Hierarchy::blockExtent(int level) const {
  Vec3 e = domain.extent();
  for (int a = 0; a < 3; ++a) {
    e[a] /= static_cast<double>(rootBlocks[a]);
    if (a < dims) e[a] = std::ldexp(e[a], -level);
  }
  return e;
}

Vec3 Hierarchy::cellSize(int level) const {
  Vec3 e = blockExtent(level);
  for (int a = 0; a < 3; ++a) e[a] /= static_cast<double>(blockCells[a]);
  return e;
}

Box3 Hierarchy::blockBox(const Block& b) const {
  Vec3 e = blockExtent(b.level);
  Box3 box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = domain.lo[a] + static_cast<double>(b.coord[a]) * e[a];
    box.hi[a] = domain.lo[a] + static_cast<double>(b.coord[a] + 1) * e[a];
  }
  return box;
}

std::int64_t Hierarchy::leafCount() const {
  std::int64_t n = 0;
  for (const Block& b : blocks) n += b.leaf ? 1 : 0;
  return n;
}

int Hierarchy::find(int level, Index3 coord) const {
  auto it = index_.find(Key{level, coord});
  return it == index_.end() ? -1 : it->second;
}

std::vector<Violation> Hierarchy::link() {
  std::vector<Violation> out;
  index_.clear();
  index_.reserve(blocks.size() * 2);
  for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
    Block& blk = blocks[b];
    blk.parent = -1;
    blk.children.fill(-1);
    blk.neighbors.fill(-1);
    auto [it, inserted] = index_.emplace(Key{blk.level, blk.coord}, b);
    if (!inserted) {
      out.push_back(makeViolation(*this, b, "overlap",
                                  "occupies the same place as block " +
                                      std::to_string(it->second + 1) + " (overlapping blocks)"));
    }
  }
  for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
    Block& blk = blocks[b];
    if (find(blk.level, blk.coord) != b) continue;  // a duplicate: not linked
    if (blk.level > 0) {
      Index3 pc = blk.coord;
      int slot = 0;
      for (int a = 0; a < dims; ++a) {
        slot |= static_cast<int>(pc[a] & 1) << a;
        pc[a] >>= 1;
      }
      int p = find(blk.level - 1, pc);
      if (p >= 0) {
        blk.parent = p;
        blocks[p].children[slot] = b;
      }
    }
    for (int f = 0; f < 2 * dims; ++f) {
      Index3 n = blk.coord;
      n[f / 2] += (f % 2) ? 1 : -1;
      blk.neighbors[f] = find(blk.level, n);
    }
  }
  return out;
}

void Hierarchy::split(int b) {
  assert(blocks[b].leaf);
  blocks[b].leaf = false;
  const int level = blocks[b].level + 1;
  const Index3 base = blocks[b].coord;
  for (int c = 0; c < childCount(); ++c) {
    Block child;
    child.level = level;
    const Index3 off = childOffset(c);
    for (int a = 0; a < 3; ++a) child.coord[a] = a < dims ? 2 * base[a] + off[a] : 0;
    child.parent = b;
    const int id = static_cast<int>(blocks.size());
    blocks.push_back(child);
    index_.emplace(Key{level, child.coord}, id);
    blocks[b].children[c] = id;
  }
  for (int c = 0; c < childCount(); ++c) {
    const int id = blocks[b].children[c];
    for (int f = 0; f < 2 * dims; ++f) {
      Index3 n = blocks[id].coord;
      n[f / 2] += (f % 2) ? 1 : -1;
      const int other = find(level, n);
      blocks[id].neighbors[f] = other;
      if (other >= 0) blocks[other].neighbors[f ^ 1] = id;
    }
  }
}

const Variable* Hierarchy::variable(const std::string& name) const {
  for (const Variable& v : variables) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

Variable* Hierarchy::variable(const std::string& name) {
  return const_cast<Variable*>(static_cast<const Hierarchy&>(*this).variable(name));
}

std::vector<Violation> validateStructure(const Hierarchy& h, const ValidateOptions& options) {
  std::vector<Violation> out;
  auto add = [&](int b, const char* rule, std::string msg) {
    if (out.size() < options.maxViolations)
      out.push_back(makeViolation(h, b, rule, std::move(msg)));
  };
  if (h.blocks.empty()) {
    add(-1, "no-blocks", "the file holds no blocks");
    return out;
  }
  const int nLevels = h.levelCount();
  std::vector<std::int64_t> perLevel(nLevels, 0);
  for (const Block& b : h.blocks) perLevel[b.level]++;
  for (int l = 0; l < nLevels; ++l) {
    if (perLevel[l] == 0) {
      add(-1, "levels-contiguous",
          "levels are not contiguous: refine level " + std::to_string(l + 1) +
              " has no block but refine level " + std::to_string(nLevels) + " does");
    }
  }

  // Roots tile the domain.
  const Index3 roots = h.rootBlocks;
  for (std::int64_t k = 0; k < roots.k; ++k)
    for (std::int64_t j = 0; j < roots.j; ++j)
      for (std::int64_t i = 0; i < roots.i; ++i) {
        if (h.find(0, {i, j, k}) < 0) {
          add(-1, "gap",
              "no root block at " + std::to_string(i) + "," + std::to_string(j) + "," +
                  std::to_string(k) + " (gap in the leaf cover)");
        }
      }

  const int nc = h.childCount();
  for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
    const Block& blk = h.blocks[b];
    if (h.find(blk.level, blk.coord) != b) continue;  // duplicates were reported by link()
    if (!insideLattice(blk.coord, h.levelBlocks(blk.level))) {
      add(b, "outside-domain", "lies outside the domain");
      continue;
    }
    if (blk.level > 0 && blk.parent < 0) {
      add(b, "missing-parent",
          "has no parent block at refine level " + std::to_string(blk.level) +
              " (children must tile a parent)");
    }
    int nChildren = 0;
    for (int c = 0; c < nc; ++c) nChildren += blk.children[c] >= 0 ? 1 : 0;
    if (nChildren > 0 && nChildren < nc) {
      for (int c = 0; c < nc; ++c) {
        if (blk.children[c] < 0) {
          add(b, "gap",
              "child " + std::to_string(c + 1) + " of " + std::to_string(nc) +
                  " is missing: the children do not tile the parent (gap in the leaf cover)");
        }
      }
    }
    if (blk.leaf && nChildren > 0) {
      add(b, "overlap",
          "is marked as a leaf but has " + std::to_string(nChildren) +
              " child block(s) (overlapping leaves)");
    }
    if (!blk.leaf && nChildren == 0) {
      add(b, "gap", "is marked as a parent but has no children (gap in the leaf cover)");
    }
  }

  // 2:1 balance: the leaf across every face, edge and corner of a leaf is at most one level
  // coarser. Each pair is seen from its finer side, so checking coarser neighbours suffices.
  if (!options.allowUnbalanced) {
    for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
      const Block& blk = h.blocks[b];
      if (!blk.leaf || blk.level < 2 || h.find(blk.level, blk.coord) != b) continue;
      const Index3 n = h.levelBlocks(blk.level);
      const int rz = h.dims >= 3 ? 1 : 0, ry = h.dims >= 2 ? 1 : 0;
      bool reported = false;
      for (int dz = -rz; dz <= rz && !reported; ++dz)
        for (int dy = -ry; dy <= ry && !reported; ++dy)
          for (int dx = -1; dx <= 1 && !reported; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            Index3 c = blk.coord + Index3{dx, dy, dz};
            if (!insideLattice(c, n)) continue;
            // The finest existing block at or above this level covering c.
            int found = -1, foundLevel = -1;
            for (int l = blk.level; l >= 0; --l) {
              Index3 cl = c;
              for (int a = 0; a < h.dims; ++a) cl[a] >>= (blk.level - l);
              int f = h.find(l, cl);
              if (f >= 0) {
                found = f;
                foundLevel = l;
                break;
              }
            }
            if (found >= 0 && foundLevel < blk.level - 1) {
              add(b, "unbalanced",
                  "2:1 balance violated: neighbour block " + std::to_string(found + 1) +
                      " across offset " + std::to_string(dx) + "," + std::to_string(dy) + "," +
                      std::to_string(dz) + " is at refine level " + std::to_string(foundLevel + 1) +
                      " (use --allow-unbalanced to accept)");
              reported = true;
            }
          }
    }
  }
  return out;
}

FieldScan::FieldScan(const Hierarchy& h, std::string name, std::size_t maxViolations)
    : h_(h),
      name_(std::move(name)),
      maxViolations_(maxViolations),
      min_(std::numeric_limits<double>::infinity()),
      max_(-min_) {}

void FieldScan::add(int first, int count, const float* cells) {
  const std::int64_t n = h_.cellsPerBlock();
  for (int i = 0; i < count; ++i) {
    const int b = first + i;
    const float* p = cells + i * n;
    const bool leaf = h_.blocks[b].leaf;
    std::int64_t nan = 0, inf = 0;
    for (std::int64_t c = 0; c < n; ++c) {
      const double x = p[c];
      if (std::isnan(x)) {
        ++nan;
      } else if (std::isinf(x)) {
        ++inf;
      } else if (leaf) {
        min_ = std::min(min_, x);
        max_ = std::max(max_, x);
      }
    }
    if (nan + inf > 0 && violations_.size() < maxViolations_) {
      std::string what;
      if (nan) what += std::to_string(nan) + " NaN";
      if (inf) what += std::string(nan ? " and " : "") + std::to_string(inf) + " Inf";
      violations_.push_back(makeViolation(h_, b, "nonfinite",
                                          "variable '" + name_ + "' has " + what +
                                              " value(s) (use --nonfinite=zero|clamp to repair)"));
    }
  }
}

std::vector<Violation> findNonFinite(const Hierarchy& h, std::size_t maxViolations) {
  std::vector<Violation> out;
  const std::int64_t cells = h.cellsPerBlock();
  for (const Variable& v : h.variables) {
    if (v.data.size() != h.blocks.size() * static_cast<std::size_t>(cells)) continue;
    if (out.size() >= maxViolations) break;
    FieldScan scan(h, v.name, maxViolations - out.size());
    scan.add(0, static_cast<int>(h.blocks.size()), v.data.data());
    for (Violation& x : scan.violations()) out.push_back(std::move(x));
  }
  return out;
}

void restrictBlock(const Hierarchy& h, const Block& p, const float* const* children, float* dst) {
  const Index3 n = h.blockCells;
  const int nc = h.childCount();
  const int sx = 2, sy = h.dims >= 2 ? 2 : 1, sz = h.dims >= 3 ? 2 : 1;
  const float weight = 1.0f / static_cast<float>(nc);
  for (std::int64_t k = 0; k < n.k; ++k)
    for (std::int64_t j = 0; j < n.j; ++j)
      for (std::int64_t i = 0; i < n.i; ++i) {
        // Parent cell (i,j,k) covers fine cells (2i..2i+1, ...) of the child in that octant.
        int c = static_cast<int>((i * sx) / n.i) | static_cast<int>(((j * sy) / n.j) << 1) |
                static_cast<int>(((k * sz) / n.k) << 2);
        if (p.children[c] < 0) continue;
        const float* src = children[c];
        double sum = 0;
        for (int dz = 0; dz < sz; ++dz)
          for (int dy = 0; dy < sy; ++dy)
            for (int dx = 0; dx < sx; ++dx) {
              std::int64_t fi = (i * sx) % n.i + dx, fj = (j * sy) % n.j + dy,
                           fk = (k * sz) % n.k + dz;
              sum += src[(fk * n.j + fj) * n.i + fi];
            }
        dst[(k * n.j + j) * n.i + i] = static_cast<float>(sum * weight);
      }
}

void restrictToParents(Hierarchy& h) {
  const std::int64_t cells = h.cellsPerBlock();
  const int nc = h.childCount();
  for (int l = h.levelCount() - 2; l >= 0; --l) {
    for (Block& p : h.blocks) {
      if (p.level != l || p.leaf) continue;
      for (Variable& v : h.variables) {
        const float* children[8] = {};
        for (int c = 0; c < nc; ++c) {
          if (p.children[c] >= 0) children[c] = v.data.data() + p.children[c] * cells;
        }
        restrictBlock(h, p, children, v.data.data() + (&p - h.blocks.data()) * cells);
      }
    }
  }
}

void leafRange(const Hierarchy& h, const Variable& v, double* lo, double* hi) {
  FieldScan scan(h, v.name, 0);
  scan.add(0, static_cast<int>(h.blocks.size()), v.data.data());
  *lo = scan.min();
  *hi = scan.max();
}

}  // namespace amrcast
