// Colouring invariant (docs/architecture.md lesson 2): no two items of a batch share a body; every item
// appears exactly once; batches are contiguous and keyed; fixed bodies take no colour.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "contacts/colouring.hpp"
#include "support.hpp"

using namespace pm2d;

namespace {
void check(const std::vector<Index>& a, const std::vector<Index>& b, const std::vector<std::uint8_t>& key,
           Index nb, int maxc, Colouring* out = nullptr) {
  Colouring c = colour_items(a, b, key, nb, maxc);
  ASSERT_EQ(c.perm.size(), a.size());
  std::vector<Index> sorted = c.perm;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], static_cast<Index>(i));
  std::vector<Index> pa(a.size()), pb(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) { pa[i] = a[c.perm[i]]; pb[i] = b[c.perm[i]]; }
  EXPECT_EQ(find_batch_conflict(pa, pb, c.batches, nb), -1);
  Index next = 0, overflow = 0;
  for (const Batch& bt : c.batches) {
    EXPECT_EQ(bt.begin, next);
    EXPECT_GT(bt.end, bt.begin);
    for (Index i = bt.begin; i < bt.end; ++i) EXPECT_EQ(key[c.perm[i]], bt.key);
    if (bt.serial()) overflow += bt.size();
    else EXPECT_LT(bt.colour, maxc);
    next = bt.end;
  }
  EXPECT_EQ(next, static_cast<Index>(a.size()));
  EXPECT_EQ(overflow, c.overflow);
  if (out) *out = c;
}
}  // namespace

TEST(Colouring, RandomGraphsAreConflictFree) {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    const Index nb = 50 + static_cast<Index>(rng() % 500);
    const std::size_t ne = 3 * static_cast<std::size_t>(nb);
    std::vector<Index> a(ne), b(ne);
    std::vector<std::uint8_t> key(ne);
    for (std::size_t i = 0; i < ne; ++i) {
      a[i] = static_cast<Index>(rng() % nb);
      do b[i] = static_cast<Index>(rng() % nb); while (b[i] == a[i]);
      if (rng() % 10 == 0) b[i] = kNone;  // a fixed body
      key[i] = static_cast<std::uint8_t>(rng() % 3);
    }
    check(a, b, key, nb, 24);
  }
}

TEST(Colouring, SmallBudgetOverflowsIntoSerialBatch) {
  // A star: every edge touches body 0, so only one edge per colour fits.
  std::vector<Index> a(10, 0), b(10);
  std::vector<std::uint8_t> key(10, 0);
  for (int i = 0; i < 10; ++i) b[i] = i + 1;
  Colouring c;
  check(a, b, key, 11, 4, &c);
  EXPECT_EQ(c.colours_used, 4);
  EXPECT_EQ(c.overflow, 6);
}

TEST(Colouring, FixedBodiesTakeNoColour) {
  // Items touching only fixed bodies and distinct particles all fit in colour 0.
  std::vector<Index> a = {0, 1, 2, 3}, b(4, kNone);
  std::vector<std::uint8_t> key(4, 0);
  Colouring c;
  check(a, b, key, 4, 24, &c);
  EXPECT_EQ(c.colours_used, 1);
}

TEST(Colouring, AssembledSpecimenIsConflictFreeWithFewColours) {
  World w = assemble(load_case(pm2d::testing::case_path("calibration/mortar.toml")));
  EXPECT_EQ(find_batch_conflict(w.C.a, w.C.b, w.C.batches, static_cast<Index>(w.P.size())), -1);
  EXPECT_LE(w.stats.colours, 24);
  EXPECT_EQ(w.stats.overflow, 0);
  std::vector<Index> none(w.WC.size(), kNone);
  EXPECT_EQ(find_batch_conflict(w.WC.p, none, w.WC.batches, static_cast<Index>(w.P.size())), -1);
  // Contact types are grouped: each batch holds one type.
  for (const Batch& bt : w.C.batches)
    for (Index i = bt.begin; i < bt.end; ++i) EXPECT_EQ(static_cast<int>(w.C.type[i]), bt.key);
}
