// k-d partition, visibility order and block distributions; see partition.h.
#include "render/partition.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/error.h"
#include "common/name_table.h"

namespace amrcast::render {
namespace {

struct Builder {
  KdPartition& kd;
  const Box3& domain;
  Index3 cells;
  std::vector<int> weight;              // ranks per super-leaf: 1, or 2 where one folds
  const std::vector<double>& cellCost;  // per cell of the lattice (i fastest); empty: equal

  Vec3 world(Index3 c) const {
    Vec3 p;
    for (int a = 0; a < 3; ++a)
      p[a] = domain.lo[a] + (domain.hi[a] - domain.lo[a]) * static_cast<double>(c[a]) / cells[a];
    return p;
  }

  int leaf(int rank, Index3 lo, Index3 hi) {
    KdPartition::Node n;
    n.rank = rank;
    kd.nodes.push_back(n);
    kd.cellLo[rank] = lo;
    kd.cellHi[rank] = hi;
    kd.box[rank] = {world(lo), world(hi)};
    return static_cast<int>(kd.nodes.size()) - 1;
  }

  // Splits [lo, hi) so that the lower side holds `fraction` of it: of its cells, along its
  // longest axis (cells rounded, at least one each side when the axis allows it); or, with
  // cell costs, of its cost, along the axis and plane that come nearest (ties: the longer axis,
  // then the plane nearest the cell split), each side keeping at least as many cells as the
  // ranks it is for (`lowerRanks`, `upperRanks`).
  int split(Index3 lo, Index3 hi, double fraction, int lowerRanks, int upperRanks, Index3* mid) {
    int axis = 0;
    for (int a = 1; a < 3; ++a) {
      if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    }
    const std::int64_t len = hi[axis] - lo[axis];
    std::int64_t m = lo[axis] + std::llround(static_cast<double>(len) * fraction);
    if (len >= 2) m = std::min(std::max(m, lo[axis] + 1), hi[axis] - 1);
    *mid = lo;
    (*mid)[axis] = m;
    if (!cellCost.empty()) costSplit(lo, hi, fraction, lowerRanks, upperRanks, mid, &axis);
    return axis;
  }

  // The cost split of split(), where one exists (the region costs something).
  void costSplit(Index3 lo, Index3 hi, double fraction, int lowerRanks, int upperRanks, Index3* mid,
                 int* axis) {
    auto cost = [&](Index3 c) {
      return cellCost[static_cast<std::size_t>((c.k * cells.j + c.j) * cells.i + c.i)];
    };
    double best = 2, bestOff = 0;
    std::int64_t bestLen = 0;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t len = hi[a] - lo[a];
      if (len < 2) continue;
      // The cost of each slab across axis a.
      std::vector<double> slab(static_cast<std::size_t>(len), 0.0);
      Index3 c;
      for (c.k = lo.k; c.k < hi.k; ++c.k)
        for (c.j = lo.j; c.j < hi.j; ++c.j)
          for (c.i = lo.i; c.i < hi.i; ++c.i)
            slab[static_cast<std::size_t>(c[a] - lo[a])] += cost(c);
      const double total = std::accumulate(slab.begin(), slab.end(), 0.0);
      if (!(total > 0)) return;
      const double across = static_cast<double>(hi.i - lo.i) * static_cast<double>(hi.j - lo.j) *
                            static_cast<double>(hi.k - lo.k) / static_cast<double>(len);
      const double cellSplit = static_cast<double>(len) * fraction;
      double below = 0;
      for (std::int64_t s = 1; s < len; ++s) {
        below += slab[static_cast<std::size_t>(s - 1)];
        if (static_cast<double>(s) * across < lowerRanks ||
            static_cast<double>(len - s) * across < upperRanks)
          continue;
        const double miss = std::fabs(below / total - fraction);
        const double off = std::fabs(static_cast<double>(s) - cellSplit);
        const bool better =
            miss < best - 1e-12 ||
            (miss < best + 1e-12 && (len > bestLen || (len == bestLen && off < bestOff)));
        if (!better) continue;
        best = miss, bestLen = len, bestOff = off;
        *axis = a;
        *mid = lo;
        (*mid)[a] = lo[a] + s;
      }
    }
  }

  int node(int axis, Index3 at, int lower, int upper) {
    KdPartition::Node n;
    n.axis = axis;
    n.split = world(at)[axis];
    n.lower = lower;
    n.upper = upper;
    kd.nodes.push_back(n);
    return static_cast<int>(kd.nodes.size()) - 1;
  }

  int build(int a, int b, Index3 lo, Index3 hi) {
    if (b - a == 1) {
      if (weight[a] == 1) return leaf(a, lo, hi);
      Index3 mid;
      const int axis = split(lo, hi, 0.5, 1, 1, &mid);
      Index3 hiLower = hi, loUpper = lo;
      hiLower[axis] = mid[axis];
      loUpper[axis] = mid[axis];
      const int l = leaf(a, lo, hiLower);
      const int u = leaf(kd.p2 + a, loUpper, hi);
      return node(axis, mid, l, u);
    }
    const int m = (a + b) / 2;
    const double wl = std::accumulate(weight.begin() + a, weight.begin() + m, 0.0);
    const double wt = std::accumulate(weight.begin() + a, weight.begin() + b, 0.0);
    Index3 mid;
    const int axis = split(lo, hi, wl / wt, static_cast<int>(wl), static_cast<int>(wt - wl), &mid);
    Index3 hiLower = hi, loUpper = lo;
    hiLower[axis] = mid[axis];
    loUpper[axis] = mid[axis];
    const int l = build(a, m, lo, hiLower);
    const int u = build(m, b, loUpper, hi);
    return node(axis, mid, l, u);
  }
};

std::uint64_t morton(Index3 c) {
  std::uint64_t k = 0;
  for (int bit = 0; bit < 21; ++bit) {
    for (int a = 0; a < 3; ++a)
      k |= ((static_cast<std::uint64_t>(c[a]) >> bit) & 1ULL) << (3 * bit + a);
  }
  return k;
}

}  // namespace

KdPartition partitionLattice(Index3 cells, const Box3& domain, int ranks,
                             const std::vector<double>& cellCost) {
  if (ranks < 1) throw UsageError("the number of ranks must be positive");
  if (!cellCost.empty() && cellCost.size() != static_cast<std::size_t>(cells.i) *
                                                  static_cast<std::size_t>(cells.j) *
                                                  static_cast<std::size_t>(cells.k))
    throw Error("k-d partition: one cost per cell is needed");
  KdPartition kd;
  kd.ranks = ranks;
  while (kd.p2 * 2 <= ranks) kd.p2 *= 2;
  kd.cellLo.resize(ranks);
  kd.cellHi.resize(ranks);
  kd.box.resize(ranks);
  Builder b{kd, domain, cells, std::vector<int>(static_cast<std::size_t>(kd.p2), 1), cellCost};
  for (int i = 0; i < ranks - kd.p2; ++i) b.weight[i] = 2;
  kd.root = b.build(0, kd.p2, {0, 0, 0}, cells);
  return kd;
}

std::vector<int> KdPartition::visibility(const Camera& camera) const {
  std::vector<int> order;
  const Vec3 f = camera.forward();
  std::vector<int> stack{root};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    const Node& nd = nodes[n];
    if (nd.axis < 0) {
      order.push_back(nd.rank);
      continue;
    }
    // The side holding the eye (perspective), or the side rays start on (orthographic), is in
    // front.
    const bool lowerFirst = camera.ortho ? f[nd.axis] > 0 : camera.eye[nd.axis] < nd.split;
    stack.push_back(lowerFirst ? nd.upper : nd.lower);
    stack.push_back(lowerFirst ? nd.lower : nd.upper);
  }
  std::vector<int> position(static_cast<std::size_t>(ranks));
  for (std::size_t i = 0; i < order.size(); ++i)
    position[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
  return position;
}

namespace {
constexpr NameTable<Subdomains, 2> kSubdomainNames{
    "--subdomains", {{Subdomains::kBalanced, "balanced"}, {Subdomains::kEqual, "equal"}}};
}  // namespace

Subdomains parseSubdomains(const std::string& name) {
  return kSubdomainNames.parse(name);
}
const char* toString(Subdomains s) {
  return kSubdomainNames.name(s);
}

namespace {
constexpr NameTable<Distribution, 3> kDistributionNames{"--distribution",
                                                        {{Distribution::kRoundRobin, "round-robin"},
                                                         {Distribution::kMorton, "morton"},
                                                         {Distribution::kCost, "cost"}}};
}  // namespace

Distribution parseDistribution(const std::string& name) {
  return kDistributionNames.parse(name);
}
const char* toString(Distribution d) {
  return kDistributionNames.name(d);
}

std::vector<int> distributeBlocks(const std::vector<BlockInfo>& blocks,
                                  const std::vector<bool>& sampled, int ranks, Distribution d,
                                  const Camera& camera, int levels) {
  std::vector<int> owner(blocks.size(), 0);
  std::vector<int> ids;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (sampled[i]) ids.push_back(static_cast<int>(i));
  }
  if (d == Distribution::kRoundRobin) {
    for (std::size_t k = 0; k < ids.size(); ++k)
      owner[static_cast<std::size_t>(ids[k])] = static_cast<int>(k % ranks);
    return owner;
  }
  auto key = [&](int i) {
    Index3 c = blocks[static_cast<std::size_t>(i)].coord;
    const int shift = levels - 1 - blocks[static_cast<std::size_t>(i)].level;
    for (int a = 0; a < 3; ++a) c[a] <<= shift;
    return morton(c);
  };
  std::sort(ids.begin(), ids.end(), [&](int x, int y) { return key(x) < key(y); });
  std::vector<double> cost(ids.size(), 1.0);
  if (d == Distribution::kCost) {
    // Projected area (pixels) × samples per ray through the block (its size in cells).
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const Box3& b = blocks[static_cast<std::size_t>(ids[k])].box;
      double x0, x1, y0, y1;
      camera.screenBounds(b, &x0, &y0, &x1, &y1);
      x0 = std::max(x0, 0.0), y0 = std::max(y0, 0.0);
      x1 = std::min(x1, static_cast<double>(camera.width)),
      y1 = std::min(y1, static_cast<double>(camera.height));
      cost[k] = 1.0 + std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
    }
  }
  const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
  double run = 0;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const int r = std::min(ranks - 1, static_cast<int>((run + 0.5 * cost[k]) / total * ranks));
    owner[static_cast<std::size_t>(ids[k])] = r;
    run += cost[k];
  }
  return owner;
}

}  // namespace amrcast::render
