// Laguerre (power) diagram contacts (docs/model.md §2.1): power-diagram identities, lattices,
// contact count of a dense packing, order independence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "generate/laguerre.hpp"
#include "generate/packing.hpp"

using namespace pm2d;

namespace {

struct Pts {
  std::vector<double> x, y, r;
};

/// Σ L_c d_ab + Σ L_b h_b  and  Σ cell areas. Cell area = ½ Σ_edges L·(signed distance of
/// the site to the edge); summed over cells, the two distances of a shared edge add to d_ab
/// (radical axis), so the first sum is 2 × domain area (when nothing is dropped).
std::pair<double, double> identities(const Pts& p, const LaguerreResult& res, double x0, double y0,
                                     double x1, double y1) {
  double s = 0;
  for (const auto& e : res.edges) s += e.length * std::hypot(p.x[e.b] - p.x[e.a], p.y[e.b] - p.y[e.a]);
  for (const auto& b : res.boundary) {
    const double h = b.side == Side::Bottom ? p.y[b.p] - y0
                     : b.side == Side::Right ? x1 - p.x[b.p]
                     : b.side == Side::Top   ? y1 - p.y[b.p]
                                             : p.x[b.p] - x0;
    s += b.length() * h;
  }
  return {s, std::accumulate(res.cell_area.begin(), res.cell_area.end(), 0.0)};
}

Pts packed(double L, std::uint64_t seed) {
  PackingParams pp;
  pp.r_min = 0.714e-3, pp.r_max = 1.19e-3, pp.seed = seed;
  const Discs d = pack_region(Region::rectangle(0, 0, L, L), pp);
  return {d.x, d.y, d.r};
}

}  // namespace

TEST(Laguerre, IdentitiesOnDensePacking) {
  const double L = 0.04;
  const Pts p = packed(L, 3);
  const LaguerreResult res = laguerre_contacts(p.x, p.y, p.r, 0, 0, L, L, 0.0);
  EXPECT_TRUE(res.hidden.empty());
  const auto [s, area] = identities(p, res, 0, 0, L, L);
  // Rounding only: each term is a product of O(mm) lengths; 1e-12 relative is ≫ ε·(#edges).
  EXPECT_NEAR(s / (2 * L * L), 1.0, 1e-12);
  EXPECT_NEAR(area / (L * L), 1.0, 1e-12);
  for (const auto& e : res.edges) {
    EXPECT_GE(e.length, 0.0);
    EXPECT_LT(e.a, e.b);
  }
  for (const auto& b : res.boundary) EXPECT_LT(b.s0, b.s1);
  EXPECT_TRUE(std::is_sorted(res.edges.begin(), res.edges.end(), [](auto& u, auto& v) {
    return u.a != v.a ? u.a < v.a : u.b < v.b;
  }));
  // About 3 contacts per particle (docs/model.md §3.1): edges / particles ≈ 2.5–3.
  const double ratio = static_cast<double>(res.edges.size()) / static_cast<double>(p.r.size());
  EXPECT_GT(ratio, 2.5);
  EXPECT_LT(ratio, 3.0);
  std::printf("%zu particles, %zu edges (%.3f per particle), %zu boundary pieces\n", p.r.size(),
              res.edges.size(), ratio, res.boundary.size());
}

TEST(Laguerre, DropShortEdges) {
  const double L = 0.03;
  const Pts p = packed(L, 4);
  const LaguerreResult all = laguerre_contacts(p.x, p.y, p.r, 0, 0, L, L, 0.0);
  const LaguerreResult some = laguerre_contacts(p.x, p.y, p.r, 0, 0, L, L, 0.2);
  EXPECT_GT(some.dropped_short, 0u);
  EXPECT_EQ(some.edges.size() + some.dropped_short, all.edges.size() + all.dropped_short);
  for (const auto& e : some.edges) EXPECT_GE(e.length, 0.2 * some.mean_edge);
}

TEST(Laguerre, SquareLattice) {
  // n × n equal discs at spacing a in a domain of n·a: every cell is an a × a square. The
  // four co-circular neighbours make the diagonal RT edges degenerate (length 0): dropped.
  const int n = 6;
  const double a = 2e-3, R = 1e-3;
  Pts p;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) p.x.push_back((i + 0.5) * a), p.y.push_back((j + 0.5) * a), p.r.push_back(R);
  const LaguerreResult res = laguerre_contacts(p.x, p.y, p.r, 0, 0, n * a, n * a);
  ASSERT_EQ(res.edges.size(), static_cast<std::size_t>(2 * n * (n - 1)));
  for (const auto& e : res.edges) EXPECT_NEAR(e.length, a, 1e-15);
  EXPECT_EQ(res.boundary.size(), static_cast<std::size_t>(4 * n));
  for (const auto& b : res.boundary) EXPECT_NEAR(b.length(), a, 1e-15);
  for (double c : res.cell_area) EXPECT_NEAR(c, a * a, 1e-18);
}

TEST(Laguerre, HexagonalLatticeAndWeights) {
  // Triangular lattice of equal discs at spacing a: interior Voronoi edges a/√3. Scaling
  // every weight by the same amount (all radii equal) must not change the diagram.
  const double a = 2e-3;
  const int nx = 8, ny = 8;
  Pts p;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      p.x.push_back((i + 0.5 * (j % 2) + 0.25) * a);
      p.y.push_back((j + 0.5) * a * std::sqrt(3.0) / 2);
      p.r.push_back(0.9e-3);
    }
  const double X = (nx + 0.5) * a, Y = ny * a * std::sqrt(3.0) / 2;
  const LaguerreResult res = laguerre_contacts(p.x, p.y, p.r, 0, 0, X, Y);
  auto inner = [&](Index k) {
    return p.x[k] > 1.5 * a && p.x[k] < X - 1.5 * a && p.y[k] > 1.5 * a && p.y[k] < Y - 1.5 * a;
  };
  std::size_t interior = 0;
  for (const auto& e : res.edges) {
    if (!inner(e.a) || !inner(e.b)) continue;  // cells cut by the domain may touch second neighbours
    EXPECT_NEAR(std::hypot(p.x[e.b] - p.x[e.a], p.y[e.b] - p.y[e.a]), a, 1e-15);
    EXPECT_NEAR(e.length, a / std::sqrt(3.0), 1e-15);
    ++interior;
  }
  EXPECT_GT(interior, 40u);
  Pts q = p;
  for (double& r : q.r) r = 0.3e-3;
  const LaguerreResult res2 = laguerre_contacts(q.x, q.y, q.r, 0, 0, X, Y);
  ASSERT_EQ(res2.edges.size(), res.edges.size());
  for (std::size_t k = 0; k < res.edges.size(); ++k) EXPECT_NEAR(res2.edges[k].length, res.edges[k].length, 1e-15);
}

TEST(Laguerre, PowerBisectorOfTwoDiscs) {
  // Two discs: the shared edge is the radical axis at d_A = (d² + R_A² − R_B²)/(2d) from A,
  // spanning the whole domain height.
  const std::vector<double> x{0.3, 0.7}, y{0.5, 0.5}, r{0.2, 0.1};
  const LaguerreResult res = laguerre_contacts(x, y, r, 0, 0, 1, 1);
  ASSERT_EQ(res.edges.size(), 1u);
  EXPECT_NEAR(res.edges[0].length, 1.0, 1e-15);
  const double dA = (0.16 + 0.04 - 0.01) / 0.8;
  EXPECT_NEAR(res.cell_area[0], 0.3 + dA, 1e-15);
  EXPECT_NEAR(res.cell_area[1], 1 - 0.3 - dA, 1e-15);
  EXPECT_EQ(res.boundary.size(), 6u);  // A: bottom, top, left; B: bottom, right, top
}

TEST(Laguerre, HiddenPointReported) {
  // A tiny disc inside a big one has no power cell: hidden in the triangulation when it is
  // interior (first case), an empty cell when it is on the convex hull (second case).
  {
    const std::vector<double> x{0.5, 0.52, 0.1, 0.9, 0.9, 0.1}, y{0.5, 0.5, 0.1, 0.1, 0.9, 0.9},
        r{0.3, 0.01, 0.05, 0.05, 0.05, 0.05};
    const LaguerreResult res = laguerre_contacts(x, y, r, 0, 0, 1, 1);
    ASSERT_EQ(res.hidden.size(), 1u);
    EXPECT_EQ(res.hidden[0], 1);
    EXPECT_EQ(res.cell_area[1], 0.0);
    for (const auto& e : res.edges) EXPECT_TRUE(e.a != 1 && e.b != 1);
    EXPECT_NEAR(std::accumulate(res.cell_area.begin(), res.cell_area.end(), 0.0), 1.0, 1e-14);
  }
  {
    const std::vector<double> x{0.5, 0.52, 0.9}, y{0.5, 0.5, 0.9}, r{0.3, 0.01, 0.05};
    const LaguerreResult res = laguerre_contacts(x, y, r, 0, 0, 1, 1);
    ASSERT_EQ(res.hidden.size(), 1u);
    EXPECT_EQ(res.hidden[0], 1);
  }
}

TEST(Laguerre, IndependentOfInputOrder) {
  const double L = 0.02;
  const Pts p = packed(L, 8);
  const std::size_t n = p.r.size();
  std::vector<Index> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::reverse(perm.begin(), perm.end());
  std::rotate(perm.begin(), perm.begin() + static_cast<long>(n / 3), perm.end());
  Pts q;  // q[k] = p[perm[k]]
  for (std::size_t k = 0; k < n; ++k) q.x.push_back(p.x[perm[k]]), q.y.push_back(p.y[perm[k]]), q.r.push_back(p.r[perm[k]]);
  const LaguerreResult a = laguerre_contacts(p.x, p.y, p.r, 0, 0, L, L);
  const LaguerreResult b = laguerre_contacts(q.x, q.y, q.r, 0, 0, L, L);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  std::map<std::pair<Index, Index>, double> ma;
  for (const auto& e : a.edges) ma[{e.a, e.b}] = e.length;
  for (const auto& e : b.edges) {
    const Index u = perm[e.a], v = perm[e.b];
    const auto it = ma.find({std::min(u, v), std::max(u, v)});
    ASSERT_NE(it, ma.end());
    EXPECT_NEAR(it->second, e.length, 1e-15);
  }
  for (std::size_t k = 0; k < n; ++k) EXPECT_NEAR(b.cell_area[k], a.cell_area[perm[k]], 1e-18);
}
