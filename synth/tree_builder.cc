// Balanced refinement and field sampling for synthetic trees; see tree_builder.h.
#include "synth/tree_builder.h"

#include <cassert>
#include <queue>

namespace amrcast::synth {
namespace {

bool inside(Index3 c, Index3 n) {
  return c.i >= 0 && c.j >= 0 && c.k >= 0 && c.i < n.i && c.j < n.j && c.k < n.k;
}

// The finest existing block at or above `level` covering level-`level` lattice position c.
int cover(const Hierarchy& h, int level, Index3 c) {
  for (int l = level; l >= 0; --l) {
    Index3 cl = c;
    for (int a = 0; a < h.dims; ++a) cl[a] >>= (level - l);
    const int f = h.find(l, cl);
    if (f >= 0) return f;
  }
  return -1;
}

void split(Hierarchy& h, int b) {
  h.split(b);
}

}  // namespace

Hierarchy makeRoots(int dims, Box3 domain, Index3 rootBlocks, Index3 blockCells) {
  Hierarchy h;
  h.dims = dims;
  h.domain = domain;
  h.rootBlocks = rootBlocks;
  h.blockCells = blockCells;
  for (std::int64_t k = 0; k < rootBlocks.k; ++k)
    for (std::int64_t j = 0; j < rootBlocks.j; ++j)
      for (std::int64_t i = 0; i < rootBlocks.i; ++i) {
        Block b;
        b.coord = {i, j, k};
        h.blocks.push_back(b);
      }
  h.link();
  return h;
}

int refineBalanced(Hierarchy& h, int b) {
  int splits = 0;
  const int level = h.blocks[b].level;
  const Index3 n = h.levelBlocks(level);
  const int ry = h.dims >= 2 ? 1 : 0, rz = h.dims >= 3 ? 1 : 0;
  for (int dz = -rz; dz <= rz; ++dz)
    for (int dy = -ry; dy <= ry; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const Index3 c = h.blocks[b].coord + Index3{dx, dy, dz};
        if ((dx == 0 && dy == 0 && dz == 0) || !inside(c, n)) continue;
        // After b splits, its children (level+1) need neighbours of level >= level.
        for (int f = cover(h, level, c); f >= 0 && h.blocks[f].level < level;
             f = cover(h, level, c)) {
          splits += refineBalanced(h, f);
        }
      }
  split(h, b);
  return splits + 1;
}

int refineCost(const Hierarchy& h, int b) {
  Hierarchy copy = h;  // the lookup is copied with it
  return refineBalanced(copy, b);
}

int refineByPriority(Hierarchy& h, const Priority& priority, int maxLevels,
                     std::int64_t maxBlocks) {
  int total = 0;
  const std::int64_t perSplit = h.childCount();
  std::vector<bool> rejected;
  int consecutiveRejections = 0;
  while (true) {
    rejected.resize(h.blocks.size(), false);
    int best = -1;
    double bestScore = -1;
    for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
      const Block& blk = h.blocks[b];
      if (!blk.leaf || blk.level + 1 >= maxLevels || rejected[b]) continue;
      const double p = priority(h, b);
      if (p >= 0 && p > bestScore) {
        bestScore = p;
        best = b;
      }
    }
    if (best < 0) break;
    // Near the budget every candidate costs a trial split: stop when not even one split fits,
    // or after many candidates in a row did not fit, so that large trees stay cheap to build.
    const std::int64_t room = maxBlocks - static_cast<std::int64_t>(h.blocks.size());
    if (room < perSplit || consecutiveRejections > 64) break;
    const std::int64_t cost = refineCost(h, best);
    if (cost * perSplit > room) {
      rejected[best] = true;
      ++consecutiveRejections;
      continue;
    }
    consecutiveRejections = 0;
    total += refineBalanced(h, best);
  }
  return total;
}

void sortDepthFirst(Hierarchy& h) {
  std::vector<int> order;
  order.reserve(h.blocks.size());
  std::vector<int> roots;
  for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
    if (h.blocks[b].level == 0) roots.push_back(b);
  }
  std::sort(roots.begin(), roots.end(), [&](int x, int y) {
    const Index3 a = h.blocks[x].coord, c = h.blocks[y].coord;
    return std::tie(a.k, a.j, a.i) < std::tie(c.k, c.j, c.i);
  });
  std::vector<int> stack;
  for (int r : roots) {
    stack.push_back(r);
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      order.push_back(b);
      for (int c = h.childCount() - 1; c >= 0; --c) {
        if (h.blocks[b].children[c] >= 0) stack.push_back(h.blocks[b].children[c]);
      }
    }
  }
  assert(order.size() == h.blocks.size());
  std::vector<Block> blocks;
  blocks.reserve(order.size());
  for (int b : order) blocks.push_back(h.blocks[b]);
  const std::int64_t cells = h.cellsPerBlock();
  for (Variable& v : h.variables) {
    if (v.data.empty()) continue;
    FloatBuffer d(v.data.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      std::copy_n(v.data.begin() + order[i] * cells, cells, d.begin() + i * cells);
    }
    v.data = std::move(d);
  }
  h.blocks = std::move(blocks);
  h.link();
}

void addField(Hierarchy& h, const std::string& name, const Field& f) {
  const std::int64_t cells = h.cellsPerBlock();
  Variable v{name, FloatBuffer(h.blocks.size() * cells)};
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    const Box3 box = h.blockBox(h.blocks[b]);
    const Vec3 dx = h.cellSize(h.blocks[b].level);
    float* out = v.data.data() + b * cells;
    for (std::int64_t k = 0; k < h.blockCells.k; ++k)
      for (std::int64_t j = 0; j < h.blockCells.j; ++j)
        for (std::int64_t i = 0; i < h.blockCells.i; ++i) {
          const Vec3 p{box.lo.x + (i + 0.5) * dx.x, box.lo.y + (j + 0.5) * dx.y,
                       box.lo.z + (k + 0.5) * dx.z};
          out[(k * h.blockCells.j + j) * h.blockCells.i + i] = static_cast<float>(f(p));
        }
  }
  h.variables.push_back(std::move(v));
  // Parents: average of children, for this variable only.
  std::vector<Variable> others;
  std::swap(others, h.variables);
  h.variables.push_back(std::move(others.back()));
  others.pop_back();
  restrictToParents(h);
  others.push_back(std::move(h.variables.back()));
  h.variables = std::move(others);
}

}  // namespace amrcast::synth
