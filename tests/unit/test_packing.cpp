// Disc packing (docs/model.md §3.1 step 2): density, no overlap, containment, determinism.
#include <gtest/gtest.h>

#include <cmath>

#include "generate/packing.hpp"

using namespace pm2d;

namespace {

bool in_poly(const std::vector<V2>& p, V2 q) {
  bool in = false;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
    if ((p[j].y > q.y) != (p[i].y > q.y) &&
        q.x < p[j].x + (q.y - p[j].y) / (p[i].y - p[j].y) * (p[i].x - p[j].x))
      in = !in;
  return in;
}

double seg_dist(V2 a, V2 b, V2 q) {
  const V2 e = b - a;
  double t = dot(q - a, e) / dot(e, e);
  t = std::fmax(0.0, std::fmin(1.0, t));
  return norm(q - (a + t * e));
}

/// Brute force: max pair overlap / min R, max wall overlap / R, all centres in the region.
struct Check {
  double pair = 0, wall = 0;
  bool all_inside = true;
  double fraction = 0;
};
Check brute(const Region& reg, const Discs& d) {
  Check c;
  const std::size_t n = d.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dist = std::hypot(d.x[j] - d.x[i], d.y[j] - d.y[i]);
      const double ov = d.r[i] + d.r[j] - dist;
      if (ov > 0) c.pair = std::fmax(c.pair, ov / std::fmin(d.r[i], d.r[j]));
    }
  auto polys = reg.holes;
  polys.push_back(reg.outer);
  double a = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const V2 q{d.x[i], d.y[i]};
    bool in = in_poly(reg.outer, q);
    for (const auto& h : reg.holes) in = in && !in_poly(h, q);
    c.all_inside = c.all_inside && in;
    for (const auto& p : polys)
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double ov = d.r[i] - seg_dist(p[k], p[(k + 1) % p.size()], q);
        if (ov > 0) c.wall = std::fmax(c.wall, ov / d.r[i]);
      }
    a += M_PI * d.r[i] * d.r[i];
  }
  c.fraction = a / reg.area();
  return c;
}

}  // namespace

TEST(Packing, RegionArea) {
  Region r = Region::rectangle(0, 0, 2, 3);
  EXPECT_DOUBLE_EQ(r.area(), 6.0);
  r.holes.push_back({{0.5, 0.5}, {0.5, 1.5}, {1.5, 1.5}, {1.5, 0.5}});  // clockwise hole
  EXPECT_DOUBLE_EQ(r.area(), 5.0);
}

struct RectCase {
  double L, rmin, rmax;
};
class PackRect : public ::testing::TestWithParam<RectCase> {};

TEST_P(PackRect, DenseNoOverlapInside) {
  const RectCase c = GetParam();
  const Region reg = Region::rectangle(0, 0, c.L, c.L);
  PackingParams p;
  p.r_min = c.rmin, p.r_max = c.rmax, p.seed = 11;
  PackingStats st;
  const Discs d = pack_region(reg, p, &st);
  const Check k = brute(reg, d);
  EXPECT_GE(k.fraction, 0.83);
  EXPECT_NEAR(st.packing_fraction, k.fraction, 1e-4);  // stats clip the tiny wall overlaps
  EXPECT_LE(k.pair, p.overlap_tolerance);
  EXPECT_LE(k.wall, p.overlap_tolerance);
  EXPECT_TRUE(k.all_inside);
  EXPECT_NEAR(st.max_overlap_rel, k.pair, 1e-12);
  for (double r : d.r) {
    EXPECT_GE(r, c.rmin);
    EXPECT_LE(r, c.rmax);
  }
  std::printf("L=%g: %zu discs, fraction %.4f, max overlap %.4f R, wall %.4f R, %.2f s\n", c.L,
              d.size(), k.fraction, k.pair, k.wall, st.seconds);
}
INSTANTIATE_TEST_SUITE_P(Rectangles, PackRect,
                         ::testing::Values(RectCase{0.04, 0.714e-3, 1.19e-3},
                                           RectCase{0.2, 3e-3, 5e-3}));

TEST(Packing, SmallToleranceMeansSmallOverlap) {
  const Region reg = Region::rectangle(0, 0, 0.03, 0.03);
  PackingParams p;
  p.r_min = 0.714e-3, p.r_max = 1.19e-3, p.overlap_tolerance = 0.002;
  const Discs d = pack_region(reg, p);
  const Check k = brute(reg, d);
  EXPECT_LE(k.pair, 0.002);
  EXPECT_LE(k.wall, 0.002);
  EXPECT_GT(k.fraction, 0.78);
}

TEST(Packing, DeterministicFromSeed) {
  const Region reg = Region::rectangle(0, 0, 0.02, 0.02);
  PackingParams p;
  p.r_min = 0.714e-3, p.r_max = 1.19e-3, p.seed = 5;
  const Discs a = pack_region(reg, p), b = pack_region(reg, p);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.r, b.r);
  p.seed = 6;
  const Discs c = pack_region(reg, p);
  EXPECT_TRUE(c.size() != a.size() || c.x != a.x);
}

TEST(Packing, HoleStaysEmpty) {
  Region reg = Region::rectangle(0, 0, 0.05, 0.05);
  // A non-convex (L-shaped) hole, counter-clockwise like the outer polygon.
  reg.holes.push_back({{0.01, 0.01}, {0.035, 0.01}, {0.035, 0.02}, {0.02, 0.02}, {0.02, 0.04}, {0.01, 0.04}});
  PackingParams p;
  p.r_min = 0.714e-3, p.r_max = 1.19e-3;
  PackingStats st;
  const Discs d = pack_region(reg, p, &st);
  const Check k = brute(reg, d);
  EXPECT_TRUE(k.all_inside);
  EXPECT_LE(k.wall, p.overlap_tolerance);
  EXPECT_LE(k.pair, p.overlap_tolerance);
  EXPECT_GT(k.fraction, 0.80);
  std::printf("square minus L-hole: %zu discs, fraction %.4f\n", d.size(), k.fraction);
}

TEST(Packing, RejectsBadRadii) {
  PackingParams p;
  p.r_min = 2, p.r_max = 1;
  EXPECT_THROW(pack_region(Region::rectangle(0, 0, 1, 1), p), std::invalid_argument);
}
