// The segment exchange composites every pixel's segments in depth order whoever produced them,
// for P = 1…64 (primes included), every image partition and buffer size (0: a message per
// segment), with the in-process communicator.
#include "render/segment_exchange.h"

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>
#include <set>

namespace amrcast::render {
namespace {

constexpr int kW = 29, kH = 17;

// Rank r's segments: random pixels, depths unique across ranks.
std::vector<std::pair<int, RaySegment>> segmentsOf(int rank) {
  std::mt19937 rng(static_cast<unsigned>(rank + 11));
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<std::pair<int, RaySegment>> out;
  const int n = 40 + rank % 7 * 13;
  for (int i = 0; i < n; ++i) {
    RaySegment s;
    s.depth = 1 + u(rng) + 1e-6 * rank;  // distinct
    s.rgba[3] = 0.1f + 0.5f * u(rng);
    for (int c = 0; c < 3; ++c) s.rgba[c] = s.rgba[3] * u(rng);
    out.emplace_back(static_cast<int>(u(rng) * kW * kH) % (kW * kH), s);
  }
  return out;
}

// Pixel p of img: the segments v composited front to back, equal depths in the order given.
void compositeInto(Image& img, int p, std::vector<RaySegment> v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const RaySegment& a, const RaySegment& b) { return a.depth < b.depth; });
  double acc[4] = {0, 0, 0, 0};
  for (const RaySegment& s : v) {
    const double t = 1 - acc[3];
    for (int c = 0; c < 4; ++c) acc[c] += t * s.rgba[c];
  }
  for (int c = 0; c < 4; ++c)
    img.rgba[static_cast<std::size_t>(p) * 4 + c] = static_cast<float>(acc[c]);
}

Image serial(int P) {
  std::map<int, std::vector<RaySegment>> per;
  for (int r = 0; r < P; ++r) {
    for (auto& [p, s] : segmentsOf(r)) per[p].push_back(s);
  }
  Image img(kW, kH);
  for (auto& [p, v] : per) compositeInto(img, p, v);
  return img;
}

// The messages the exchange sends, counted independently: each rank fills one buffer per other
// owner and sends it when one more record would not fit (at least one record a message), then
// its partial buffers, then one empty "done" message to every other rank.
std::uint64_t expectedMessages(int P, ImagePartition ip, std::size_t buffer) {
  const std::size_t perMessage = std::max<std::size_t>(1, buffer / SegmentExchange::kRecord);
  std::uint64_t n = 0;
  for (int r = 0; r < P; ++r) {
    std::vector<std::size_t> to(static_cast<std::size_t>(P), 0);
    for (auto& [p, s] : segmentsOf(r)) ++to[static_cast<std::size_t>(pixelOwner(ip, p, kW, kH, P))];
    for (int d = 0; d < P; ++d) {
      if (d == r) continue;
      n += (to[d] + perMessage - 1) / perMessage + 1;
    }
  }
  return n;
}

TEST(SegmentExchange, DepthOrderForEveryRankCountPartitionAndBuffer) {
  for (int P : {1, 2, 3, 4, 5, 7, 8, 13, 16, 31, 37, 64}) {
    const Image expected = serial(P);
    for (ImagePartition ip :
         {ImagePartition::kPixel, ImagePartition::kScanline, ImagePartition::kTile}) {
      for (std::size_t buffer : {std::size_t(0), std::size_t(100), std::size_t(65536)}) {
        Image got;
        std::uint64_t messages = 0;
        std::mutex m;
        runInProcess(P, [&](Communicator& comm) {
          SegmentExchange ex(comm, ip, kW, kH, buffer);
          int i = 0;
          for (auto& [p, s] : segmentsOf(comm.rank())) {
            ex.add(p, s);
            if (++i % 9 == 0) ex.poll();  // overlap: take in what has arrived
          }
          ex.finish();
          Image img = ex.composite(1.0);
          std::lock_guard<std::mutex> l(m);
          messages += comm.stats.messagesSent;
          if (comm.rank() == 0) got = std::move(img);
        });
        double worst = 0;
        for (std::size_t k = 0; k < got.rgba.size(); ++k)
          worst = std::max(worst, double(std::fabs(got.rgba[k] - expected.rgba[k])));
        EXPECT_LT(worst, 1e-6) << "P " << P << " partition " << int(ip) << " buffer " << buffer;
        EXPECT_EQ(messages, expectedMessages(P, ip, buffer))
            << "P " << P << " partition " << int(ip) << " buffer " << buffer;
      }
    }
  }
}

// What a stable sort by depth gives: equal depths keep the order they were added in (a block's
// edge overlay and its own segment share its entry depth, overlay first). Pixel 3 takes 40
// segments (more than the per-pixel insertion sort takes), pixel 5 a few ties among others.
TEST(SegmentExchange, EqualDepthsKeepTheirOrderAndLongListsAreSortedToo) {
  std::vector<std::pair<int, RaySegment>> added;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  auto segment = [&](double depth) {
    RaySegment s;
    s.depth = depth;
    s.rgba[3] = 0.2f + 0.6f * u(rng);
    for (int c = 0; c < 3; ++c) s.rgba[c] = s.rgba[3] * u(rng);
    return s;
  };
  for (int i = 0; i < 40; ++i) added.emplace_back(3, segment(1 + (i * 7 % 40) / 8));  // ties
  for (double d : {2.0, 1.0, 2.0, 2.0, 0.5, 1.0}) added.emplace_back(5, segment(d));
  Image expected(kW, kH);
  for (int pixel : {3, 5}) {
    std::vector<RaySegment> v;
    for (auto& [p, s] : added)
      if (p == pixel) v.push_back(s);
    compositeInto(expected, pixel, v);
  }
  Image got;
  runInProcess(1, [&](Communicator& comm) {
    SegmentExchange ex(comm, ImagePartition::kPixel, kW, kH, 0);
    for (auto& [p, s] : added) ex.add(p, s);
    ex.finish();
    got = ex.composite(1.0);
  });
  ASSERT_EQ(got.rgba.size(), expected.rgba.size());
  for (std::size_t k = 0; k < got.rgba.size(); ++k) EXPECT_EQ(got.rgba[k], expected.rgba[k]) << k;
}

// A message that is not whole records, or a record for a pixel outside the image or owned by
// another rank, is refused with one line, not composited.
TEST(SegmentExchange, DamagedMessagesAreRefused) {
  auto receiving = [](const Bytes& message) {
    try {
      runInProcess(2, [&](Communicator& comm) {
        if (comm.rank() == 1) {
          comm.send(0, SegmentExchange::kTag, Bytes(message));
          comm.send(0, SegmentExchange::kTag, Bytes());  // done
          return;
        }
        SegmentExchange ex(comm, ImagePartition::kPixel, kW, kH, 1024);
        ex.finish();
      });
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto record = [](std::int32_t pixel, float alpha) {
    Bytes b(SegmentExchange::kRecord, 0);
    std::memcpy(b.data(), &pixel, 4);
    std::memcpy(b.data() + 24, &alpha, 4);
    return b;
  };
  EXPECT_EQ(receiving(record(kW * kH - 1, 0.5f)), "accepted");  // 492: rank 0's at P = 2
  EXPECT_EQ(receiving(record(kW * kH, 0.5f)),
            "segment exchange: a segment for pixel 493, outside the 29x17 image");
  EXPECT_EQ(receiving(record(-1, 0.5f)),
            "segment exchange: a segment for pixel -1, outside the 29x17 image");
  EXPECT_EQ(receiving(record(1, 0.5f)),  // rank 1's pixel, sent to rank 0
            "segment exchange: a segment for pixel 1, which rank 0 does not own");
  Bytes cut = record(3, 0.5f);
  cut.pop_back();
  EXPECT_EQ(receiving(cut), "segment exchange: a message of the wrong size");
}

// A rank's pixels numbered densely: distinct slots within its ownedSlots(), which hold its share of
// the image (padded to whole tiles for the tile partition) and at most a row or a tile more.
TEST(SegmentExchange, EachRanksPixelsHaveSlotsOfTheirOwn) {
  for (auto [w, h] : {std::pair{kW, kH}, std::pair{64, 48}, std::pair{1, 37}}) {
    for (int P : {1, 2, 3, 8, 17}) {
      for (ImagePartition ip :
           {ImagePartition::kPixel, ImagePartition::kScanline, ImagePartition::kTile}) {
        const std::size_t slots = ownedSlots(ip, w, h, P);
        // The share of the image (for tiles, of the image padded to whole 16² tiles), plus at
        // most a row or a tile.
        const int pw = ip == ImagePartition::kTile ? (w + 15) / 16 * 16 : w;
        const int ph = ip == ImagePartition::kTile ? (h + 15) / 16 * 16 : h;
        const std::size_t slack = ip == ImagePartition::kPixel      ? 0
                                  : ip == ImagePartition::kScanline ? static_cast<std::size_t>(w)
                                                                    : 256;
        EXPECT_LE(slots, static_cast<std::size_t>((pw * ph + P - 1) / P) + slack)
            << w << "x" << h << " P " << P;
        std::vector<std::set<std::size_t>> taken(static_cast<std::size_t>(P));
        for (int p = 0; p < w * h; ++p) {
          const std::size_t s = pixelSlot(ip, p, w, h, P);
          ASSERT_LT(s, slots) << "pixel " << p << " P " << P;
          EXPECT_TRUE(taken[pixelOwner(ip, p, w, h, P)].insert(s).second)
              << "pixel " << p << " shares its slot, P " << P;
        }
      }
    }
  }
}

// The partitions' definitions written out with the hardware's divisions, against the map's
// reciprocals, on every pixel of small images and around every row start of large ones (where a
// quotient by reciprocal is most likely to be off by one).
TEST(SegmentExchange, PixelMapAgreesWithThePartitionsDefinitions) {
  auto check = [](int w, int h, int P, ImagePartition ip, int pixel) {
    const PixelMap map(ip, w, h, P);
    const int x = pixel % w, y = pixel / w, tile = (y / 16) * ((w + 15) / 16) + x / 16;
    int owner = 0;
    std::size_t slot = 0;
    switch (ip) {
      case ImagePartition::kPixel:
        owner = pixel % P, slot = static_cast<std::size_t>(pixel / P);
        break;
      case ImagePartition::kScanline:
        owner = y % P, slot = static_cast<std::size_t>(y / P) * w + x;
        break;
      case ImagePartition::kTile:
        owner = tile % P, slot = static_cast<std::size_t>(tile / P) * 256 + (y % 16) * 16 + x % 16;
        break;
    }
    ASSERT_EQ(map.owner(pixel), owner) << w << "x" << h << " P " << P << " pixel " << pixel;
    ASSERT_EQ(map.slot(pixel), slot) << w << "x" << h << " P " << P << " pixel " << pixel;
  };
  const ImagePartition all[] = {ImagePartition::kPixel, ImagePartition::kScanline,
                                ImagePartition::kTile};
  for (auto [w, h] : {std::pair{kW, kH}, std::pair{64, 48}, std::pair{1, 37}, std::pair{37, 1}}) {
    for (int P : {1, 2, 3, 7, 8, 17, 49, 64, 1000}) {
      for (ImagePartition ip : all) {
        for (int p = 0; p < w * h; ++p) check(w, h, P, ip, p);
      }
    }
  }
  // Up to the renderer's limit of 1e9 pixels, whose indices need 30 bits.
  for (auto [w, h] : {std::pair{31622, 31622}, std::pair{100000, 10000}, std::pair{3, 333333333},
                      std::pair{4093, 4093}}) {
    for (int P : {1, 3, 8, 1000, 4099}) {
      for (ImagePartition ip : all) {
        for (long y = 0; y < h; y += std::max<long>(1, h / 997)) {
          for (long dx : {-2, -1, 0, 1, 2}) {
            const long p = y * w + dx;
            if (p >= 0 && p < static_cast<long>(w) * h) check(w, h, P, ip, static_cast<int>(p));
          }
        }
        check(w, h, P, ip, w * h - 1);
      }
    }
  }
}

TEST(SegmentExchange, DivisionByReciprocalIsExact) {
  // 49 · 2^k · (1 / 49) rounds to just below 2^k: the guess needs raising there.
  for (int d :
       {1, 2, 3, 7, 16, 17, 49, 98, 1000, 4093, 31622, 100000, 65537, 1 << 20, 2147483647}) {
    const PixelMap::Divisor div(d);
    std::vector<long> ks;
    for (long k = 1; k * d < (1L << 31); k *= 2) ks.push_back(k);
    for (long k = 0; k * d < (1L << 31); k += std::max<long>(1, (1L << 31) / d / 5000))
      ks.push_back(k);
    for (long k : ks) {
      for (long n : {k * d - 1, k * d, k * d + 1, k * d + d / 2}) {
        if (n < 0 || n >= (1L << 31)) continue;
        ASSERT_EQ(div.of(static_cast<int>(n)), n / d) << n << " / " << d;
      }
    }
  }
}

TEST(SegmentExchange, OwnersCoverEveryPixelOnce) {
  for (int P : {1, 3, 8, 17}) {
    for (ImagePartition ip :
         {ImagePartition::kPixel, ImagePartition::kScanline, ImagePartition::kTile}) {
      std::vector<int> count(static_cast<std::size_t>(P), 0);
      for (int p = 0; p < kW * kH; ++p) {
        const int o = pixelOwner(ip, p, kW, kH, P);
        ASSERT_GE(o, 0);
        ASSERT_LT(o, P);
        count[o]++;
      }
      if (ip == ImagePartition::kPixel) {
        for (int c : count) EXPECT_LE(std::abs(c - kW * kH / P), 1);
      }
    }
  }
}

}  // namespace
}  // namespace amrcast::render
