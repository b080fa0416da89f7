// OpenVDB output of the per-level vertex grids; see levels_vdb.h.
#include "dataset/levels_vdb.h"

#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/Stream.h>
#include <openvdb/io/io.h>
#include <openvdb/openvdb.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "dataset/float_grids.h"
#include "dataset/names.h"

namespace amrcast::dataset {
namespace {

void initOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// OpenVDB refuses nearly singular transforms (tiny voxels: deep levels, small domains). Such
// grids are written in scaled length units, 2^k per world unit, recorded as "length_scale".
double lengthScale(Vec3 voxel) {
  double s = 1;
  const double smallest = std::min({voxel.x, voxel.y, voxel.z});
  while (smallest * s < 1e-5) s *= 1024;
  return s;
}

openvdb::math::Transform::Ptr transform(Vec3 voxel, Vec3 origin) {
  const double s = lengthScale(voxel);
  voxel = voxel * s;
  origin = origin * s;
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  m.preScale(openvdb::math::Vec3d(voxel.x, voxel.y, voxel.z));
  m.postTranslate(openvdb::math::Vec3d(origin.x, origin.y, origin.z));
  return openvdb::math::Transform::createLinearTransform(m);
}

// What io::Stream(os).write(grids) writes, one grid at a time, so that only one grid needs to
// be in memory: the header, the file's (empty) metadata and the grid count, then each grid as
// Archive::write writes it (names unique and not empty, no instancing).
class GridStreamWriter : public openvdb::io::Archive {
 public:
  GridStreamWriter(std::ostream& os, int gridCount) : os_(os) {
    if (!openvdb::io::getStreamMetadataPtr(os)) {
      meta_ = std::make_shared<openvdb::io::StreamMetadata>();
      openvdb::io::setStreamMetadataPtr(os, meta_, /*transfer=*/false);
    }
    openvdb::io::setDataCompression(os, compression());
    openvdb::io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
    writeHeader(os, /*seekable=*/false);
    openvdb::MetaMap().writeMeta(os);
    const std::int32_t count = gridCount;
    os.write(reinterpret_cast<const char*>(&count), sizeof(count));
  }
  void add(const openvdb::GridBase::ConstPtr& grid) {
    openvdb::io::GridDescriptor gd(grid->getName(), grid->type(), grid->saveFloatAsHalf());
    writeGrid(gd, grid, os_, /*seekable=*/false);
    openvdb::io::setDataCompression(os_, compression());
  }

 private:
  std::ostream& os_;
  openvdb::io::StreamMetadata::Ptr meta_;
};

// Writes `gridCount` grids, each made by make(i) and dropped once written.
void writeGrids(const std::string& path, int gridCount,
                const std::function<openvdb::GridBase::Ptr(int)>& make) {
  AtomicFile file(path);
  try {
    // Through our own ofstream, so that a full disk or a file-size limit is seen (io::File
    // does not check its stream); the format is the same .vdb file any tool reads.
    std::ofstream out(file.temp(), std::ios::binary | std::ios::trunc);
    if (!out) throw Error("cannot create the file");
    GridStreamWriter writer(out, gridCount);
    for (int i = 0; i < gridCount; ++i) writer.add(make(i));
    out.flush();
    if (!out) throw Error("write failed");
    out.close();
    if (out.fail()) throw Error("write failed");
  } catch (const std::exception& e) {
    // Keep the message one short printable line: a damaged file can make OpenVDB quote garbage.
    std::string why;
    for (const char* c = e.what(); *c && why.size() < 100; ++c) {
      if (*c >= 32 && *c < 127) why += *c;
    }
    while (!why.empty() && why.back() == ' ') why.pop_back();
    throw Error(path + ": cannot write OpenVDB file (disk full or file too large?): " + why);
  }
  file.commit();
}

std::pair<int, int> levelCounts(const Hierarchy& h, int l) {
  int leaves = 0, parents = 0;
  for (const Block& b : h.blocks) {
    if (b.level == l) (b.leaf ? leaves : parents)++;
  }
  return {leaves, parents};
}

using FloatLeaf = openvdb::FloatTree::LeafNodeType;

// A FloatGrid whose leaf buffers are encoded in parallel. OpenVDB writes them leaf by leaf on
// one core (0.6 s of the 1.3 s levels.vdb of the 80 001-block file); each leaf's bytes depend
// only on the leaf and on the stream's compression flags and background, so they are made by
// OpenVDB's own LeafNode::writeBuffers into buffers of their own, in parallel, and written in
// the tree's leaf order: the order, and so the bytes, of Tree::writeBuffers. A batch of leaves
// at a time, so that a streamed conversion holds little more than the grid.
class ParallelWriteGrid : public openvdb::FloatGrid {
 public:
  ParallelWriteGrid() : openvdb::FloatGrid(0.0f) {}
  void writeBuffers(std::ostream& os) const override {
    std::vector<const FloatLeaf*> leaves;
    tree().getNodes(leaves);
    const std::uint32_t compression = openvdb::io::getDataCompression(os);
    const void* background = openvdb::io::getGridBackgroundValuePtr(os);
    constexpr std::size_t kBatch = 1024, kPart = 128;  // leaves: 2 MiB, 256 KiB of values
    std::vector<std::string> parts;
    for (std::size_t first = 0; first < leaves.size(); first += kBatch) {
      const std::size_t end = std::min(leaves.size(), first + kBatch);
      parts.assign((end - first + kPart - 1) / kPart, std::string());
      tbb::parallel_for(std::size_t{0}, parts.size(), [&](std::size_t p) {
        std::ostringstream part(std::ios::binary);
        openvdb::io::setDataCompression(part, compression);
        openvdb::io::setGridBackgroundValuePtr(part, background);
        const std::size_t from = first + p * kPart, to = std::min(end, from + kPart);
        for (std::size_t i = from; i < to; ++i) leaves[i]->writeBuffers(part, saveFloatAsHalf());
        parts[p] = std::move(part).str();
      });
      for (const std::string& s : parts) os.write(s.data(), static_cast<std::streamsize>(s.size()));
    }
  }
};
using Bounds = std::pair<float, float>;  // lowest and highest value

Bounds join(Bounds a, Bounds b) {  // a before b: on a tie (±0) the first value met, as a loop
  return {b.first < a.first ? b.first : a.first, b.second > a.second ? b.second : a.second};
}

// Level l's bricks one at a time (read back from a spill file), by setValue in block order: a
// vertex that two blocks share holds the later block's value.
Bounds fillInOrder(const Hierarchy& h, const VertexBricks& f, int l, openvdb::FloatGrid& g) {
  const Index3 n = h.blockCells;
  auto acc = g.getAccessor();
  Bounds range{std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()};
  std::vector<float> brick(static_cast<std::size_t>(f.verts.i * f.verts.j * f.verts.k));
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    const Block& blk = h.blocks[b];
    if (blk.level != l) continue;
    f.read(static_cast<int>(b), brick.data());
    // A 2D brick is one layer (f.verts.k is 1).
    for (std::int64_t k = 0; k < f.verts.k; ++k)
      for (std::int64_t j = 0; j < f.verts.j; ++j)
        for (std::int64_t i = 0; i < f.verts.i; ++i) {
          const float v = brick[static_cast<std::size_t>((k * f.verts.j + j) * f.verts.i + i)];
          acc.setValue(openvdb::Coord(static_cast<openvdb::Int32>(blk.coord.i * n.i + i),
                                      static_cast<openvdb::Int32>(blk.coord.j * n.j + j),
                                      static_cast<openvdb::Int32>(blk.coord.k * n.k + k)),
                       v);
          range = join(range, {v, v});
        }
  }
  return range;
}

// The same grid from bricks in memory, its leaf nodes filled in parallel (1.5 s of a 3.1 s
// conversion was levels.vdb, 80 001 blocks): each leaf from the blocks whose vertices reach
// into it, in block order, so every voxel ends with the value fillInOrder() leaves.
Bounds fillLeaves(const Hierarchy& h, const VertexBricks& f, int l, openvdb::FloatGrid& g) {
  const Index3 n = h.blockCells;
  const std::int64_t perBlock = f.verts.i * f.verts.j * f.verts.k;
  constexpr int kLog2 = FloatLeaf::LOG2DIM;
  struct Touch {
    openvdb::Coord leaf;  // origin
    int block;
    bool operator<(const Touch& o) const {
      return leaf != o.leaf ? leaf < o.leaf : block < o.block;
    }
  };
  std::vector<int> blocks;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    if (h.blocks[b].level == l) blocks.push_back(static_cast<int>(b));
  }
  auto lowCorner = [&](int b) {
    const Index3 c = h.blocks[static_cast<std::size_t>(b)].coord;
    return openvdb::Coord(static_cast<openvdb::Int32>(c.i * n.i),
                          static_cast<openvdb::Int32>(c.j * n.j),
                          static_cast<openvdb::Int32>(c.k * n.k));
  };
  const openvdb::Coord last(static_cast<openvdb::Int32>(f.verts.i - 1),
                            static_cast<openvdb::Int32>(f.verts.j - 1),
                            static_cast<openvdb::Int32>(f.verts.k - 1));
  std::vector<Touch> touches;
  for (int b : blocks) {
    const openvdb::Coord lo = lowCorner(b) >> kLog2, hi = (lowCorner(b) + last) >> kLog2;
    for (openvdb::Int32 z = lo.z(); z <= hi.z(); ++z)
      for (openvdb::Int32 y = lo.y(); y <= hi.y(); ++y)
        for (openvdb::Int32 x = lo.x(); x <= hi.x(); ++x)
          touches.push_back({openvdb::Coord(x, y, z) << kLog2, b});
  }
  tbb::parallel_sort(touches.begin(), touches.end());
  std::vector<std::size_t> starts;  // of each leaf's run of touches
  for (std::size_t t = 0; t < touches.size(); ++t) {
    if (t == 0 || touches[t].leaf != touches[t - 1].leaf) starts.push_back(t);
  }
  starts.push_back(touches.size());
  std::vector<FloatLeaf*> leaves(starts.size() - 1, nullptr);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, leaves.size()),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const openvdb::Coord origin = touches[starts[i]].leaf;
          auto* leaf = new FloatLeaf(origin, 0.0f, false);
          leaves[i] = leaf;
          const openvdb::CoordBBox box(origin, origin.offsetBy(FloatLeaf::DIM - 1));
          for (std::size_t t = starts[i]; t < starts[i + 1]; ++t) {
            const int b = touches[t].block;
            const openvdb::Coord c0 = lowCorner(b);
            openvdb::CoordBBox part(c0, c0 + last);
            part.intersect(box);
            const float* brick = f.data + b * perBlock;
            for (openvdb::Int32 z = part.min().z(); z <= part.max().z(); ++z)
              for (openvdb::Int32 y = part.min().y(); y <= part.max().y(); ++y)
                for (openvdb::Int32 x = part.min().x(); x <= part.max().x(); ++x) {
                  const openvdb::Coord v(x, y, z), local = v - c0;
                  leaf->setValueOn(
                      v, brick[(local.z() * f.verts.j + local.y()) * f.verts.i + local.x()]);
                }
          }
        }
      });
  for (FloatLeaf* leaf : leaves) g.tree().addLeaf(leaf);  // the tree owns it now
  // The range over every brick value (overwritten ones too), as fillInOrder() meets them.
  const Bounds none{std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()};
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, blocks.size()), none,
      [&](const tbb::blocked_range<std::size_t>& r, Bounds m) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const float* brick = f.data + blocks[i] * perBlock;
          for (std::int64_t v = 0; v < perBlock; ++v) m = join(m, {brick[v], brick[v]});
        }
        return m;
      },
      join);
}

// Variable f's grid of level l: its bricks from memory, or read one at a time.
openvdb::GridBase::Ptr levelGrid(const Hierarchy& h, const VertexBricks& f, int l) {
  const Index3 n = h.blockCells;
  openvdb::FloatGrid::Ptr g = std::make_shared<ParallelWriteGrid>();
  g->setName(levelGridName(f.name, l));
  g->setTransform(transform(h.cellSize(l), h.domain.lo));
  g->insertMeta("length_scale", openvdb::DoubleMetadata(lengthScale(h.cellSize(l))));
  const auto [lo, hi] = f.data ? fillLeaves(h, f, l, *g) : fillInOrder(h, f, l, *g);
  const auto [leaves, parents] = levelCounts(h, l);
  g->insertMeta("level", openvdb::Int32Metadata(l + 1));
  g->insertMeta("variable", openvdb::StringMetadata(f.name));
  g->insertMeta("block_size",
                openvdb::Vec3IMetadata(openvdb::Vec3i(static_cast<int>(n.i), static_cast<int>(n.j),
                                                      static_cast<int>(n.k))));
  g->insertMeta("value_min", openvdb::FloatMetadata(lo));
  g->insertMeta("value_max", openvdb::FloatMetadata(hi));
  g->insertMeta("leaf_blocks", openvdb::Int32Metadata(leaves));
  g->insertMeta("parent_blocks", openvdb::Int32Metadata(parents));
  return g;
}

// The blocks of level l, one voxel each. A FloatGrid, not an Int32Grid: Debian's pyopenvdb
// reads Float, Bool and Vec3S grids only, and 1 and 2 are exact in float.
openvdb::GridBase::Ptr topologyGrid(const Hierarchy& h, int l) {
  openvdb::FloatGrid::Ptr t = openvdb::FloatGrid::create(0.0f);
  t->setName(topologyGridName(l));
  const Vec3 e = h.blockExtent(l);
  t->setTransform(transform(e, h.domain.lo + e * 0.5));
  t->insertMeta("length_scale", openvdb::DoubleMetadata(lengthScale(e)));
  auto acc = t->getAccessor();
  for (const Block& b : h.blocks) {
    if (b.level != l) continue;
    acc.setValue(openvdb::Coord(static_cast<openvdb::Int32>(b.coord.i),
                                static_cast<openvdb::Int32>(b.coord.j),
                                static_cast<openvdb::Int32>(b.coord.k)),
                 b.leaf ? 1.0f : 2.0f);
  }
  const auto [leaves, parents] = levelCounts(h, l);
  t->insertMeta("values", openvdb::StringMetadata("1 = leaf, 2 = parent"));
  t->insertMeta("level", openvdb::Int32Metadata(l + 1));
  t->insertMeta("leaf_blocks", openvdb::Int32Metadata(leaves));
  t->insertMeta("parent_blocks", openvdb::Int32Metadata(parents));
  return t;
}

}  // namespace

void writeLevelsVdb(const std::string& path, const Hierarchy& h,
                    const std::vector<VertexBricks>& fields) {
  initOpenVdb();
  const int nLevels = h.levelCount();
  const int perLevel = static_cast<int>(fields.size()) + 1;
  // Per level: each variable's grid, then the topology grid.
  writeGrids(path, nLevels * perLevel, [&](int i) -> openvdb::GridBase::Ptr {
    const int l = i / perLevel, v = i % perLevel;
    if (v < static_cast<int>(fields.size()))
      return levelGrid(h, fields[static_cast<std::size_t>(v)], l);
    return topologyGrid(h, l);
  });
}

void writeDenseVdb(const std::string& path, const std::string& name, const float* values,
                   Index3 verts, Vec3 voxel, Vec3 origin) {
  initOpenVdb();
  openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(0.0f);
  g->setName(name);
  g->setTransform(transform(voxel, origin));
  g->insertMeta("length_scale", openvdb::DoubleMetadata(lengthScale(voxel)));
  g->setGridClass(openvdb::GRID_FOG_VOLUME);
  auto acc = g->getAccessor();
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (std::int64_t k = 0; k < verts.k; ++k)
    for (std::int64_t j = 0; j < verts.j; ++j)
      for (std::int64_t i = 0; i < verts.i; ++i) {
        const float v = values[(k * verts.j + j) * verts.i + i];
        acc.setValue(openvdb::Coord(static_cast<openvdb::Int32>(i), static_cast<openvdb::Int32>(j),
                                    static_cast<openvdb::Int32>(k)),
                     v);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  g->insertMeta("value_min", openvdb::FloatMetadata(lo));
  g->insertMeta("value_max", openvdb::FloatMetadata(hi));
  writeGrids(path, 1, [&](int) -> openvdb::GridBase::Ptr { return g; });
}

struct VdbFile::Impl {
  std::map<std::string, openvdb::GridBase::Ptr> grids;
  openvdb::GridBase::Ptr grid(const std::string& name) const {
    auto it = grids.find(name);
    if (it == grids.end()) throw Error("no grid '" + name + "'");
    return it->second;
  }
};

VdbFile::VdbFile(const std::string& path, const std::vector<std::string>& grids)
    : impl_(std::make_unique<Impl>()) {
  initOpenVdb();
  try {
    openvdb::io::File file(path);
    file.open();
    if (grids.empty()) {
      openvdb::GridPtrVecPtr all = file.getGrids();
      for (auto& g : *all) impl_->grids[g->getName()] = g;
    } else {
      for (const std::string& name : grids) {
        if (!file.hasGrid(name)) throw Error("no grid '" + name + "'");
        impl_->grids[name] = file.readGrid(name);
      }
    }
    file.close();
  } catch (const std::exception& e) {
    throw FormatError(path + ": cannot read OpenVDB file (" + e.what() + ")");
  }
}

VdbFile::~VdbFile() = default;

std::vector<std::string> VdbFile::gridNames() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : impl_->grids) out.push_back(k);
  return out;
}

float VdbFile::floatValue(const std::string& grid, Index3 c, bool* active) const {
  auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(impl_->grid(grid));
  if (!g) throw Error("grid '" + grid + "' is not a FloatGrid");
  openvdb::Coord ijk(static_cast<int>(c.i), static_cast<int>(c.j), static_cast<int>(c.k));
  auto acc = g->getConstAccessor();
  if (active) *active = acc.isValueOn(ijk);
  return acc.getValue(ijk);
}

int VdbFile::blockKind(const std::string& grid, Index3 c, bool* active) const {
  return static_cast<int>(floatValue(grid, c, active));
}

std::int64_t VdbFile::activeVoxels(const std::string& grid) const {
  return static_cast<std::int64_t>(impl_->grid(grid)->activeVoxelCount());
}

void VdbFile::floatBox(const std::string& grid, Index3 origin, Index3 size, float* out) const {
  auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(impl_->grid(grid));
  if (!g) throw Error("grid '" + grid + "' is not a FloatGrid");
  auto acc = g->getConstAccessor();
  for (std::int64_t k = 0; k < size.k; ++k)
    for (std::int64_t j = 0; j < size.j; ++j)
      for (std::int64_t i = 0; i < size.i; ++i) {
        *out++ = acc.getValue(openvdb::Coord(static_cast<int>(origin.i + i),
                                             static_cast<int>(origin.j + j),
                                             static_cast<int>(origin.k + k)));
      }
}

std::string VdbFile::metadata(const std::string& grid, const std::string& key) const {
  openvdb::Metadata::ConstPtr m = (*impl_->grid(grid))[key];
  return m ? m->str() : std::string();
}

Vec3 VdbFile::voxelSize(const std::string& grid) const {
  const openvdb::Vec3d v = impl_->grid(grid)->voxelSize();
  return {v.x(), v.y(), v.z()};
}

Vec3 VdbFile::indexToWorld(const std::string& grid, Index3 c) const {
  const openvdb::Vec3d w = impl_->grid(grid)->indexToWorld(
      openvdb::Vec3d(static_cast<double>(c.i), static_cast<double>(c.j), static_cast<double>(c.k)));
  return {w.x(), w.y(), w.z()};
}

namespace {

class VdbFloatGrids : public FloatGrids {
 public:
  VdbFloatGrids(const std::string& path, const std::vector<std::string>& grids)
      : file_(path, grids) {}
  void floatBox(const std::string& grid, Index3 origin, Index3 size, float* out) const override {
    file_.floatBox(grid, origin, size, out);
  }

 private:
  VdbFile file_;
};

}  // namespace

extern "C" bool amrcastWriteLevelsVdb(const std::string& path, const Hierarchy& h,
                                      const std::vector<VertexBricks>& fields, std::string* error) {
  try {
    writeLevelsVdb(path, h, fields);
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

extern "C" bool amrcastWriteDenseVdb(const std::string& path, const std::string& name,
                                     const float* values, Index3 verts, Vec3 voxel, Vec3 origin,
                                     std::string* error) {
  try {
    writeDenseVdb(path, name, values, verts, voxel, origin);
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

extern "C" FloatGrids* amrcastOpenFloatGrids(const std::string& path,
                                             const std::vector<std::string>& grids,
                                             std::string* error) {
  try {
    return new VdbFloatGrids(path, grids);
  } catch (const std::exception& e) {
    *error = e.what();
    return nullptr;
  }
}

}  // namespace amrcast::dataset
