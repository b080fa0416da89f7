// Cell → vertex conversion; see vertex_field.h and docs/conversion.md.
#include "convert/vertex_field.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <memory>

#include "common/error.h"
#include "common/thread_limit.h"

namespace amrcast::convert {
namespace {

struct Converter {
  const Hierarchy& h;
  const float* const* blockCellData;  // per block: its cells, or null where none are read
  float* const* bricks;               // per block: its vertex brick, or null where none is needed
  Index3 verts;                       // of a brick
  VertexMode mode;
  Index3 n;  // cells per block edge

  // Number of level-ℓ cells along each axis of the whole domain.
  Index3 levelCells(int level) const {
    Index3 c = h.levelBlocks(level);
    for (int a = 0; a < 3; ++a) c[a] *= n[a];
    return c;
  }

  Vec3 cellCenter(int level, Index3 c) const {
    const Vec3 dx = h.cellSize(level);
    return {h.domain.lo.x + (c.i + 0.5) * dx.x, h.domain.lo.y + (c.j + 0.5) * dx.y,
            h.domain.lo.z + (c.k + 0.5) * dx.z};
  }

  // The same-level blocks around the block being converted (offsets −1..1 per axis), so that
  // most cell lookups need no hash probe.
  struct Around {
    int level = -1;
    Index3 coord;
    int block[27];
  };
  // Per task, not thread_local: in a shared library every thread_local access is a call to
  // __tls_get_addr, 12% of the vertex pass (perf).
  mutable Around around;

  // The block being converted: its level-ℓ cells and a halo of one cell around them, indexed
  // by local cell (i, j, k) in [-1, n] per axis (x fastest). Whether a level-ℓ block holds a
  // cell comes from `around`, with no lookup; its value is cellValue()'s, taken once and only
  // when a stencil asks (a missing cell's value is a coarse reconstruction). The same numbers
  // as calling cellValue() each time, computed once per cell instead of once per use.
  struct Padded {
    Index3 origin;  // level-ℓ cell index of local (0, 0, 0)
    Index3 dim;     // n + 2 per axis (1 along a 2D block's z)
    std::vector<double> value;
    std::vector<std::uint8_t> state;  // 0 outside the domain, 1 held, 2 missing; +4 once valued
  };
  mutable Padded pad;

  std::int64_t padIndex(Index3 c) const {
    const std::int64_t i = c.i - pad.origin.i + 1, j = c.j - pad.origin.j + 1,
                       k = h.dims == 3 ? c.k - pad.origin.k + 1 : 0;
    if (i < 0 || j < 0 || k < 0 || i >= pad.dim.i || j >= pad.dim.j || k >= pad.dim.k) return -1;
    return (k * pad.dim.j + j) * pad.dim.i + i;
  }

  void fillPadded(int b, const Index3& cells) const {
    const Block& blk = h.blocks[b];
    for (int a = 0; a < 3; ++a) {
      pad.origin[a] = blk.coord[a] * n[a];
      pad.dim[a] = a < h.dims ? n[a] + 2 : 1;
    }
    const std::size_t size = static_cast<std::size_t>(pad.dim.i * pad.dim.j * pad.dim.k);
    pad.value.assign(size, 0.0);
    pad.state.assign(size, 0);
    const std::int64_t k0 = h.dims == 3 ? -1 : 0, k1 = h.dims == 3 ? n.k : 0;
    // Row by row: along a row the holder changes only at its two ends, so the row's middle is
    // one run of a holder's cells.
    std::size_t at = 0;
    for (std::int64_t k = k0; k <= k1; ++k)
      for (std::int64_t j = -1; j <= n.j; ++j, at += static_cast<std::size_t>(pad.dim.i)) {
        const Index3 row{0, j, k};
        bool inside = true;
        int d = 0;
        Index3 wrapped;
        for (int a = 1; a < 3; ++a) {
          const std::int64_t c = pad.origin[a] + row[a];
          inside = inside && c >= 0 && c < cells[a];
          const int side = row[a] < 0 ? -1 : row[a] >= n[a] ? 1 : 0;
          d += (side + 1) * (a == 1 ? 3 : 9);
          wrapped[a] = row[a] - side * n[a];
        }
        if (!inside) continue;
        for (int side = -1; side <= 1; ++side) {
          const std::int64_t first = side < 0 ? -1 : side == 0 ? 0 : n.i;
          const std::int64_t count = side == 0 ? n.i : 1;
          const std::int64_t c = pad.origin.i + first;
          if (c < 0 || c >= cells.i) continue;  // a run at either end is one cell
          const int dd = d + side + 1;
          const int holder = dd == 13 ? b : around.block[dd];
          std::uint8_t* state = pad.state.data() + at + static_cast<std::size_t>(first + 1);
          if (holder < 0) {
            std::fill_n(state, count, std::uint8_t{2});
            continue;
          }
          std::fill_n(state, count, std::uint8_t{1 | 4});
          wrapped.i = first - side * n.i;
          double* value = pad.value.data() + at + static_cast<std::size_t>(first + 1);
          assert(blockCellData[holder] &&
                 "vertexDependencies() lists every block whose cells are read");
          const float* src =
              blockCellData[holder] + (wrapped.k * n.j + wrapped.j) * n.i + wrapped.i;
          for (std::int64_t i = 0; i < count; ++i) value[i] = src[i];
        }
      }
  }

  // Whether a level-ℓ block holds cell c (inside the domain).
  bool held(int level, Index3 c) const {
    const std::int64_t at = padIndex(c);
    if (at < 0) {
      Index3 local;
      return blockOfCell(level, c, &local) >= 0;
    }
    return (pad.state[at] & 3) == 1;
  }

  // cellValue(level, c), from the padded block when it lies there.
  double cell(int level, Index3 c) const {
    const std::int64_t at = padIndex(c);
    if (at < 0) return cellValue(level, c);
    if (!(pad.state[at] & 4)) {
      pad.value[at] = cellValue(level, c);
      pad.state[at] |= 4;
    }
    return pad.value[at];
  }

  void setAround(int level, Index3 coord) const {
    around.level = level;
    around.coord = coord;
    for (int d = 0; d < 27; ++d) {
      around.block[d] = h.find(level, coord + Index3{d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1});
    }
  }

  // The level-ℓ block holding level-ℓ cell c, or -1 (the mesh is coarser there).
  int blockOfCell(int level, Index3 c, Index3* local) const {
    Index3 b;
    for (int a = 0; a < 3; ++a) {
      b[a] = c[a] / n[a];
      (*local)[a] = c[a] % n[a];
    }
    if (level == around.level) {
      const std::int64_t di = b.i - around.coord.i, dj = b.j - around.coord.j,
                         dk = b.k - around.coord.k;
      if (di >= -1 && di <= 1 && dj >= -1 && dj <= 1 && dk >= -1 && dk <= 1) {
        return around.block[(dk + 1) * 9 + (dj + 1) * 3 + di + 1];
      }
    }
    return h.find(level, b);
  }

  // The coarser leaf covering level-ℓ cell c, and the index of the coarse cell holding it.
  int coarserCover(int level, Index3 c, Index3* coarseCell) const {
    for (int l = level - 1; l >= 0; --l) {
      Index3 cl;
      for (int a = 0; a < 3; ++a) cl[a] = c[a] >> (level - l);
      Index3 local;
      const int f = blockOfCell(l, cl, &local);
      if (f >= 0) {
        *coarseCell = local;
        return f;
      }
    }
    return -1;
  }

  double cellData(int block, Index3 local) const {
    assert(blockCellData[block] && "vertexDependencies() lists every block whose cells are read");
    return blockCellData[block][(local.k * n.j + local.j) * n.i + local.i];
  }

  // Value standing for level-ℓ cell c: its own, or where the mesh is coarser, the coarse cell's
  // value (average mode, as DESIGN §4 states) or the coarse reconstruction at the cell centre
  // (conforming mode, exact for linear fields).
  double cellValue(int level, Index3 c) const {
    Index3 local;
    const int b = blockOfCell(level, c, &local);
    if (b >= 0) return cellData(b, local);
    Index3 coarse;
    const int f = coarserCover(level, c, &coarse);
    assert(f >= 0 && "a valid hierarchy covers every cell");
    if (mode == VertexMode::kAverage) return cellData(f, coarse);
    return interpolateBrick(h, bricks[f], verts, f, cellCenter(level, c));
  }

  // Vertex at level-ℓ lattice index v from its incident cells, one axis at a time (the first
  // `dims` axes: a 2D vertex has four incident cells in its layer). An interior
  // axis weighs cells v−1 and v by ½. On the domain boundary, average mode takes the inside
  // cell (DESIGN §4's plain mean), conforming mode extrapolates from the inside cells:
  // s0 + ½·minmod(s0 − s1, s1 − s2), exact for linear data (both slopes agree) and, at a jump
  // next to the boundary, no steeper than the gentler slope, so that overshoots stay small.
  // Applied axis by axis it is exact for (multi)linear fields at faces, edges and corners.
  double axisStencil(int level, int axis, Index3 v, Index3 c, const Index3& cells) const {
    if (axis < 0) return cell(level, c);
    auto at = [&](std::int64_t i) {
      c[axis] = i;
      return axisStencil(level, axis - 1, v, c, cells);
    };
    const std::int64_t va = v[axis], na = cells[axis];
    if (va > 0 && va < na) return 0.5 * (at(va - 1) + at(va));
    const bool low = va == 0;
    const std::int64_t step = low ? 1 : -1, first = low ? 0 : na - 1;
    const double s0 = at(first);
    if (mode == VertexMode::kAverage) return s0;
    const double s1 = at(first + step);
    const double d0 = s0 - s1;
    if (na < 3) return s0 + 0.5 * d0;
    const double d1 = s1 - at(first + 2 * step);
    const double limited = (d0 > 0) != (d1 > 0) || d0 == 0 || d1 == 0
                               ? 0.0
                               : (std::fabs(d0) < std::fabs(d1) ? d0 : d1);
    return s0 + 0.5 * limited;
  }

  // axisStencil() for a vertex inside the domain on every axis, without the recursion: the same
  // halvings in the same order (z outermost), so the same bits. NaN for a vertex on the domain
  // boundary, or when the result is not positive (vertexValue's fallback decides).
  double interiorStencil(int level, Index3 v, const Index3& cells) const {
    for (int a = 0; a < h.dims; ++a)
      if (v[a] <= 0 || v[a] >= cells[a]) return std::numeric_limits<double>::quiet_NaN();
    auto x = [&](std::int64_t j, std::int64_t k) {
      return 0.5 * (cell(level, {v.i - 1, j, k}) + cell(level, {v.i, j, k}));
    };
    auto y = [&](std::int64_t k) { return 0.5 * (x(v.j - 1, k) + x(v.j, k)); };
    const double value = h.dims == 3 ? 0.5 * (y(v.k - 1) + y(v.k)) : y(v.k);
    return mode == VertexMode::kAverage || value > 0 ? value
                                                     : std::numeric_limits<double>::quiet_NaN();
  }

  double vertexValue(int level, Index3 v, const Index3& cells) const {
    const double value = axisStencil(level, h.dims - 1, v, v, cells);
    if (mode == VertexMode::kAverage || value > 0) return value;
    // Extrapolation must not invent a sign that a positive quantity (density, pressure) never
    // has: fall back to the mean of the touching cells.
    double mean = 0;
    int terms = 0;
    bool positive = true;
    for (int s = 0; s < corners(); ++s) {
      const Index3 c = incidentCell(v, s);
      bool inside = true;
      for (int a = 0; a < 3; ++a) inside = inside && c[a] >= 0 && c[a] < cells[a];
      if (!inside) continue;
      const double x = cell(level, c);
      positive = positive && x > 0;
      mean += x;
      ++terms;
    }
    return positive && terms > 0 ? mean / terms : value;
  }

  // Cells incident to a vertex: 2^dims (a 2D vertex's cells lie in its layer, k = 0).
  int corners() const { return 1 << h.dims; }
  // Incident cell s < corners() of vertex v: bit a of s picks the cell above (1) or below (0)
  // it along axis a.
  Index3 incidentCell(Index3 v, int s) const {
    for (int a = 0; a < h.dims; ++a) v[a] -= (s >> a) & 1 ? 0 : 1;
    return v;
  }

  void convertBlock(int b) {
    const Block& blk = h.blocks[b];
    const int level = blk.level;
    setAround(level, blk.coord);
    const Index3 cells = levelCells(level);
    fillPadded(b, cells);
    const Vec3 dx = h.cellSize(level);
    float* brick = bricks[b];
    const bool flat = h.dims == 2;
    // Pad offsets of a vertex's incident cells: cell s of vertex (i, j, k) is pad cell
    // (i, j, k) + the bits of s, the pad's origin being local cell (−1, −1, −1).
    std::int64_t off[8];
    std::int64_t cellOff[8];  // the same in the block's own cells
    for (int s = 0; s < corners(); ++s) {
      off[s] = (s & 1) + ((s >> 1) & 1) * pad.dim.i + ((s >> 2) & 1) * pad.dim.i * pad.dim.j;
      cellOff[s] = (s & 1) + ((s >> 1) & 1) * n.i + ((s >> 2) & 1) * n.i * n.j;
    }
    for (std::int64_t k = 0; k < verts.k; ++k)
      for (std::int64_t j = 0; j <= n.j; ++j)
        for (std::int64_t i = 0; i <= n.i; ++i) {
          const Index3 v{blk.coord.i * n.i + i, blk.coord.j * n.j + j, blk.coord.k * n.k + k};
          const bool boundary =
              i == 0 || j == 0 || i == n.i || j == n.j || (!flat && (k == 0 || k == n.k));
          if (boundary) {
            // The common case, straight from the padded block: every incident cell held at
            // this level (so no coarser surface) and the vertex inside the domain. The same
            // halvings as interiorStencil(), in the same order: the same bits.
            const std::int64_t base = (k * pad.dim.j + j) * pad.dim.i + i;
            bool held = true;
            for (int s = 0; s < corners(); ++s) held = held && (pad.state[base + off[s]] & 3) == 1;
            bool inside = true;
            for (int a = 0; a < h.dims; ++a) inside = inside && v[a] > 0 && v[a] < cells[a];
            if (held && inside) {
              const double* p = pad.value.data() + base;
              auto x = [&](int s) { return 0.5 * (p[off[s]] + p[off[s + 1]]); };
              const double y0 = 0.5 * (x(0) + x(2));
              const double value = flat ? y0 : 0.5 * (y0 + 0.5 * (x(4) + x(6)));
              if (mode == VertexMode::kAverage || value > 0) {
                brick[(k * verts.j + j) * verts.i + i] = static_cast<float>(value);
                continue;
              }
            }
          }
          double value = std::numeric_limits<double>::quiet_NaN();
          if (boundary && mode == VertexMode::kConforming && level > 0) {
            // On a coarser leaf's surface: take that leaf's interpolant (crack-free).
            for (int s = 0; s < corners() && std::isnan(value); ++s) {
              const Index3 c = incidentCell(v, s);
              bool inside = true;
              for (int a = 0; a < 3; ++a) inside = inside && c[a] >= 0 && c[a] < cells[a];
              if (!inside) continue;
              if (held(level, c)) continue;
              Index3 coarse;
              const int f = coarserCover(level, c, &coarse);
              if (f < 0) continue;
              const Vec3 p{h.domain.lo.x + v.i * dx.x, h.domain.lo.y + v.j * dx.y,
                           h.domain.lo.z + v.k * dx.z};
              value = interpolateBrick(h, bricks[f], verts, f, p);
            }
          }
          if (std::isnan(value) && !boundary) {
            // All incident cells are this block's own: cell s is the lowest one + cellOff[s].
            const float* d = blockCellData[b] + ((flat ? k : k - 1) * n.j + j - 1) * n.i + i - 1;
            double sum = 0;
            for (int s = 0; s < corners(); ++s) sum += d[cellOff[s]];
            value = sum / corners();
          }
          if (std::isnan(value)) value = interiorStencil(level, v, cells);
          if (std::isnan(value)) value = vertexValue(level, v, cells);
          brick[(k * verts.j + j) * verts.i + i] = static_cast<float>(value);
        }
  }
};

}  // namespace

Index3 brickVerts(const Hierarchy& h) {
  return {h.blockCells.i + 1, h.blockCells.j + 1, h.dims == 3 ? h.blockCells.k + 1 : 1};
}

void convertBlocks(const Hierarchy& h, const std::vector<const float*>& cells,
                   const std::vector<float*>& bricks, const std::vector<int>& blocks,
                   const VertexOptions& options) {
  if (h.dims < 2) throw UnsupportedError("cell-to-vertex conversion needs a 2D or 3D dataset");
  Converter conv{h, cells.data(), bricks.data(), brickVerts(h), options.mode, h.blockCells, {}, {}};
  const auto limit = limitThreads(options.threads);
  // Coarse to fine: level ℓ reads only level-ℓ cells and coarser vertex bricks.
  const int nLevels = h.levelCount();
  std::vector<int> level;
  for (int l = 0; l < nLevels; ++l) {
    level.clear();
    for (int b : blocks) {
      if (h.blocks[b].level == l) level.push_back(b);
    }
    // One converter (its neighbourhood and padded block) per task.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, level.size()),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        Converter task = conv;
                        for (std::size_t i = r.begin(); i != r.end(); ++i)
                          task.convertBlock(level[i]);
                      });
  }
}

VertexDependencies vertexDependencies(const Hierarchy& h, const std::vector<int>& blocks) {
  // A block's vertices read the cells of the same-level blocks around it (the padded halo,
  // and at a domain boundary three cells inward from the boundary: two blocks away only when
  // a block has one cell on that axis), and where no same-level block is there, the brick of
  // the coarser leaf covering that place, whose own vertices read the same way.
  Index3 reach{1, 1, 1};
  for (int a = 0; a < h.dims; ++a) reach[a] = h.blockCells[a] < 2 ? 2 : 1;
  if (h.dims == 2) reach.k = 0;
  std::vector<std::uint8_t> convert(h.blocks.size(), 0), read(h.blocks.size(), 0);
  std::vector<int> work(blocks);
  for (int b : blocks) convert[static_cast<std::size_t>(b)] = 1;
  while (!work.empty()) {
    const int b = work.back();
    work.pop_back();
    const Block& blk = h.blocks[b];
    const Index3 lattice = h.levelBlocks(blk.level);
    for (std::int64_t dk = -reach.k; dk <= reach.k; ++dk)
      for (std::int64_t dj = -reach.j; dj <= reach.j; ++dj)
        for (std::int64_t di = -reach.i; di <= reach.i; ++di) {
          const Index3 c = blk.coord + Index3{di, dj, dk};
          bool inside = true;
          for (int a = 0; a < 3; ++a) inside = inside && c[a] >= 0 && c[a] < lattice[a];
          if (!inside) continue;
          const int same = h.find(blk.level, c);
          if (same >= 0) {
            read[static_cast<std::size_t>(same)] = 1;
            continue;
          }
          for (int l = blk.level - 1; l >= 0; --l) {
            Index3 cl;
            for (int a = 0; a < 3; ++a) cl[a] = c[a] >> (blk.level - l);
            const int f = h.find(l, cl);
            if (f < 0) continue;
            if (!convert[static_cast<std::size_t>(f)]) {
              convert[static_cast<std::size_t>(f)] = 1;
              work.push_back(f);
            }
            break;
          }
        }
  }
  VertexDependencies d;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    if (convert[b]) d.convert.push_back(static_cast<int>(b));
    if (convert[b] || read[b]) d.cells.push_back(static_cast<int>(b));
  }
  return d;
}

VertexField computeVertexField(const Hierarchy& h, const Variable& v,
                               const VertexOptions& options) {
  if (h.dims < 2) throw UnsupportedError("cell-to-vertex conversion needs a 2D or 3D dataset");
  if (v.data.size() != h.blocks.size() * static_cast<std::size_t>(h.cellsPerBlock())) {
    throw Error("variable '" + v.name + "' is not loaded for every block");
  }
  VertexField out;
  out.verts = brickVerts(h);
  out.data.resize(h.blocks.size() * out.perBlock());  // every brick is written in full below
  const std::size_t nb = h.blocks.size();
  std::vector<const float*> cells(nb);
  std::vector<float*> bricks(nb);
  std::vector<int> all(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    cells[b] = v.data.data() + b * static_cast<std::size_t>(h.cellsPerBlock());
    bricks[b] = out.data.data() + b * static_cast<std::size_t>(out.perBlock());
    all[b] = static_cast<int>(b);
  }
  convertBlocks(h, cells, bricks, all, options);
  // The range in parallel: TBB joins partial results left to right, so each bound is the first
  // one met, as in a serial loop (the same signed zero).
  const auto limit = limitThreads(options.threads);
  using Range = std::pair<float, float>;
  const float inf = std::numeric_limits<float>::infinity();
  const Range r = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, out.data.size(), std::size_t{1} << 16), Range{inf, -inf},
      [&out](const tbb::blocked_range<std::size_t>& part, Range m) {
        for (std::size_t i = part.begin(); i != part.end(); ++i) {
          m.first = std::min(m.first, out.data[i]);
          m.second = std::max(m.second, out.data[i]);
        }
        return m;
      },
      [](Range a, Range b) {
        return Range{std::min(a.first, b.first), std::max(a.second, b.second)};
      });
  out.min = r.first;
  out.max = r.second;
  if (out.data.empty()) out.min = out.max = 0;
  return out;
}

int findBlock(const Hierarchy& h, Vec3 p, int maxLevel) {
  Index3 root;
  const Vec3 e = h.blockExtent(0);
  for (int a = 0; a < 3; ++a) {
    if (!(p[a] >= h.domain.lo[a] && p[a] <= h.domain.hi[a])) return -1;
    const double u = (p[a] - h.domain.lo[a]) / e[a];
    root[a] = std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(u)), h.rootBlocks[a] - 1);
  }
  int b = h.find(0, root);
  while (b >= 0 && !h.blocks[b].leaf && h.blocks[b].level < maxLevel) {
    const Box3 box = h.blockBox(h.blocks[b]);
    const Vec3 c = box.center();
    int slot = 0;
    for (int a = 0; a < h.dims; ++a) slot |= (p[a] >= c[a] ? 1 : 0) << a;
    const int child = h.blocks[b].children[slot];
    if (child < 0) break;
    b = child;
  }
  return b;
}

int findLeaf(const Hierarchy& h, Vec3 p) {
  return findBlock(h, p, std::numeric_limits<int>::max());
}

double interpolateBlock(const Hierarchy& h, const VertexField& f, int block, Vec3 p) {
  return interpolateBrick(h, f.brick(block), f.verts, block, p);
}

double interpolateBrick(const Hierarchy& h, const float* brick, Index3 verts, int block, Vec3 p) {
  const Block& blk = h.blocks[block];
  const Vec3 dx = h.cellSize(blk.level);
  const Vec3 e = h.blockExtent(blk.level);
  std::int64_t idx[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double lo = h.domain.lo[a] + static_cast<double>(blk.coord[a]) * e[a];
    const std::int64_t cells = verts[a] - 1;
    if (cells == 0) {  // a 2D brick's one layer
      idx[a] = 0;
      t[a] = 0;
      continue;
    }
    double u = (p[a] - lo) / dx[a];
    u = std::min(std::max(u, 0.0), static_cast<double>(cells));
    std::int64_t i = std::min<std::int64_t>(static_cast<std::int64_t>(u), cells - 1);
    idx[a] = i;
    t[a] = u - static_cast<double>(i);
  }
  return trilinear(brick, verts, idx, t);
}

double sampleField(const Hierarchy& h, const VertexField& f, Vec3 p) {
  const int b = findLeaf(h, p);
  if (b < 0) return std::numeric_limits<double>::quiet_NaN();
  return interpolateBlock(h, f, b, p);
}

}  // namespace amrcast::convert
