// The streamed vertex pass; see streamed_pass.h and docs/conversion.md.
#include "convert/streamed_pass.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.h"
#include "common/progress.h"
#include "render/comm/communicator.h"

namespace amrcast::convert {
namespace {

using dataset::NonFinitePolicy;

std::uint64_t spreadBits(std::uint64_t x) {  // bit i → bit 3i, 21 bits
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

class SpillWriter {
 public:
  SpillWriter(const std::string& path, bool shared) : path_(path) {
    fd_ = ::open(path.c_str(),
                 shared ? O_WRONLY | O_CLOEXEC : O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error(path + ": cannot create (" + std::strerror(errno) + ")");
  }
  ~SpillWriter() {
    if (fd_ >= 0) ::close(fd_);
  }
  SpillWriter(const SpillWriter&) = delete;
  SpillWriter& operator=(const SpillWriter&) = delete;
  void write(std::uint64_t offset, const float* data, std::size_t count) {
    const char* p = reinterpret_cast<const char*>(data);
    std::size_t left = count * sizeof(float);
    while (left > 0) {
      const ssize_t n = ::pwrite(fd_, p, left, static_cast<off_t>(offset));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        throw Error(path_ + ": cannot write the vertex spill file (" +
                    std::string(n < 0 ? std::strerror(errno) : "no space") + ")");
      }
      p += n;
      offset += static_cast<std::uint64_t>(n);
      left -= static_cast<std::size_t>(n);
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace

std::pair<std::size_t, std::size_t> shareOf(const render::Communicator* comm, std::size_t n) {
  if (!comm) return {0, n};
  const auto r = static_cast<std::size_t>(comm->rank()), p = static_cast<std::size_t>(comm->size());
  return {n * r / p, n * (r + 1) / p};
}

namespace {

double allMax(render::Communicator* comm, double x) {
  return comm ? comm->allreduceMax(x) : x;
}
double allMin(render::Communicator* comm, double x) {
  return comm ? -comm->allreduceMax(-x) : x;
}
// The sum over ranks (exact for integers below 2^53): gathered on rank 0, sent back.
double allSum(render::Communicator* comm, double x) {
  if (!comm || comm->size() == 1) return x;
  render::Bytes mine;
  render::put(mine, x);
  const std::vector<render::Bytes> all = comm->gather(mine, 0);
  constexpr int kTagSum = 7301;
  render::Bytes sum;
  if (comm->rank() == 0) {
    double s = 0;
    for (const render::Bytes& b : all) {
      std::size_t at = 0;
      s += render::take<double>(b, &at);
    }
    render::put(sum, s);
    for (int r = 1; r < comm->size(); ++r) comm->send(r, kTagSum, sum);
    comm->flush();
  } else {
    comm->recv(0, kTagSum, &sum);
  }
  std::size_t at = 0;
  return render::take<double>(sum, &at);
}

// The pass's state: the hierarchy, the repair, and every parent's cells (restricted).
struct Pass {
  const Hierarchy& h;
  const CellReader& read;
  const StreamOptions& o;
  std::size_t cells;
  float finiteLo = 0, finiteHi = 0;  // over every cell: what kClamp repairs to
  std::vector<int> parentSlot;       // per block: its slot in parentCells, or -1
  std::vector<float> parentCells;
  StreamedField out;

  FloatBuffer readRepaired(const std::vector<int>& blocks) const {
    FloatBuffer data = read(blocks);
    if (out.nonFiniteRepaired) repairNonFinite(data, finiteLo, finiteHi, o.nonFinite);
    return data;
  }

  // The finite range and the non-finite cells, over every block in file order.
  void scan() {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    std::int64_t firstBad = -1;
    const auto [begin, end] = shareOf(o.comm, h.blocks.size());
    const int nb = static_cast<int>(end);
    std::vector<int> ids;
    for (int first = static_cast<int>(begin); first < nb; first += o.windowBlocks) {
      ids.clear();
      for (int b = first; b < std::min(nb, first + o.windowBlocks); ++b) ids.push_back(b);
      const FloatBuffer data = read(ids);
      for (std::size_t i = 0; i < data.size(); ++i) {
        if (std::isfinite(data[i])) {
          lo = std::min(lo, data[i]);
          hi = std::max(hi, data[i]);
        } else {
          if (firstBad < 0) firstBad = first + static_cast<std::int64_t>(i / cells);
          ++out.nonFiniteRepaired;
        }
      }
      checkInterrupted();
    }
    if (o.comm) {
      out.nonFiniteRepaired =
          static_cast<std::uint64_t>(allSum(o.comm, static_cast<double>(out.nonFiniteRepaired)));
      const double first = allMin(o.comm, firstBad < 0 ? 1e300 : static_cast<double>(firstBad));
      firstBad = first < 1e300 ? static_cast<std::int64_t>(first) : -1;
      lo = static_cast<float>(allMin(o.comm, lo));
      hi = static_cast<float>(allMax(o.comm, hi));
    }
    if (out.nonFiniteRepaired && o.nonFinite == NonFinitePolicy::kError)
      throw ValidationError(nonFiniteError(o.input, firstBad, o.name, out.nonFiniteRepaired));
    if (!(lo <= hi)) lo = hi = 0;  // nothing finite at all
    finiteLo = lo;
    finiteHi = hi;
  }

  // Every parent's cells, restricted finest level first as restrictToParents() does, each leaf
  // read once; and how far the file's parents were from their restriction.
  void restrictParents() {
    const std::size_t nb = h.blocks.size();
    parentSlot.assign(nb, -1);
    std::vector<int> parents;
    for (std::size_t b = 0; b < nb; ++b) {
      if (h.blocks[b].leaf) continue;
      parentSlot[b] = static_cast<int>(parents.size());
      parents.push_back(static_cast<int>(b));
    }
    parentCells.assign(parents.size() * cells, 0.0f);
    for (std::size_t at = 0; at < parents.size(); at += static_cast<std::size_t>(o.windowBlocks)) {
      const std::vector<int> ids(
          parents.begin() + static_cast<std::ptrdiff_t>(at),
          parents.begin() + static_cast<std::ptrdiff_t>(std::min(
                                parents.size(), at + static_cast<std::size_t>(o.windowBlocks))));
      const FloatBuffer data = readRepaired(ids);
      std::copy(data.begin(), data.end(),
                parentCells.begin() + static_cast<std::ptrdiff_t>(at * cells));
    }
    std::vector<float> before(cells);
    for (int l = h.levelCount() - 2; l >= 0; --l) {
      std::vector<int> batch, leaves;
      auto flush = [&] {
        std::sort(leaves.begin(), leaves.end());
        const FloatBuffer data = readRepaired(leaves);
        for (int p : batch) {
          const Block& blk = h.blocks[static_cast<std::size_t>(p)];
          const float* children[8] = {};
          for (int c = 0; c < h.childCount(); ++c) {
            const int child = blk.children[c];
            if (child < 0) continue;
            if (h.blocks[static_cast<std::size_t>(child)].leaf) {
              const auto it = std::lower_bound(leaves.begin(), leaves.end(), child);
              children[c] = data.data() + static_cast<std::size_t>(it - leaves.begin()) * cells;
            } else {
              children[c] =
                  parentCells.data() + parentSlot[static_cast<std::size_t>(child)] * cells;
            }
          }
          float* dst = parentCells.data() + parentSlot[static_cast<std::size_t>(p)] * cells;
          std::copy(dst, dst + cells, before.begin());
          restrictBlock(h, blk, children, dst);
          for (std::size_t c = 0; c < cells; ++c) {
            out.parentMaxDifference = std::max(out.parentMaxDifference,
                                               std::fabs(static_cast<double>(before[c]) - dst[c]));
          }
        }
        batch.clear();
        leaves.clear();
        checkInterrupted();
      };
      for (int p : parents) {
        const Block& blk = h.blocks[static_cast<std::size_t>(p)];
        if (blk.level != l) continue;
        batch.push_back(p);
        for (int c = 0; c < h.childCount(); ++c) {
          const int child = blk.children[c];
          if (child >= 0 && h.blocks[static_cast<std::size_t>(child)].leaf) leaves.push_back(child);
        }
        if (static_cast<int>(leaves.size()) >= o.windowBlocks) flush();
      }
      if (!batch.empty()) flush();
    }
  }

  // The vertex pass, one window of Morton-ordered blocks at a time with its halo.
  void vertices(const std::string& spillPath) {
    const std::size_t nb = h.blocks.size();
    const Index3 v{h.blockCells.i + 1, h.blockCells.j + 1, h.dims == 3 ? h.blockCells.k + 1 : 1};
    const std::size_t perBlock = static_cast<std::size_t>(v.i * v.j * v.k);
    SpillWriter spill(spillPath, o.comm != nullptr);
    std::vector<const float*> cellPtr(nb, nullptr);
    std::vector<float*> brickPtr(nb, nullptr);
    const std::vector<int> all = mortonOrder(h);
    const auto [begin, end] = shareOf(o.comm, all.size());
    const std::vector<int> order(all.begin() + static_cast<std::ptrdiff_t>(begin),
                                 all.begin() + static_cast<std::ptrdiff_t>(end));
    float cmin = std::numeric_limits<float>::infinity(), cmax = -cmin;
    float vmin = cmin, vmax = -cmin;
    double smallest = std::numeric_limits<double>::infinity();
    std::vector<float> bricks;
    for (std::size_t at = 0; at < order.size(); at += static_cast<std::size_t>(o.windowBlocks)) {
      std::vector<int> window(
          order.begin() + static_cast<std::ptrdiff_t>(at),
          order.begin() + static_cast<std::ptrdiff_t>(std::min(
                              order.size(), at + static_cast<std::size_t>(o.windowBlocks))));
      std::sort(window.begin(), window.end());
      const VertexDependencies deps = vertexDependencies(h, window);
      std::vector<int> leaves;
      for (int b : deps.cells) {
        if (h.blocks[static_cast<std::size_t>(b)].leaf) leaves.push_back(b);
      }
      const FloatBuffer leafCells = readRepaired(leaves);
      for (std::size_t i = 0; i < leaves.size(); ++i)
        cellPtr[static_cast<std::size_t>(leaves[i])] = leafCells.data() + i * cells;
      for (int b : deps.cells) {
        const int slot = parentSlot[static_cast<std::size_t>(b)];
        if (slot >= 0) cellPtr[static_cast<std::size_t>(b)] = parentCells.data() + slot * cells;
      }
      bricks.assign(deps.convert.size() * perBlock, 0.0f);
      for (std::size_t i = 0; i < deps.convert.size(); ++i)
        brickPtr[static_cast<std::size_t>(deps.convert[i])] = bricks.data() + i * perBlock;
      convertBlocks(h, cellPtr, brickPtr, deps.convert, o.vertex);
      for (int b : window) {
        const std::size_t ub = static_cast<std::size_t>(b);
        const float* brick = brickPtr[ub];
        spill.write(ub * perBlock * sizeof(float), brick, perBlock);
        for (std::size_t i = 0; i < perBlock; ++i) {
          vmin = std::min(vmin, brick[i]);
          vmax = std::max(vmax, brick[i]);
          if (brick[i] > 0) smallest = std::min(smallest, static_cast<double>(brick[i]));
        }
        if (!h.blocks[ub].leaf) continue;
        for (std::size_t c = 0; c < cells; ++c) {
          cmin = std::min(cmin, cellPtr[ub][c]);
          cmax = std::max(cmax, cellPtr[ub][c]);
        }
      }
      for (int b : deps.cells) cellPtr[static_cast<std::size_t>(b)] = nullptr;
      for (int b : deps.convert) brickPtr[static_cast<std::size_t>(b)] = nullptr;
      checkInterrupted();
    }
    cmin = static_cast<float>(allMin(o.comm, cmin));
    cmax = static_cast<float>(allMax(o.comm, cmax));
    vmin = static_cast<float>(allMin(o.comm, vmin));
    vmax = static_cast<float>(allMax(o.comm, vmax));
    smallest = allMin(o.comm, smallest);
    out.cellMin = cmin;
    out.cellMax = cmax;
    out.vertexMin = nb ? vmin : 0;
    out.vertexMax = nb ? vmax : 0;
    out.smallestPositive = std::isfinite(smallest) ? smallest : 0;
  }
};

}  // namespace

void repairNonFinite(FloatBuffer& data, float lo, float hi, NonFinitePolicy policy) {
  for (float& v : data) {
    if (std::isfinite(v)) continue;
    if (policy == NonFinitePolicy::kZero || std::isnan(v)) {
      v = policy == NonFinitePolicy::kZero ? 0.0f : lo;
    } else {
      v = v > 0 ? hi : lo;
    }
  }
}

std::string nonFiniteError(const std::string& input, std::int64_t firstBlock,
                           const std::string& name, std::uint64_t count) {
  return input + ": block " + std::to_string(firstBlock + 1) + ": variable '" + name + "' has " +
         std::to_string(count) + " NaN/Inf value(s) in all (use --nonfinite=zero|clamp to repair)";
}

std::vector<int> mortonOrder(const Hierarchy& h) {
  const int top = h.levelCount() - 1;
  std::vector<std::pair<std::uint64_t, int>> keys(h.blocks.size());
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    const Block& blk = h.blocks[b];
    const int s = top - blk.level;
    const std::uint64_t key = spreadBits(static_cast<std::uint64_t>(blk.coord.i) << s) |
                              spreadBits(static_cast<std::uint64_t>(blk.coord.j) << s) << 1 |
                              spreadBits(static_cast<std::uint64_t>(blk.coord.k) << s) << 2;
    keys[b] = {key, static_cast<int>(b)};
  }
  std::sort(keys.begin(), keys.end(), [&](const auto& x, const auto& y) {
    if (x.first != y.first) return x.first < y.first;
    return h.blocks[static_cast<std::size_t>(x.second)].level <
           h.blocks[static_cast<std::size_t>(y.second)].level;
  });
  std::vector<int> order(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) order[i] = keys[i].second;
  return order;
}

StreamedField streamVertexField(const Hierarchy& h, const CellReader& read,
                                const StreamOptions& options, const std::string& spillPath) {
  if (h.dims < 2) throw UnsupportedError("cell-to-vertex conversion needs a 2D or 3D dataset");
  StreamOptions o = options;
  o.windowBlocks = std::max(1, o.windowBlocks);
  Pass pass{h, read, o, static_cast<std::size_t>(h.cellsPerBlock()), 0, 0, {}, {}, {}};
  pass.scan();
  pass.restrictParents();
  pass.vertices(spillPath);
  return pass.out;
}

void createSpill(const std::string& spillPath) {
  const int fd = ::open(spillPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(spillPath + ": cannot create (" + std::strerror(errno) + ")");
  ::close(fd);
}

SpillReader::SpillReader(const std::string& path, std::size_t brickFloats)
    : path_(path), brickFloats_(brickFloats) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
}

SpillReader::~SpillReader() {
  if (fd_ >= 0) ::close(fd_);
}

void SpillReader::read(std::size_t first, std::size_t count, float* out) const {
  char* p = reinterpret_cast<char*>(out);
  std::size_t left = count * brickFloats_ * sizeof(float);
  std::uint64_t offset = first * brickFloats_ * sizeof(float);
  while (left > 0) {
    const ssize_t n = ::pread(fd_, p, left, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error(path_ + ": cannot read the vertex spill file (truncated?)");
    p += n;
    offset += static_cast<std::uint64_t>(n);
    left -= static_cast<std::size_t>(n);
  }
}

}  // namespace amrcast::convert
