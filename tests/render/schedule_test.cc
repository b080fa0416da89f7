// The reduction schedule as a value, without MPI: for P = 1…64 (primes included) every rank
// below p2 ends a distinct strip holder, groups are symmetric, the fold pairs each extra rank
// with one sibling, and bad radices are refused with the message the user sees.
#include "render/compositing/schedule.h"

#include <gtest/gtest.h>

#include <set>

#include "common/error.h"

namespace amrcast::render::compositing {
namespace {

void checkSchedule(const Schedule& s, int P) {
  ASSERT_EQ(s.ranks, P);
  ASSERT_LE(s.p2, P);
  ASSERT_GT(2 * s.p2, P);  // the largest power of two <= P
  int product = 1;
  for (int k : s.radices) product *= k;
  EXPECT_EQ(product, s.p2) << "P=" << P;
  // Fold: ranks p2..P-1 each send to exactly one rank below p2, which receives from them alone.
  for (int r = 0; r < P; ++r) {
    if (s.foldsAway(r)) {
      EXPECT_EQ(s.foldTarget(r), r - s.p2);
      EXPECT_EQ(s.foldSource(s.foldTarget(r)), r);
    } else {
      EXPECT_EQ(s.foldTarget(r), -1);
      EXPECT_EQ(s.foldSource(r), r + s.p2 < P ? r + s.p2 : -1) << "P=" << P << " r=" << r;
    }
  }
  // Rounds: each group is k distinct ranks below p2 that name the same group, and r is the
  // member with its own digit. After all rounds the digits name every rank's strip uniquely.
  std::set<std::vector<int>> paths;
  for (int r = 0; r < s.p2; ++r) {
    std::vector<int> path;
    for (int round = 0; round < s.rounds(); ++round) {
      const int k = s.radices[round];
      const int d = s.digit(r, round);
      ASSERT_GE(d, 0);
      ASSERT_LT(d, k);
      EXPECT_EQ(s.member(r, round, d), r);
      std::set<int> group;
      for (int m = 0; m < k; ++m) {
        const int q = s.member(r, round, m);
        ASSERT_GE(q, 0);
        ASSERT_LT(q, s.p2);
        group.insert(q);
        EXPECT_EQ(s.digit(q, round), m);
        EXPECT_EQ(s.member(q, round, d), r);  // symmetric: q sees r in r's slot
      }
      EXPECT_EQ(static_cast<int>(group.size()), k);
      path.push_back(d);
    }
    paths.insert(path);
  }
  EXPECT_EQ(static_cast<int>(paths.size()), s.p2) << "P=" << P;
}

TEST(Schedule, BinarySwapForEveryRankCountUpTo64) {
  for (int P = 1; P <= 64; ++P) {
    const Schedule s = binarySwapSchedule(P);
    for (int k : s.radices) EXPECT_EQ(k, 2);
    checkSchedule(s, P);
  }
}

TEST(Schedule, RadixKDefaultsForEveryRankCountUpTo64) {
  for (int P = 1; P <= 64; ++P) {
    const Schedule s = radixKSchedule(P, {});
    checkSchedule(s, P);
    // Fours first, then at most one two.
    for (std::size_t i = 0; i + 1 < s.radices.size(); ++i) EXPECT_EQ(s.radices[i], 4);
  }
  EXPECT_EQ(radixKSchedule(32, {}).radices, (std::vector<int>{4, 4, 2}));
  EXPECT_EQ(radixKSchedule(13, {}).radices, (std::vector<int>{4, 2}));
  EXPECT_TRUE(radixKSchedule(1, {}).radices.empty());
}

TEST(Schedule, ExactPartnersForSevenRanks) {
  // P = 7: p2 = 4, ranks 4, 5, 6 fold into 0, 1, 2; then rounds of 2: {0,1} {2,3}, {0,2} {1,3}.
  const Schedule s = binarySwapSchedule(7);
  EXPECT_EQ(s.p2, 4);
  EXPECT_EQ(s.foldSource(0), 4);
  EXPECT_EQ(s.foldSource(2), 6);
  EXPECT_EQ(s.foldSource(3), -1);
  EXPECT_EQ(s.member(0, 0, 1), 1);
  EXPECT_EQ(s.member(2, 0, 1), 3);
  EXPECT_EQ(s.member(1, 1, 1), 3);
  EXPECT_EQ(s.member(3, 1, 0), 1);
  EXPECT_EQ(s.shift(1), 1);
}

TEST(Schedule, GivenRadicesAreCheckedBeforeAnyMessage) {
  EXPECT_EQ(radixKSchedule(16, {2, 8}).radices, (std::vector<int>{2, 8}));
  checkSchedule(radixKSchedule(16, {2, 8}), 16);
  checkSchedule(radixKSchedule(23, {16}), 23);
  auto message = [](int P, std::vector<int> k) {
    try {
      radixKSchedule(P, k);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(8, {3, 2}), "--radix: every factor must be a power of two >= 2");
  EXPECT_EQ(message(8, {1, 8}), "--radix: every factor must be a power of two >= 2");
  EXPECT_EQ(message(8, {4}),
            "--radix: the factors multiply to 4, not 8 (the largest power of two <= the number "
            "of ranks)");
  EXPECT_EQ(message(5, {4, 4}),
            "--radix: the factors multiply to 16, not 4 (the largest power of two <= the number "
            "of ranks)");
}

}  // namespace
}  // namespace amrcast::render::compositing
