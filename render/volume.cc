// Loading what a scene requires; see volume.h.
#include "render/volume.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "common/hierarchy.h"
#include "dataset/f32_cache.h"
#include "dataset/float_grids.h"
#include "dataset/manifest.h"
#include "dataset/names.h"

namespace amrcast::render {
namespace {

// Conservative: false only when no ray of the image can meet the box.
bool inView(const Camera& c, const Box3& b) {
  double x0, y0, x1, y1;
  const int front = c.screenBounds(b, &x0, &y0, &x1, &y1);
  if (front == 0) return false;
  if (front < 8) return true;  // straddles the eye plane: keep
  return !(x1 < -1 || y1 < -1 || x0 > c.width + 1 || y0 > c.height + 1);
}

}  // namespace

std::array<Rgba, 256> tableFor(const TransferFunction& tf, const dataset::Quantizer& q) {
  std::array<Rgba, 256> t;
  for (int i = 0; i < 256; ++i) t[i] = tf.evaluate(q.dequantize(static_cast<std::uint8_t>(i)));
  return t;
}

Volume loadVolume(const std::string& folder, const std::string& variable, const LoadOptions& o,
                  const TransferFunction& tf, const Camera& camera, LoadStats* stats) {
  return loadVolume(folder, variable, o, tf, std::vector<Camera>{camera}, stats);
}

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A rank's k-d subdomain of the uniform lattice: its cells and one ghost vertex layer above them.
void takeSubdomain(const dataset::ManifestVariable& mv, const std::string& folder,
                   const LoadOptions& o, const Volume& vol, VolumeBlock* b, LoadStats* st) {
  const Index3 lattice = b->verts;
  const KdPartition& kd = vol.partition;
  const Index3 lo = kd.cellLo[o.rank], hi = kd.cellHi[o.rank];
  b->box = kd.box[o.rank];
  b->verts = {hi.i - lo.i + 1, hi.j - lo.j + 1, hi.k - lo.k + 1};
  for (int a = 0; a < 3; ++a) b->upperClosed[a] = hi[a] == lattice[a] - 1;
  const std::uint64_t sub = static_cast<std::uint64_t>(b->verts.i) * b->verts.j * b->verts.k;
  if (o.data == DataKind::kQ8) {
    b->ownedQ8.resize(sub);
    const std::uint8_t* src = vol.cache->brick(0);
    std::uint8_t* dst = b->ownedQ8.data();
    for (std::int64_t k = 0; k < b->verts.k; ++k)
      for (std::int64_t j = 0; j < b->verts.j; ++j) {
        std::memcpy(dst, src + ((lo.k + k) * lattice.j + lo.j + j) * lattice.i + lo.i,
                    static_cast<std::size_t>(b->verts.i));
        dst += b->verts.i;
      }
    b->q8 = b->ownedQ8.data();
    st->bytesRead = sub;
  } else {
    const auto vdb =
        dataset::openFloatGrids(dataset::inFolder(folder, mv.uniformVdbFile), {mv.name});
    b->values.resize(sub);
    vdb->floatBox(mv.name, lo, b->verts, b->values.data());
    st->bytesRead = sub * 4;
  }
}

// The uniform form as one brick (float data, or a dense cache written before tiling), or under
// mpirun this rank's subdomain of it.
void loadUniformBrick(const dataset::Manifest& m, const dataset::ManifestVariable& mv,
                      const std::string& folder, const LoadOptions& o, Index3 lattice, Volume* vol,
                      LoadStats* st) {
  VolumeBlock b;
  b.box = m.domain;
  b.cell = vol->finestCellSize;
  b.verts = lattice;
  b.level = m.levels - 1;
  b.sampled = b.visible = b.loaded = true;
  b.upperClosed[0] = b.upperClosed[1] = b.upperClosed[2] = true;
  const std::uint64_t n = static_cast<std::uint64_t>(b.verts.i) * b.verts.j * b.verts.k;
  vol->uniformCells = {b.verts.i - 1, b.verts.j - 1, b.verts.k - 1};
  vol->partitionGrid = vol->uniformCells;
  vol->partition = partitionLattice(vol->partitionGrid, vol->domain, o.ranks);
  vol->subdomains = Subdomains::kEqual;
  if (o.ranks > 1) {
    takeSubdomain(mv, folder, o, *vol, &b, st);
  } else if (o.data == DataKind::kQ8) {
    b.q8 = vol->cache->brick(0);
    b.qmin = vol->cache->blocks()[0].qmin;
    b.qmax = vol->cache->blocks()[0].qmax;
    st->bytesRead = n;
  } else {
    const auto vdb =
        dataset::openFloatGrids(dataset::inFolder(folder, mv.uniformVdbFile), {mv.name});
    b.values.resize(n);
    vdb->floatBox(mv.name, {0, 0, 0}, b.verts, b.values.data());
    st->bytesRead = n * 4;
  }
  vol->blocks.push_back(std::move(b));
  vol->roots = {0};
  st->blocks = st->candidates = st->loaded = 1;
}

// Whether a sampled block is shown: some value in its range has opacity under the transfer
// function, and some view sees it. Counts the reason when it is not.
bool shown(const VolumeBlock& b, const Volume& vol, const LoadOptions& o,
           const TransferFunction& tf, const std::array<Rgba, 256>& table,
           const std::vector<Camera>& views, LoadStats* st) {
  if (o.sliceAxis >= 0) {
    const bool cut = cutsPlane(b, o.sliceAxis, o.sliceValue);
    if (!cut) ++st->culledView;
    return cut;
  }
  if (!o.cull) return true;
  float opacity = 0;
  if (o.data == DataKind::kQ8) {
    for (int q = b.qmin; q <= b.qmax; ++q) opacity = std::max(opacity, table[q].a);
  } else {
    // Float values lie within half a step of the quantized range.
    const double lo =
        vol.quantizer.dequantize(static_cast<std::uint8_t>(b.qmin > 0 ? b.qmin - 1 : 0));
    const double hi =
        vol.quantizer.dequantize(static_cast<std::uint8_t>(b.qmax < 255 ? b.qmax + 1 : 255));
    opacity = tf.maxOpacity(lo, hi);
  }
  if (!(opacity > 0)) {
    ++st->culledOpacity;
    return false;
  }
  if (std::none_of(views.begin(), views.end(), [&](const Camera& c) { return inView(c, b.box); })) {
    ++st->culledView;
    return false;
  }
  return true;
}

// The block tree of the .q8 table: boxes, links down to the level cap, what rays sample, and
// what is visible. Returns the linked hierarchy (no fields).
Hierarchy placeBlocks(const dataset::Manifest& m, const std::string& q8Path, const LoadOptions& o,
                      const TransferFunction& tf, const std::vector<Camera>& views, int cap,
                      Volume* vol, std::vector<bool>* visible, LoadStats* st) {
  const dataset::Q8File& q8 = *vol->cache;
  Hierarchy h;
  h.dims = m.dims;
  h.domain = m.domain;
  h.rootBlocks = m.rootBlocks;
  h.blockCells = m.blockSize;
  for (const dataset::Q8Block& e : q8.blocks()) {
    Block b;
    b.level = e.level;
    b.coord = e.coord;
    b.leaf = e.leaf;
    h.blocks.push_back(b);
  }
  if (!h.link().empty()) throw FormatError(q8Path + ": duplicate blocks in the table");
  const std::array<Rgba, 256> table = tableFor(tf, vol->quantizer);
  st->blocks = static_cast<std::int64_t>(h.blocks.size());
  vol->blocks.resize(h.blocks.size());
  visible->assign(h.blocks.size(), false);
  for (std::size_t i = 0; i < h.blocks.size(); ++i) {
    const Block& hb = h.blocks[i];
    VolumeBlock& b = vol->blocks[i];
    b.box = h.blockBox(hb);
    b.cell = h.cellSize(hb.level);
    b.verts = q8.header().brickVerts;
    b.level = hb.level;
    for (int a = 0; a < 3; ++a) b.upperClosed[a] = hb.coord[a] + 1 == h.levelBlocks(hb.level)[a];
    if (hb.level < cap) b.children = hb.children;
    b.qmin = q8.blocks()[i].qmin;
    b.qmax = q8.blocks()[i].qmax;
    if (hb.level == 0) vol->roots.push_back(static_cast<int>(i));
    if (hb.level > cap) {
      ++st->belowCap;
      continue;
    }
    b.sampled = hb.leaf || hb.level == cap;
    if (!b.sampled) continue;
    ++st->candidates;
    (*visible)[i] = shown(b, *vol, o, tf, table, views, st);
  }
  return h;
}

// The structure was checked when the cache was mapped; the bricks a rank reads are checked
// against their stored range here, so that a damaged brick is named, not rendered.
// The range of n bytes, vectorized (GCC does not vectorize at -O2; a uniform tile is 275 KiB and
// the scalar loop took a quarter of a uniform-form render).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("tree-vectorize")))
#endif
void byteRange(const std::uint8_t* p, std::uint64_t n, std::uint8_t* lo, std::uint8_t* hi) {
  std::uint8_t a = 255, b = 0;
  for (std::uint64_t j = 0; j < n; ++j) {
    a = p[j] < a ? p[j] : a;
    b = p[j] > b ? p[j] : b;
  }
  *lo = a, *hi = b;
}

void checkBrick(const VolumeBlock& b, std::uint64_t n, const std::string& q8Path, std::size_t i) {
  std::uint8_t lo, hi;
  byteRange(b.q8, n, &lo, &hi);
  if (lo != b.qmin || hi != b.qmax) {
    throw FormatError(q8Path + ": block " + std::to_string(i + 1) +
                      ": brick bytes disagree with its stored min/max (the file is damaged)");
  }
}

// The uniform form from a tiled cache (formats.md): every tile a block of the finest level,
// culled like the adaptive form's blocks (empty-space skipping); under mpirun the tiles of this
// rank's k-d subdomain of the tile grid.
void loadUniformTiles(const dataset::Manifest& m, const std::string& q8Path, const LoadOptions& o,
                      const TransferFunction& tf, const std::vector<Camera>& views, Volume* vol,
                      LoadStats* st) {
  const dataset::Q8File& q8 = *vol->cache;
  const dataset::Q8Header& hd = q8.header();
  const Index3 tiles = hd.rootBlocks, tile = hd.blockCells;
  vol->uniformCells = {tiles.i * tile.i, tiles.j * tile.j, tiles.k * tile.k};
  vol->partitionGrid = tiles;
  const std::int64_t count = tiles.i * tiles.j * tiles.k;
  if (o.ranks > count) {
    throw UsageError(q8Path + ": the uniform mesh has " + std::to_string(count) +
                     " tiles, fewer than the " + std::to_string(o.ranks) + " ranks");
  }
  const std::array<Rgba, 256> table = tableFor(tf, vol->quantizer);
  const std::uint64_t n =
      static_cast<std::uint64_t>(hd.brickVerts.i) * hd.brickVerts.j * hd.brickVerts.k;
  st->blocks = st->candidates = count;
  vol->blocks.resize(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < vol->blocks.size(); ++i) {
    const dataset::Q8Block& e = q8.blocks()[i];
    VolumeBlock& b = vol->blocks[i];
    b.cell = vol->finestCellSize;
    b.verts = hd.brickVerts;
    b.coord = e.coord;
    b.level = m.levels - 1;
    for (int a = 0; a < 3; ++a) {
      const bool last = e.coord[a] + 1 == tiles[a];
      b.box.lo[a] = m.domain.lo[a] + static_cast<double>(e.coord[a] * tile[a]) * b.cell[a];
      b.box.hi[a] =
          last ? m.domain.hi[a]
               : m.domain.lo[a] + static_cast<double>((e.coord[a] + 1) * tile[a]) * b.cell[a];
      b.upperClosed[a] = last;
    }
    b.qmin = e.qmin;
    b.qmax = e.qmax;
    b.sampled = true;
    vol->roots.push_back(static_cast<int>(i));
    b.visible = shown(b, *vol, o, tf, table, views, st);
  }
  // Under mpirun the k-d subdomains balance the tiles shown (unless asked for equal cells): an
  // empty half of the domain costs nothing to render (on the bow shock, equal halves gave one
  // rank 196 tiles, the other 16).
  std::vector<double> shownTiles;
  if (o.ranks > 1 && o.subdomains == Subdomains::kBalanced) {
    shownTiles.assign(static_cast<std::size_t>(count), 0.0);
    for (const VolumeBlock& b : vol->blocks) {
      if (b.visible)
        shownTiles[static_cast<std::size_t>((b.coord.k * tiles.j + b.coord.j) * tiles.i +
                                            b.coord.i)] = 1;
    }
  }
  vol->partition = partitionLattice(tiles, m.domain, o.ranks, shownTiles);
  vol->subdomains = o.subdomains;
  const KdPartition& kd = vol->partition;
  for (std::size_t i = 0; i < vol->blocks.size(); ++i) {
    VolumeBlock& b = vol->blocks[i];
    if (!b.visible) continue;
    const dataset::Q8Block& e = q8.blocks()[i];
    if (o.ranks > 1) {
      const Index3 lo = kd.cellLo[o.rank], hi = kd.cellHi[o.rank];
      bool mine = true;
      for (int a = 0; a < 3; ++a) mine = mine && e.coord[a] >= lo[a] && e.coord[a] < hi[a];
      if (!mine) {
        ++st->otherRanks;
        continue;
      }
    }
    b.loaded = true;
    ++st->loaded;
    b.q8 = q8.brick(i);
    st->bytesRead += n;
    checkBrick(b, n, q8Path, i);
  }
}

// The uniform form: tiles of an 8-bit cache, or one brick.
void loadUniform(const dataset::Manifest& m, const dataset::ManifestVariable& mv,
                 const std::string& folder, const LoadOptions& o, const TransferFunction& tf,
                 const std::vector<Camera>& views, Volume* vol, LoadStats* st) {
  if (mv.uniformQ8File.empty() || (o.data == DataKind::kFloat && mv.uniformVdbFile.empty())) {
    throw UsageError(folder + ": no uniform mesh of '" + mv.name + "' (convert with --uniform" +
                     std::string(o.data == DataKind::kFloat ? "-vdb" : "") + ")");
  }
  const std::string q8Path = dataset::inFolder(folder, mv.uniformQ8File);
  vol->cache = std::make_shared<dataset::Q8File>(q8Path, dataset::Q8File::Verify::kStructure);
  vol->quantizer = vol->cache->header().quantizer;
  const dataset::Q8Header& hd = vol->cache->header();
  if (hd.dense) {
    loadUniformBrick(m, mv, folder, o, hd.brickVerts, vol, st);
  } else if (o.data == DataKind::kFloat) {
    const Index3 lattice{hd.rootBlocks.i * hd.blockCells.i + 1,
                         hd.rootBlocks.j * hd.blockCells.j + 1,
                         hd.rootBlocks.k * hd.blockCells.k + 1};
    loadUniformBrick(m, mv, folder, o, lattice, vol, st);
  } else {
    loadUniformTiles(m, q8Path, o, tf, views, vol, st);
  }
}

// The adaptive form: the visible blocks this rank holds, as mapped 8-bit bricks or float bricks
// from the .f32 cache (mapped, no OpenVDB), or from levels.vdb where the dataset has none.
void loadAdaptive(const dataset::Manifest& m, const dataset::ManifestVariable& mv,
                  const std::string& folder, const LoadOptions& o, const TransferFunction& tf,
                  const std::vector<Camera>& views, Volume* vol, LoadStats* st) {
  const std::string q8Path = dataset::inFolder(folder, mv.q8File);
  vol->cache = std::make_shared<dataset::Q8File>(q8Path, dataset::Q8File::Verify::kStructure);
  vol->quantizer = vol->cache->header().quantizer;
  const int cap = o.maxLevel < 0 ? m.levels - 1 : std::min(o.maxLevel, m.levels - 1);
  std::vector<bool> visible;
  const Hierarchy h = placeBlocks(m, q8Path, o, tf, views, cap, vol, &visible, st);
  std::unique_ptr<dataset::FloatGrids> vdb;
  std::unique_ptr<dataset::F32File> f32;
  if (o.data == DataKind::kFloat && !mv.f32File.empty()) {
    f32 = std::make_unique<dataset::F32File>(dataset::inFolder(folder, mv.f32File), *vol->cache);
  } else if (o.data == DataKind::kFloat) {
    std::vector<std::string> grids;
    for (int l = 0; l <= cap; ++l) grids.push_back(dataset::levelGridName(mv.name, l));
    vdb = dataset::openFloatGrids(dataset::inFolder(folder, dataset::kLevelsVdbFile), grids);
  }
  std::vector<int> owner(h.blocks.size(), 0);
  if (o.ranks > 1) {
    std::vector<BlockInfo> info(h.blocks.size());
    for (std::size_t i = 0; i < h.blocks.size(); ++i)
      info[i] = {h.blocks[i].coord, h.blocks[i].level, vol->blocks[i].box};
    owner = distributeBlocks(info, visible, o.ranks, o.distribution, views.front(), m.levels);
  }
  const Index3 verts = vol->cache->header().brickVerts;
  const std::uint64_t n = static_cast<std::uint64_t>(verts.i) * verts.j * verts.k;
  for (std::size_t i = 0; i < h.blocks.size(); ++i) {
    if (!visible[i]) continue;
    VolumeBlock& b = vol->blocks[i];
    b.visible = true;
    b.coord = h.blocks[i].coord;
    if (owner[i] != o.rank) {
      ++st->otherRanks;
      continue;
    }
    b.loaded = true;
    ++st->loaded;
    if (o.data == DataKind::kQ8) {
      b.q8 = vol->cache->brick(i);
      st->bytesRead += n;
      checkBrick(b, n, q8Path, i);
    } else if (f32) {
      const float* values = f32->brick(i);
      b.values.assign(values, values + n);
      st->bytesRead += n * 4;
    } else {
      b.values.resize(n);
      const Index3 origin{b.coord.i * m.blockSize.i, b.coord.j * m.blockSize.j,
                          b.coord.k * m.blockSize.k};
      vdb->floatBox(dataset::levelGridName(mv.name, b.level), origin, verts, b.values.data());
      st->bytesRead += n * 4;
    }
  }
}

}  // namespace

Volume loadVolume(const std::string& folder, const std::string& variable, const LoadOptions& o,
                  const TransferFunction& tf, const std::vector<Camera>& views, LoadStats* stats) {
  assert(!views.empty() && "loadVolume needs a view");
  const auto t0 = std::chrono::steady_clock::now();
  LoadStats st;
  const dataset::Manifest m = dataset::readManifest(folder);
  const dataset::ManifestVariable* mv = m.variable(variable);
  if (!mv) {
    std::string known;
    for (const dataset::ManifestVariable& v : m.variables)
      known += (known.empty() ? "" : ", ") + v.name;
    throw UsageError("--var: " + folder + " has no variable '" + variable + "' (it has: " + known +
                     ")");
  }
  Volume vol;
  vol.domain = m.domain;
  vol.form = o.form;
  Hierarchy h;
  h.dims = m.dims;
  h.domain = m.domain;
  h.rootBlocks = m.rootBlocks;
  h.blockCells = m.blockSize;
  vol.finestCellSize = h.cellSize(m.levels - 1);
  vol.finestCell = std::min({vol.finestCellSize.x, vol.finestCellSize.y,
                             m.dims == 3 ? vol.finestCellSize.z : vol.finestCellSize.x});
  if (o.form == Form::kUniform) {
    loadUniform(m, *mv, folder, o, tf, views, &vol, &st);
  } else {
    loadAdaptive(m, *mv, folder, o, tf, views, &vol, &st);
  }
  if (o.data == DataKind::kFloat) vol.valueMin = mv->vertexMin, vol.valueMax = mv->vertexMax;
  st.seconds = since(t0);
  if (stats) *stats = st;
  return vol;
}

}  // namespace amrcast::render
