// Every compositing strategy equals compositing the partial images serially in visibility
// order, for P = 1…64 (primes included), odd image sizes and blank images, in one process.
#include "render/compositing/compositing.h"

#include <gtest/gtest.h>

#include <random>

#include "render/partition.h"

namespace amrcast::render {
namespace {

Image partial(int rank, int w, int h) {
  std::mt19937 rng(static_cast<unsigned>(rank * 7919 + 3));
  std::uniform_real_distribution<float> u(0, 1);
  Image img(w, h);
  // A random rectangle of colour (premultiplied), the rest blank; some ranks entirely blank.
  if (rank % 5 == 3) return img;
  const int x0 = static_cast<int>(u(rng) * w),
            x1 = std::min(w, x0 + 1 + static_cast<int>(u(rng) * w));
  const int y0 = static_cast<int>(u(rng) * h),
            y1 = std::min(h, y0 + 1 + static_cast<int>(u(rng) * h));
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      float* p = img.pixel(x, y);
      p[3] = 0.2f + 0.6f * u(rng);
      for (int c = 0; c < 3; ++c) p[c] = p[3] * u(rng);
    }
  return img;
}

Image serial(const std::vector<int>& position, int w, int h) {
  const int P = static_cast<int>(position.size());
  std::vector<int> order(P);
  for (int r = 0; r < P; ++r) order[position[r]] = r;
  Image acc(w, h);
  for (int r : order) {
    Image p = partial(r, w, h);
    for (std::size_t i = 0; i < acc.rgba.size(); i += 4) {
      const float t = 1 - acc.rgba[i + 3];
      for (int c = 0; c < 4; ++c) acc.rgba[i + c] += t * p.rgba[i + c];
    }
  }
  return acc;
}

// Rank r's partial image as a renderer would hand it over: over the whole frame, over just its
// coloured rectangle, or over a window around it (blank ranks: the whole frame or nothing).
PartialImage windowed(int rank, int w, int h) {
  const Image full = partial(rank, w, h);
  PartialImage whole = PartialImage::whole(full);
  Rect content = compositing::nonEmpty(whole, {0, 0, w, h});
  Rect win;
  switch (rank % 3) {
    case 0:
      return whole;
    case 1:
      win = content;
      break;
    default:
      win = content.empty()
                ? Rect{}
                : intersect({content.x0 - 2, content.y0 - 1, content.x1 + 3, content.y1 + 2},
                            {0, 0, w, h});
  }
  PartialImage p(w, h, win);
  for (int y = win.y0; y < win.y1; ++y)
    for (int x = win.x0; x < win.x1; ++x) std::copy_n(full.pixel(x, y), 4, p.at(x, y));
  return p;
}

void check(Compositor c, int P, std::vector<int> radices = {}) {
  const int w = 37, h = 23;
  const KdPartition kd = partitionLattice({64, 48, 40}, {{0, 0, 0}, {1, 1, 1}}, P);
  Camera cam;
  cam.eye = {1.7 - 0.1 * (P % 7), -0.6 + 0.2 * (P % 5), 2.1 - 0.3 * (P % 3)};
  cam.lookAt = {0.5, 0.5, 0.5};
  const std::vector<int> position = kd.visibility(cam);
  const Image expected = serial(position, w, h);
  Image result;
  runInProcess(P, [&](Communicator& comm) {
    PartialImage mine = windowed(comm.rank(), w, h);
    CompositeInput in;
    in.image = &mine;
    in.position = position;
    in.radices = radices;
    Image out = composite(c, comm, in);
    if (comm.rank() == 0) result = std::move(out);
  });
  ASSERT_EQ(result.width, w);
  double worst = 0;
  for (std::size_t i = 0; i < result.rgba.size(); ++i)
    worst = std::max(worst, double(std::fabs(result.rgba[i] - expected.rgba[i])));
  EXPECT_LT(worst, 1e-6) << "compositor " << int(c) << " P " << P;
}

TEST(Compositing, BinarySwapForEveryRankCount) {
  for (int P = 1; P <= 64; P += (P < 17 ? 1 : 7)) check(Compositor::kBinarySwap, P);
  for (int P : {31, 37, 61, 64}) check(Compositor::kBinarySwap, P);
}

TEST(Compositing, RadixKForEveryRankCount) {
  for (int P = 1; P <= 64; P += (P < 17 ? 1 : 7)) check(Compositor::kRadixK, P);
  check(Compositor::kRadixK, 16, {2, 8});
  check(Compositor::kRadixK, 19, {16});
  check(Compositor::kRadixK, 64, {4, 4, 4});
}

TEST(Compositing, DirectSendForEveryRankCount) {
  for (int P = 1; P <= 64; P += (P < 17 ? 1 : 7)) check(Compositor::kDirectSend, P);
  for (int P : {29, 53}) check(Compositor::kDirectSend, P);
}

TEST(Compositing, AGatheredRegionOutsideTheImageIsRefused) {
  // Rank 1's image is a row taller than rank 0's: its region reaches past rank 0's image.
  std::string message;
  try {
    runInProcess(2, [](Communicator& comm) {
      Image img(8, comm.rank() == 0 ? 4 : 5);
      img.pixel(3, img.height - 1)[3] = 0.5f;  // not blank: a region is trimmed to its pixels
      const PartialImage mine = PartialImage::whole(std::move(img));
      const Rect region = comm.rank() == 0 ? Rect{0, 0, 8, 2} : Rect{0, 2, 8, 5};
      compositing::gatherRegions(comm, mine, region);
    });
  } catch (const std::exception& e) {
    message = e.what();
  }
  EXPECT_EQ(message, "compositing: a region lies outside the image");
}

// A piece is a 16-byte rectangle and exactly its pixels: one cut short of its header (read past
// its end without the check: the ASan build sees it) or of its pixels is refused.
TEST(Compositing, DamagedPiecesAreRefused) {
  Image img(4, 3);
  img.pixel(1, 1)[3] = 0.5f;
  img.pixel(2, 2)[3] = 0.25f;
  const Bytes whole = compositing::pack(PartialImage::whole(img), {0, 0, 4, 3});
  const float* px = nullptr;
  const Rect r = compositing::unpack(whole, &px);
  EXPECT_EQ(r.x0, 1);
  EXPECT_EQ(r.y1, 3);
  EXPECT_EQ(px[((2 - 1) * 2 + (2 - 1)) * 4 + 3], 0.25f);  // pixel (2, 2) of the 2×2 rectangle
  for (std::size_t size : {std::size_t{0}, std::size_t{10}, whole.size() - 4, whole.size() + 4}) {
    Bytes cut(whole.begin(), whole.begin() + static_cast<long>(std::min(size, whole.size())));
    cut.resize(size);
    std::string message;
    try {
      compositing::unpack(cut, &px);
    } catch (const std::exception& e) {
      message = e.what();
    }
    EXPECT_EQ(message, "compositing: a piece has the wrong size") << size << " bytes";
  }
}

TEST(Partition, EqualCellCountsAndATiling) {
  for (int P = 1; P <= 24; ++P) {
    const Index3 cells{64, 48, 40};
    const KdPartition kd = partitionLattice(cells, {{0, 0, 0}, {1, 1, 1}}, P);
    std::int64_t total = 0, lo = 1LL << 60, hi = 0;
    for (int r = 0; r < P; ++r) {
      const std::int64_t n = (kd.cellHi[r].i - kd.cellLo[r].i) * (kd.cellHi[r].j - kd.cellLo[r].j) *
                             (kd.cellHi[r].k - kd.cellLo[r].k);
      total += n;
      lo = std::min(lo, n);
      hi = std::max(hi, n);
    }
    EXPECT_EQ(total, 64 * 48 * 40) << P;
    EXPECT_LT(static_cast<double>(hi) / lo, 1.2)
        << "P " << P;  // whole cell planes on a small lattice
    const std::vector<int> pos = kd.visibility(Camera{});
    std::vector<int> seen(P, 0);
    for (int p : pos) seen.at(p)++;
    for (int s : seen) EXPECT_EQ(s, 1);
  }
}

// Every rank has cells, and the subdomains hold the lattice's cells once.
void expectATiling(const KdPartition& kd, Index3 cells) {
  std::int64_t total = 0;
  for (int r = 0; r < kd.ranks; ++r) {
    const std::int64_t n = (kd.cellHi[r].i - kd.cellLo[r].i) * (kd.cellHi[r].j - kd.cellLo[r].j) *
                           (kd.cellHi[r].k - kd.cellLo[r].k);
    EXPECT_GT(n, 0) << "P " << kd.ranks << " rank " << r;
    total += n;
  }
  EXPECT_EQ(total, cells.i * cells.j * cells.k) << "P " << kd.ranks;
}

// The cost of each rank's subdomain under a cost per cell.
std::vector<double> subdomainCosts(const KdPartition& kd, Index3 cells,
                                   const std::vector<double>& cost) {
  std::vector<double> sum(static_cast<std::size_t>(kd.ranks), 0.0);
  for (int r = 0; r < kd.ranks; ++r) {
    Index3 c;
    for (c.k = kd.cellLo[r].k; c.k < kd.cellHi[r].k; ++c.k)
      for (c.j = kd.cellLo[r].j; c.j < kd.cellHi[r].j; ++c.j)
        for (c.i = kd.cellLo[r].i; c.i < kd.cellHi[r].i; ++c.i)
          sum[r] += cost[static_cast<std::size_t>((c.k * cells.j + c.j) * cells.i + c.i)];
  }
  return sum;
}

TEST(Partition, CostsPerCellAreBalancedAcrossTheRanks) {
  // The uniform form's 8³ tiles, of which only a slab two tiles thick at low x is shown (the
  // bow shock's tiles lie on one side too): equal cells would give half the ranks nothing.
  const Index3 tiles{8, 8, 8};
  std::vector<double> cost(512, 0.0);
  for (std::size_t t = 0; t < cost.size(); ++t) cost[t] = t % 8 < 2 ? 1 : 0;
  for (int P : {2, 4, 8, 16}) {
    const KdPartition kd = partitionLattice(tiles, {{0, 0, 0}, {1, 1, 1}}, P, cost);
    for (double c : subdomainCosts(kd, tiles, cost)) EXPECT_EQ(c, 128.0 / P) << "P " << P;
  }
  // Random costs, every rank count up to 64 (folds included): every rank has cells, the
  // subdomains tile the lattice, and the costliest is no costlier than with equal cells.
  std::mt19937 rng(5);
  for (int P = 1; P <= 64; P += (P < 12 ? 1 : 13)) {
    for (double& c : cost) c = rng() % 4 == 0 ? static_cast<double>(rng() % 10) : 0;
    const KdPartition kd = partitionLattice(tiles, {{0, 0, 0}, {1, 1, 1}}, P, cost);
    expectATiling(kd, tiles);
    const std::vector<double> balanced = subdomainCosts(kd, tiles, cost);
    const std::vector<double> equal =
        subdomainCosts(partitionLattice(tiles, {{0, 0, 0}, {1, 1, 1}}, P), tiles, cost);
    EXPECT_LE(*std::max_element(balanced.begin(), balanced.end()),
              *std::max_element(equal.begin(), equal.end()))
        << "P " << P;
  }
  // As many ranks as cells: the first slab holds half the cost but only a quarter of the cells,
  // too few for the half of the ranks a split there would give it.
  std::vector<double> slab(64);
  for (std::size_t t = 0; t < slab.size(); ++t) slab[t] = t % 4 == 0 ? 3 : 1;
  expectATiling(partitionLattice({4, 4, 4}, {{0, 0, 0}, {1, 1, 1}}, 64, slab), {4, 4, 4});
  // Nothing shown: the subdomains of equal cells.
  for (int P : {2, 5, 8}) {
    const KdPartition none =
        partitionLattice(tiles, {{0, 0, 0}, {1, 1, 1}}, P, std::vector<double>(512, 0.0));
    const KdPartition equal = partitionLattice(tiles, {{0, 0, 0}, {1, 1, 1}}, P);
    EXPECT_EQ(none.cellLo, equal.cellLo) << "P " << P;
    EXPECT_EQ(none.cellHi, equal.cellHi) << "P " << P;
  }
  EXPECT_THROW(partitionLattice(tiles, {{0, 0, 0}, {1, 1, 1}}, 2, std::vector<double>(7, 1.0)),
               Error);
}

TEST(Partition, NearlyEqualOnThePapersLattice) {
  for (int P : {2, 3, 5, 7, 8, 12, 32}) {
    const KdPartition kd = partitionLattice({512, 512, 512}, {{0, 0, 0}, {1, 1, 1}}, P);
    std::int64_t lo = 1LL << 60, hi = 0;
    for (int r = 0; r < P; ++r) {
      const std::int64_t n = (kd.cellHi[r].i - kd.cellLo[r].i) * (kd.cellHi[r].j - kd.cellLo[r].j) *
                             (kd.cellHi[r].k - kd.cellLo[r].k);
      lo = std::min(lo, n);
      hi = std::max(hi, n);
    }
    EXPECT_LT(static_cast<double>(hi) / lo, 1.02) << P;
  }
}

TEST(InProcess, ExclusiveScanSumsTheRanksBelow) {
  std::vector<std::uint64_t> got(5);
  runInProcess(5, [&](Communicator& comm) {
    const auto r = static_cast<std::uint64_t>(comm.rank());
    got[r] = comm.exscanSum(10 + r);
    got[r] += 1000 * comm.exscanSum(1);  // twice: the collectives do not mix
  });
  EXPECT_EQ(got, (std::vector<std::uint64_t>{0, 1010, 2021, 3033, 4046}));
}

TEST(InProcess, FailureOnOneRankEndsEveryRank) {
  EXPECT_THROW(runInProcess(4,
                            [](Communicator& comm) {
                              if (comm.rank() == 2)
                                throw std::runtime_error("rank 2 cannot read its data");
                              Bytes b;
                              comm.recv(2, 7, &b);  // would wait forever
                            }),
               std::runtime_error);
}

}  // namespace
}  // namespace amrcast::render
