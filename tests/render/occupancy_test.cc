// The box of a block's visible cells: the same as checking every point of every cell.
#include "render/occupancy.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace amrcast::render {
namespace {

// The box by the definition: a cell is visible if some value between its smallest and largest
// corner (every value a trilinear sample in it can take) meets an entry of opacity > 0.
CellBox bruteForce(const std::vector<std::uint8_t>& brick, Index3 n,
                   const std::array<Rgba, 256>& table) {
  CellBox box{{n.i, n.j, n.k}, {0, 0, 0}};
  for (std::int64_t k = 0; k + 1 < n.k; ++k) {
    for (std::int64_t j = 0; j + 1 < n.j; ++j) {
      for (std::int64_t i = 0; i + 1 < n.i; ++i) {
        int lo = 255, hi = 0;
        for (int c = 0; c < 8; ++c) {
          const std::uint8_t v =
              brick[((k + (c >> 2)) * n.j + j + ((c >> 1) & 1)) * n.i + i + (c & 1)];
          lo = std::min<int>(lo, v), hi = std::max<int>(hi, v);
        }
        bool visible = false;
        for (int q = lo; q <= hi; ++q) visible = visible || table[q].a > 0;
        if (!visible) continue;
        box.lo = {std::min(box.lo.i, i), std::min(box.lo.j, j), std::min(box.lo.k, k)};
        box.hi = {std::max(box.hi.i, i + 1), std::max(box.hi.j, j + 1), std::max(box.hi.k, k + 1)};
      }
    }
  }
  return box;
}

TEST(Occupancy, MatchesEveryCellChecked) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    const Index3 n{2 + static_cast<int>(rng() % 8), 2 + static_cast<int>(rng() % 8),
                   2 + static_cast<int>(rng() % 8)};
    // Smooth-ish values in a random band, so that some cells are visible and some not.
    const int base = static_cast<int>(rng() % 200), spread = 1 + static_cast<int>(rng() % 60);
    std::vector<std::uint8_t> brick(static_cast<std::size_t>(n.i * n.j * n.k));
    for (auto& v : brick) v = static_cast<std::uint8_t>(base + rng() % spread);
    // Opacity in one narrow window: cells whose corners straddle it are visible, though no
    // corner is.
    std::array<Rgba, 256> table{};
    const int w0 = base + static_cast<int>(rng() % spread);
    for (int q = w0; q < std::min(256, w0 + 1 + static_cast<int>(rng() % 3)); ++q)
      table[q].a = 0.5f;
    const CellBox want = bruteForce(brick, n, table), got = occupiedCells(brick.data(), n, table);
    ASSERT_EQ(got.empty(), want.empty()) << trial;
    if (want.empty()) continue;
    EXPECT_EQ(got.lo, want.lo) << trial;
    EXPECT_EQ(got.hi, want.hi) << trial;
  }
}

TEST(Occupancy, PeakBetweenCornersMakesTheCellVisible) {
  // One cell, corners 10 and 200; only the value 100 has opacity.
  std::vector<std::uint8_t> brick(8, 10);
  brick[7] = 200;
  std::array<Rgba, 256> table{};
  table[100].a = 1;
  const CellBox b = occupiedCells(brick.data(), {2, 2, 2}, table);
  EXPECT_FALSE(b.empty());
  table[100].a = 0;
  table[201].a = 1;  // beyond the corners
  EXPECT_TRUE(occupiedCells(brick.data(), {2, 2, 2}, table).empty());
}

}  // namespace
}  // namespace amrcast::render
