// Wall particles (docs/model.md §3.1 step 2) on the quick wall: every particle inside its region,
// no overlap beyond the packing tolerance, packing fractions, determinism across seeds and
// thread counts, stones read from a file, and the Laguerre contacts over the whole assembly
// (§2.1, §3.1 step 3) giving s–s, m–s and m–m contacts and no hidden particle.
#include <gtest/gtest.h>

#include <array>
#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <filesystem>
#include <fstream>

#include "generate/laguerre.hpp"
#include "generate/stones.hpp"
#include "generate/wall.hpp"
#include "scene/assemble.hpp"
#include "support.hpp"

using namespace pm2d;

namespace {

constexpr double kTol = 0.02;  // PackingParams::overlap_tolerance (relative to the radius)

Case quick() { return load_case(pm2d::testing::case_path("quick/wall-quick.toml")); }

double distance_to_outline(const std::vector<V2>& p, V2 q) {
  double d = 1e300;
  for (std::size_t k = 0; k < p.size(); ++k) d = std::fmin(d, stones::segment_distance(p[k], p[(k + 1) % p.size()], q));
  return d;
}

/// The checks shared by the generated and the file-read walls.
void expect_valid_particles(const Case& cs, const WallParticles& w) {
  const SpecimenSection& s = cs.specimen;
  const std::size_t n = w.discs.size();
  ASSERT_EQ(w.material.size(), n);
  ASSERT_EQ(w.stone.size(), n);
  ASSERT_EQ(w.stone_particles + w.mortar_particles, n);
  std::size_t ns = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const V2 q{w.discs.x[i], w.discs.y[i]};
    const double r = w.discs.r[i];
    ASSERT_GE(q.x - r, -kTol * r);
    ASSERT_LE(q.x + r, s.width + kTol * r);
    ASSERT_GE(q.y - r, -kTol * r);
    ASSERT_LE(q.y + r, s.height + kTol * r);
    if (w.material[i] == Material::Stone) {
      ++ns;
      ASSERT_GE(r, s.stone_radius_min * (1 - 1e-12));
      ASSERT_LE(r, s.stone_radius_max * (1 + 1e-12));
      ASSERT_GE(w.stone[i], 0);
      ASSERT_LT(w.stone[i], static_cast<Index>(w.stones.size()));
      const auto& poly = w.stones[w.stone[i]].polygon;
      ASSERT_TRUE(stones::inside(poly, q)) << "stone particle " << i << " outside stone " << w.stone[i];
      ASSERT_GE(distance_to_outline(poly, q), r * (1 - kTol)) << "particle " << i;
    } else {
      ASSERT_EQ(w.stone[i], kNone);
      ASSERT_GE(r, s.mortar_radius_min * (1 - 1e-12));
      ASSERT_LE(r, s.mortar_radius_max * (1 + 1e-12));
      for (const Stone& st : w.stones) {
        ASSERT_FALSE(stones::inside(st.polygon, q)) << "mortar particle " << i << " inside a stone";
        ASSERT_GE(distance_to_outline(st.polygon, q), r * (1 - kTol)) << "mortar particle " << i;
      }
    }
  }
  EXPECT_EQ(ns, w.stone_particles);
  // Pair overlaps (all particles together, stone against mortar too) on a cell grid.
  const double h = 2 * std::fmax(s.stone_radius_max, s.mortar_radius_max);
  const int nx = static_cast<int>(std::ceil(s.width / h)) + 1, ny = static_cast<int>(std::ceil(s.height / h)) + 1;
  std::vector<std::vector<int>> cell(static_cast<std::size_t>(nx * ny));
  auto cid = [&](double x, double y) {
    return std::clamp(static_cast<int>(y / h), 0, ny - 1) * nx + std::clamp(static_cast<int>(x / h), 0, nx - 1);
  };
  for (std::size_t i = 0; i < n; ++i) cell[cid(w.discs.x[i], w.discs.y[i])].push_back(static_cast<int>(i));
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cid(w.discs.x[i], w.discs.y[i]) % nx, cy = cid(w.discs.x[i], w.discs.y[i]) / nx;
    for (int jy = std::max(0, cy - 1); jy <= std::min(ny - 1, cy + 1); ++jy)
      for (int jx = std::max(0, cx - 1); jx <= std::min(nx - 1, cx + 1); ++jx)
        for (int j : cell[jy * nx + jx]) {
          if (j <= static_cast<int>(i)) continue;
          const double d = std::hypot(w.discs.x[j] - w.discs.x[i], w.discs.y[j] - w.discs.y[i]);
          const double ov = w.discs.r[i] + w.discs.r[j] - d;
          if (ov > 0) worst = std::fmax(worst, ov / std::fmin(w.discs.r[i], w.discs.r[j]));
        }
  }
  EXPECT_LE(worst, kTol);
}

bool same(const WallParticles& a, const WallParticles& b) {
  return a.discs.x == b.discs.x && a.discs.y == b.discs.y && a.discs.r == b.discs.r &&
         a.stone == b.stone && a.material == b.material;
}

}  // namespace

TEST(WallGeneration, QuickWallParticles) {
  const Case cs = quick();
  const WallParticles w = generate_wall_particles(cs);
  std::cout << describe_wall(w) << "\n";
  expect_valid_particles(cs, w);
  EXPECT_NEAR(w.stone_area_fraction, cs.specimen.stone_area_fraction, 2e-3);
  // Coarse quick-wall stone particles (4–7 mm in 8 cm stones) pack less densely than the
  // full wall's (≥ 0.83, see the report in wall.cpp); mortar reaches the target.
  EXPECT_GE(w.packing_fraction_stone, 0.74);
  EXPECT_GE(w.packing_fraction_mortar, 0.82);
  EXPECT_GE(w.min_joint, wall_min_joint(cs) * (1 - 1e-9));
  EXPECT_GT(w.stone_particles, 100u);
  EXPECT_GT(w.mortar_particles, 1000u);
  // Every stone holds particles.
  std::vector<int> per(w.stones.size(), 0);
  for (Index s : w.stone)
    if (s >= 0) ++per[s];
  for (std::size_t k = 0; k < per.size(); ++k) EXPECT_GE(per[k], 3) << "stone " << k;
}

TEST(WallGeneration, DeterministicAcrossSeedsAndThreads) {
  Case cs = quick();
  WallParticles a, b;
  {
    pm2d::testing::Threads t(1);
    a = generate_wall_particles(cs);
  }
  {
    pm2d::testing::Threads t(2);
    b = generate_wall_particles(cs);
  }
  EXPECT_TRUE(same(a, b)) << "1 vs 2 threads";
  cs.run.seed = 5;
  const WallParticles c = generate_wall_particles(cs);
  EXPECT_FALSE(same(a, c));
  expect_valid_particles(cs, c);
}

TEST(WallGeneration, StonesFromFile) {
  const auto dir = std::filesystem::temp_directory_path() / "pm2d_test_wall";
  std::filesystem::create_directories(dir);
  const auto path = dir / "stones.csv";
  {
    std::ofstream f(path);
    f << "stone_id,x,y\n";
    // an irregular hexagon in the left leaf, a quadrilateral in the right one, a through-stone
    f << "10,0.02,0.03\n10,0.07,0.015\n10,0.09,0.05\n10,0.085,0.11\n10,0.04,0.12\n10,0.015,0.08\n10,0.02,0.03\n";
    f << "11,0.11,0.02\n11,0.185,0.03\n11,0.18,0.12\n11,0.12,0.11\n11,0.11,0.02\n";
    f << "12,0.005,0.15\n12,0.195,0.145\n12,0.19,0.21\n12,0.02,0.2\n12,0.005,0.15\n";
  }
  Case cs = quick();
  cs.specimen.stones_file = path.string();
  const WallParticles w = generate_wall_particles(cs);
  ASSERT_EQ(w.stones.size(), 3u);
  EXPECT_TRUE(w.stones[2].through);
  expect_valid_particles(cs, w);
  // relative to the case file's folder
  Case rel = quick();
  rel.source_file = (dir / "case.toml").string();
  rel.specimen.stones_file = "stones.csv";
  EXPECT_TRUE(same(w, generate_wall_particles(rel)));
}

TEST(WallGeneration, LaguerreContactsOfAllTypes) {
  const Case cs = quick();
  const WallParticles w = generate_wall_particles(cs);
  const LaguerreResult lag =
      laguerre_contacts(w.discs.x, w.discs.y, w.discs.r, 0, 0, cs.specimen.width, cs.specimen.height);
  EXPECT_TRUE(lag.hidden.empty());
  std::array<std::size_t, kContactTypes> count{};
  for (const LaguerreEdge& e : lag.edges)
    ++count[static_cast<int>(classify_contact(w.material[e.a], w.stone[e.a], w.material[e.b], w.stone[e.b]))];
  EXPECT_GT(count[static_cast<int>(ContactType::SS)], 100u);
  EXPECT_GT(count[static_cast<int>(ContactType::MS)], 100u);
  EXPECT_GT(count[static_cast<int>(ContactType::MM)], 1000u);
  // about 3 contacts per particle (docs/model.md §3.1)
  const double per = static_cast<double>(lag.edges.size()) / static_cast<double>(w.discs.size());
  EXPECT_GT(per, 2.5);
  EXPECT_LT(per, 3.2);
  // No particle of one stone touches another stone's particles directly: joints ≥ g_min.
  for (const LaguerreEdge& e : lag.edges) {
    if (w.material[e.a] == Material::Stone && w.material[e.b] == Material::Stone) {
      EXPECT_EQ(w.stone[e.a], w.stone[e.b]) << "particles " << e.a << ", " << e.b;
    }
  }
}

TEST(WallGeneration, BlockyLayoutReproducesItsAssemblyBitForBit) {
  // The blocky layout (specimen.layout = "blocky", the generator of pm2d ≤ 0.1 before the
  // rubble layout) must give the same assembly as before the rubble layout was added: the
  // state hash of the assembled quick wall, pinned from that version's `pm2d generate`.
  Case cs = quick();
  ASSERT_EQ(cs.specimen.layout, StoneLayout::Blocky);
  World w = assemble(cs);
  EXPECT_EQ(state_hash(w), "d049fe93c9507fe9");
}

TEST(WallGeneration, RubbleQuickStudyWallParticles) {
  // The quick study's wall (cases/walls/quick.toml over urm.toml) with the rubble layout.
  Case cs = load_case(pm2d::testing::case_path("walls/urm.toml"));
  cs.specimen.stone_radius_min = 9.0e-3, cs.specimen.stone_radius_max = 15.0e-3;
  cs.specimen.mortar_radius_min = 2.2e-3, cs.specimen.mortar_radius_max = 3.6e-3;
  cs.specimen.stone_area_fraction = 0.60;
  ASSERT_EQ(cs.specimen.layout, StoneLayout::Rubble);
  const WallParticles w = generate_wall_particles(cs);
  expect_valid_particles(cs, w);
  EXPECT_GE(w.min_joint, wall_min_joint(cs) * (1 - 1e-9));
  World a = assemble(cs);
  EXPECT_GT(a.stats.layout.trace_vertical, 1.0);
  EXPECT_EQ(a.stats.layout.stones, w.stones.size());
}
