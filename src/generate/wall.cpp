// Rubble-stone wall specimens (MODEL.md §3.1 steps 1–2; CASES.md §1, the wall lateral model).
//
// Stone generation (generate_stones). The section is the wall's cross-section: x (width W)
// runs through the wall thickness, y (height H) up. Rubble walls of this kind are two leaves
// of roughly one stone each across, tied by through-stones; the layout follows that build:
//  1. Through-stones: for each height h of specimen.through_stone_heights_rel, a band of
//     height ≈ kThroughHeight × stone size centred near h H, spanning the whole width, its
//     bed lines slightly inclined (random slope ≤ kBedSlope). Each band is one stone.
//  2. The zones between the bands (and the platens) are split into two leaves by a line near
//     x = W/2 (random offset ≤ kLeafJitter W at either end).
//  3. Each leaf zone is tessellated by a capacity-constrained power diagram (Aurenhammer,
//     Hoffmann & Aronov, Algorithmica 20, 1998; the Lloyd-plus-weights iteration of de Goes
//     et al., ACM TOG 31, 2012): round(φ W H / E[π d²/4]) stones in all, less the
//     through-stones, shared among the leaf zones by area; stone sizes (equal-area
//     diameters) d uniform in d̄ (1 ± spread), each cell's target area ∝ d²; seeds move to
//     their cell centroids (Lloyd: compact cells, no slivers), then are jittered
//     (kSeedJitter) so that joints are not all horizontal, while the power weights are
//     adjusted (a damped diagonal Newton step, dA_i/dw_i = Σ_j L_ij / (2 d_ij)) until every
//     cell has its target area. The cells are convex and tile the leaf; CGAL's regular
//     triangulation gives the neighbours (stones_cgal.cpp).
//  4. Each cell becomes a stone: every edge is moved inwards by half a mortar joint,
//     g_min/2 + λ u_e (u_e uniform in [0, 1) per edge; an edge on the domain boundary keeps a
//     whole joint g_min + λ u_e of mortar cover: bedding mortar on the platens, pointing on
//     the free faces), the corners are chamfered and rounded (random chamfer length
//     kChamfer × the shorter adjacent edge, a corner point pulled part way in), the edges
//     get intermediate points every ≈ kOutlineSpacing d̄, and every outline point is pulled
//     towards the centroid by λ kRoughness u. All moves are inwards along rays from the
//     centroid of a convex cell, so the outline stays a simple, star-shaped polygon inside
//     its cell: stones never overlap and every joint is ≥ g_min wide (wall_min_joint:
//     3 mean mortar diameters). Joints thus vary from g_min to ≈ g_min + 4λ along a stone.
//  5. λ (the joint scale) is found by bisection so that Σ stone area / (W H) equals
//     specimen.stone_area_fraction; the random draws are replayed identically for every λ.
//     When even λ = 0 leaves too little stone (joints of g_min everywhere), λ = 0 is kept and
//     the achieved fraction is reported (WallParticles::stone_area_fraction).
// Everything is drawn from std::mt19937_64 streams derived from run.seed (our own mapping to
// [0, 1), STYLE.md lesson 3), so the stones are a function of the case alone.
//
// Particles (generate_wall_particles): each stone is packed with stone particles and the
// domain minus all stones with mortar particles by pack_region (packing.cpp), every region
// with its own seed mix(run.seed, region). The regions are independent, so they are packed
// in parallel as a dynamic OpenMP loop whose results are stored by region index: the
// assembly is the same at any thread count. The mortar region (by far the largest) comes
// first in the loop, so the second thread packs the stones meanwhile.
#include "generate/wall.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <random>

#include "generate/stones.hpp"

namespace pm2d {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Layout constants (dimensionless; lengths relative to the mean stone size d̄ or the width W).
// Fixed here, not case keys: they shape the look of the rubble, not the quantities the
// study varies (area fraction, size, spread, through-stone heights are keys).
constexpr double kThroughHeight = 0.8;   // through-stone band height / d̄
constexpr double kBedSlope = 0.08;       // max slope of a through-stone bed line
constexpr double kLeafJitter = 0.06;     // max offset of the leaf joint from W/2, / W
constexpr int kLloydIterations = 25;
constexpr int kWeightIterations = 80;
constexpr double kSeedJitter = 0.30;     // seed jitter after Lloyd / √(cell area)
constexpr double kChamferMin = 0.10, kChamferMax = 0.42;  // chamfer / shorter adjacent edge
constexpr double kOutlineSpacing = 0.3;  // spacing of outline points / d̄
constexpr double kRoughness = 1.0;       // inward jitter of outline points / λ ...
constexpr double kAsperity = 0.025;      // ... plus this × d̄ (facets even at thin joints)
constexpr double kMinStoneParticles = 4; // a stone smaller than this many πr_max² is dropped

constexpr std::uint64_t kSaltStones = 0x53544f4e45530001ull;  // "STONES"
constexpr std::uint64_t kSaltShapes = 0x5348415045530002ull;
constexpr std::uint64_t kSaltPackStone = 0x5041434b53540003ull;
constexpr std::uint64_t kSaltPackMortar = 0x5041434b4d4f0004ull;

/// splitmix64 finaliser: independent streams from (seed, k).
std::uint64_t mix(std::uint64_t seed, std::uint64_t k) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (k + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// 53 random bits → [0, 1), identical on every platform (packing.cpp uses the same mapping).
double u01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }
double sym(std::mt19937_64& g) { return 2 * u01(g) - 1; }  // [−1, 1)

/// Keep the part of convex polygon P where n·x ≤ c.
std::vector<V2> clip_half(const std::vector<V2>& p, V2 n, double c) {
  std::vector<V2> out;
  const std::size_t m = p.size();
  for (std::size_t k = 0; k < m; ++k) {
    const V2 a = p[k], b = p[(k + 1) % m];
    const double fa = dot(n, a) - c, fb = dot(n, b) - c;
    if (fa <= 0) out.push_back(a);
    if ((fa <= 0) != (fb <= 0)) {
      const double t = fa / (fa - fb);
      out.push_back(a + t * (b - a));
    }
  }
  return out;
}

/// Drops vertices closer than EPS to their predecessor (and a closing duplicate).
std::vector<V2> dedupe(const std::vector<V2>& p, double eps) {
  std::vector<V2> out;
  for (const V2& v : p)
    if (out.empty() || norm(v - out.back()) > eps) out.push_back(v);
  while (out.size() > 1 && norm(out.front() - out.back()) <= eps) out.pop_back();
  return out;
}

/// A line y = y0 + (y1 − y0) x / W across the domain (a bed line).
struct Bed {
  double y0, y1;
  double at(double x, double W) const { return y0 + (y1 - y0) * x / W; }
};

/// A stone cell before shaping: convex, counter-clockwise.
struct Proto {
  std::vector<V2> cell;
  bool through = false;
  std::uint64_t shape_seed = 0;
};

struct Layout {
  double W, H, dbar, gmin;
};

bool on_boundary(V2 a, V2 b, const Layout& L) {
  const double e = 1e-9 * std::max(L.W, L.H);
  auto same = [e](double p, double q, double v) { return std::abs(p - v) < e && std::abs(q - v) < e; };
  return same(a.x, b.x, 0) || same(a.x, b.x, L.W) || same(a.y, b.y, 0) || same(a.y, b.y, L.H);
}

/// Step 4 of the header: the stone of a cell at joint scale LAMBDA (draws replayed from
/// the proto's own seed, so the result is a deterministic function of λ).
std::vector<V2> shape(const Proto& P, double lambda, const Layout& L) {
  std::mt19937_64 g(P.shape_seed);
  const std::vector<V2>& c = P.cell;
  const std::size_t m = c.size();
  // Inset, edge by edge.
  std::vector<V2> in = c;
  for (std::size_t e = 0; e < m && in.size() >= 3; ++e) {
    const V2 a = c[e], b = c[(e + 1) % m];
    const double len = norm(b - a);
    const double u = u01(g);
    if (len <= 0) continue;
    const V2 n{(b.y - a.y) / len, -(b.x - a.x) / len};  // outward (CCW polygon)
    const double d = (on_boundary(a, b, L) ? L.gmin : 0.5 * L.gmin) + lambda * u;
    in = clip_half(in, n, dot(n, a) - d);
  }
  in = dedupe(in, 1e-7 * L.dbar);
  if (in.size() < 3 || stones::signed_area(in) <= 0) return {};
  // Chamfered, rounded corners and intermediate outline points.
  const std::size_t q = in.size();
  std::vector<V2> out;
  std::vector<V2> a(q), b(q);
  for (std::size_t k = 0; k < q; ++k) {
    const V2 v = in[k], vp = in[(k + q - 1) % q], vn = in[(k + 1) % q];
    const double lp = norm(vp - v), ln = norm(vn - v);
    const double l = (kChamferMin + (kChamferMax - kChamferMin) * u01(g)) * std::min(lp, ln);
    a[k] = v + (l / lp) * (vp - v);
    b[k] = v + (l / ln) * (vn - v);
  }
  for (std::size_t k = 0; k < q; ++k) {
    const V2 v = in[k];
    const double rho = 0.2 + 0.8 * u01(g);  // 1: straight chamfer; smaller: rounder corner
    out.push_back(a[k]);
    out.push_back(v + rho * (0.5 * (a[k] + b[k]) - v));
    out.push_back(b[k]);
    const V2 s = b[k], t = a[(k + 1) % q];
    const int npts = 1 + static_cast<int>(norm(t - s) / (kOutlineSpacing * L.dbar));
    for (int i = 0; i < npts; ++i) {
      const double f = (i + 0.5 + 0.6 * (u01(g) - 0.5)) / npts;
      out.push_back(s + f * (t - s));
    }
  }
  // Inward roughness along rays from the centroid (keeps a star-shaped simple polygon).
  const V2 ctr = stones::centroid(in);
  for (V2& p : out) {
    const double r = norm(p - ctr);
    const double dr = (lambda * kRoughness + kAsperity * L.dbar) * u01(g);
    if (r > 0) p = ctr + std::max(0.5, 1 - dr / r) * (p - ctr);
  }
  return dedupe(out, 1e-7 * L.dbar);
}

/// Step 3: capacity-constrained power diagram of one leaf zone.
void tessellate_leaf(const std::vector<V2>& zone, int n, double spread, const Layout& L,
                     std::mt19937_64& g, std::vector<Proto>& protos) {
  const double A = stones::signed_area(zone);
  if (A <= 0 || n < 1) return;
  std::vector<double> target(n);
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double d = L.dbar * (1 + spread * sym(g));
    target[i] = d * d, sum += d * d;
  }
  for (double& t : target) t *= A / sum;
  double x0 = zone[0].x, x1 = x0, y0 = zone[0].y, y1 = y0;
  for (const V2& v : zone) x0 = std::min(x0, v.x), x1 = std::max(x1, v.x), y0 = std::min(y0, v.y), y1 = std::max(y1, v.y);
  std::vector<V2> seed(n);
  for (int i = 0; i < n; ++i) {
    for (int tries = 0;; ++tries) {
      const V2 p{x0 + (x1 - x0) * u01(g), y0 + (y1 - y0) * u01(g)};
      if (stones::inside(zone, p) || tries > 1000) {
        seed[i] = p;
        break;
      }
    }
  }
  std::vector<double> w(n, 0.0);
  std::vector<stones::Cell> cells;
  for (int it = 0; it < kLloydIterations + kWeightIterations; ++it) {
    cells = stones::power_cells(seed, w, zone);
    double worst = 0;
    std::vector<double> dw(n, 0.0);
    for (int i = 0; i < n; ++i) {
      const stones::Cell& C = cells[i];
      if (C.v.size() < 3) {
        dw[i] = 0.25 * target[i];  // empty cell: grow it
        worst = 1;
        continue;
      }
      const double a = stones::signed_area(C.v);
      worst = std::max(worst, std::abs(a - target[i]) / target[i]);
      double gain = 0;  // dA_i / dw_i
      for (std::size_t k = 0; k < C.v.size(); ++k) {
        const int j = C.label[k];
        if (j < 0) continue;
        const double len = norm(C.v[(k + 1) % C.v.size()] - C.v[k]);
        gain += len / (2 * norm(seed[j] - seed[i]));
      }
      if (gain > 0) dw[i] = 0.7 * (target[i] - a) / gain;
    }
    if (it >= kLloydIterations && worst < 1e-4) break;
    for (int i = 0; i < n; ++i) w[i] += dw[i];
    if (it < kLloydIterations) {
      for (int i = 0; i < n; ++i)
        if (cells[i].v.size() >= 3) seed[i] = stones::centroid(cells[i].v);
    }
    if (it == kLloydIterations - 1) {
      for (int i = 0; i < n; ++i) {
        const double j = kSeedJitter * std::sqrt(target[i]);
        const V2 p = seed[i] + V2{j * sym(g), j * sym(g)};
        if (stones::inside(zone, p)) seed[i] = p;
      }
    }
  }
  cells = stones::power_cells(seed, w, zone);
  for (int i = 0; i < n; ++i) {
    std::vector<V2> v = dedupe(cells[i].v, 1e-7 * L.dbar);
    if (v.size() < 3) continue;
    protos.push_back({std::move(v), false, 0});
  }
}

std::vector<V2> quad(const Bed& lo, const Bed& hi, double W) {
  return {{0, lo.y0}, {W, lo.y1}, {W, hi.y1}, {0, hi.y0}};
}

}  // namespace

double wall_min_joint(const Case& cs) {
  return 3 * (cs.specimen.mortar_radius_min + cs.specimen.mortar_radius_max);
}

std::vector<Stone> generate_stones(const Case& cs) {
  const SpecimenSection& s = cs.specimen;
  const Layout L{s.width, s.height, s.stone_size_mean, wall_min_joint(cs)};
  const double phi = s.stone_area_fraction, spread = s.stone_size_spread;
  const std::string where = cs.source_file.empty() ? std::string("case") : cs.source_file;
  if (L.dbar < 4 * L.gmin)
    throw InputError(fmt::format("{}: specimen.stone_size_mean = {} m is below 4 minimum mortar joints "
                                 "(4 × {} m = 3 mean mortar diameters each)", where, L.dbar, L.gmin));
  std::mt19937_64 g(mix(cs.run.seed, kSaltStones));

  // 1. Through-stone bands, bottom to top.
  std::vector<double> hs = s.through_stone_heights_rel;
  std::sort(hs.begin(), hs.end());
  std::vector<Bed> beds{{0.0, 0.0}};  // zone boundaries: bottom, (lo, hi) per band, top
  for (const double h : hs) {
    const double yc = h * L.H + 0.05 * L.dbar * sym(g);
    const double t = kThroughHeight * L.dbar * (1 + spread * sym(g));
    const double slo = kBedSlope * sym(g), shi = kBedSlope * sym(g);
    beds.push_back({yc - 0.5 * t - 0.5 * slo * L.W, yc - 0.5 * t + 0.5 * slo * L.W});
    beds.push_back({yc + 0.5 * t - 0.5 * shi * L.W, yc + 0.5 * t + 0.5 * shi * L.W});
  }
  beds.push_back({L.H, L.H});
  for (std::size_t k = 0; k + 1 < beds.size(); ++k) {
    const double gap = std::min(beds[k + 1].y0 - beds[k].y0, beds[k + 1].y1 - beds[k].y1);
    const bool zone = k % 2 == 0;  // even k: a leaf zone below bed k+1; odd: a band
    if (gap < (zone ? 4 * L.gmin : 2 * L.gmin))
      throw InputError(fmt::format(
          "{}: specimen.through_stone_heights_rel: through-stones too close to each other or to "
          "the platens (a gap of {:.4f} m between bed lines {} and {}; stone size {} m)",
          where, gap, k, k + 1, L.dbar));
  }

  std::vector<Proto> protos;
  std::vector<std::vector<V2>> leaves;
  for (std::size_t k = 0; k + 1 < beds.size(); ++k) {
    const std::vector<V2> q = quad(beds[k], beds[k + 1], L.W);
    if (k % 2 == 1) {
      protos.push_back({q, true, 0});
      continue;
    }
    // 2. Two leaves: split the zone by a line near x = W/2.
    const double xb = 0.5 * L.W + kLeafJitter * L.W * sym(g);
    const double xt = 0.5 * L.W + kLeafJitter * L.W * sym(g);
    const V2 pb{xb, beds[k].at(xb, L.W)}, pt{xt, beds[k + 1].at(xt, L.W)};
    const V2 dir = pt - pb;
    const V2 n{dir.y, -dir.x};  // points to the right of the upward line
    leaves.push_back(dedupe(clip_half(q, n, dot(n, pb)), 1e-9));                 // left
    leaves.push_back(dedupe(clip_half(q, -1.0 * n, dot(-1.0 * n, pb)), 1e-9));   // right
  }
  // Stone count: the whole wall's stone area over the mean stone area E[πd²/4] gives the
  // total; the leaves share what the through-stones leave, in proportion to their areas
  // (largest remainders), at least one stone each. So the mean stone size follows
  // specimen.stone_size_mean although the through-stones are larger than the rest.
  const double mean_area = 0.25 * kPi * L.dbar * L.dbar * (1 + spread * spread / 3);
  const int n_total = static_cast<int>(std::lround(phi * L.W * L.H / mean_area));
  const int n_leaves = std::max(static_cast<int>(leaves.size()), n_total - static_cast<int>(hs.size()));
  std::vector<double> la(leaves.size());
  double la_sum = 0;
  for (std::size_t z = 0; z < leaves.size(); ++z) la_sum += (la[z] = std::max(0.0, stones::signed_area(leaves[z])));
  std::vector<int> count(leaves.size(), 1);
  std::vector<double> rem(leaves.size(), 0.0);
  int given = static_cast<int>(leaves.size());
  for (std::size_t z = 0; z < leaves.size(); ++z) {
    const double quota = std::max(1.0, n_leaves * la[z] / la_sum);
    count[z] = static_cast<int>(std::floor(quota));
    rem[z] = quota - count[z];
    given += count[z] - 1;
  }
  while (given < n_leaves) {
    std::size_t best = 0;
    for (std::size_t z = 1; z < leaves.size(); ++z)
      if (rem[z] > rem[best]) best = z;
    ++count[best], rem[best] = -1, ++given;
  }
  // 3. Each leaf: a capacity-constrained power diagram.
  for (std::size_t z = 0; z < leaves.size(); ++z) tessellate_leaf(leaves[z], count[z], spread, L, g, protos);
  for (std::size_t i = 0; i < protos.size(); ++i) protos[i].shape_seed = mix(mix(cs.run.seed, kSaltShapes), i);

  // 5. Joint scale λ for the target area fraction (bisection; fraction decreases with λ).
  const double min_area = kMinStoneParticles * kPi * s.stone_radius_max * s.stone_radius_max;
  auto build = [&](double lambda) {
    std::vector<Stone> out;
    for (const Proto& P : protos) {
      std::vector<V2> poly = shape(P, lambda, L);
      if (poly.size() >= 3 && stones::signed_area(poly) >= min_area) out.push_back({std::move(poly), P.through});
    }
    return out;
  };
  auto fraction = [&](const std::vector<Stone>& st) {
    double a = 0;
    for (const Stone& x : st) a += stones::signed_area(x.polygon);
    return a / (L.W * L.H);
  };
  double lo = 0, hi = 0.5 * L.dbar;
  if (fraction(build(lo)) <= phi) return build(lo);
  while (fraction(build(hi)) > phi && hi < 4 * L.dbar) hi *= 2;
  for (int it = 0; it < 60 && hi - lo > 1e-9 * L.dbar; ++it) {
    const double mid = 0.5 * (lo + hi);
    (fraction(build(mid)) > phi ? lo : hi) = mid;
  }
  // The larger λ of the bracket: the fraction is at most a hair below the target.
  return build(hi);
}

WallParticles generate_wall_particles(const Case& cs) {
  using clock = std::chrono::steady_clock;
  const SpecimenSection& s = cs.specimen;
  WallParticles out;
  const auto t0 = clock::now();
  if (s.stones_file.empty()) {
    out.stones = generate_stones(cs);
  } else {
    std::filesystem::path p(s.stones_file);
    if (p.is_relative() && !cs.source_file.empty()) p = std::filesystem::path(cs.source_file).parent_path() / p;
    out.stones = read_stones_file(p.string(), s.width, s.height);
  }
  const auto t1 = clock::now();
  out.seconds_stones = std::chrono::duration<double>(t1 - t0).count();

  const int ns = static_cast<int>(out.stones.size());
  // Region 0: the mortar (domain minus all stones); region 1 + i: stone i.
  std::vector<Region> regions(ns + 1);
  regions[0] = Region::rectangle(0, 0, s.width, s.height);
  for (const Stone& st : out.stones) regions[0].holes.push_back(st.polygon);
  for (int i = 0; i < ns; ++i) regions[i + 1].outer = out.stones[i].polygon;
  std::vector<Discs> discs(ns + 1);
  std::vector<PackingStats> stats(ns + 1);
  std::vector<std::exception_ptr> errors(ns + 1);
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k <= ns; ++k) {
    try {
      PackingParams pp;
      if (k == 0) {
        pp.r_min = s.mortar_radius_min, pp.r_max = s.mortar_radius_max;
        pp.seed = mix(cs.run.seed, kSaltPackMortar);
      } else {
        pp.r_min = s.stone_radius_min, pp.r_max = s.stone_radius_max;
        pp.seed = mix(mix(cs.run.seed, kSaltPackStone), static_cast<std::uint64_t>(k - 1));
      }
      discs[k] = pack_region(regions[k], pp, &stats[k]);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);

  double area_stone = 0, filled_stone = 0;
  auto append = [&](const Discs& d, Material m, Index stone) {
    for (std::size_t j = 0; j < d.size(); ++j) {
      out.discs.x.push_back(d.x[j]), out.discs.y.push_back(d.y[j]), out.discs.r.push_back(d.r[j]);
      out.material.push_back(m), out.stone.push_back(stone);
    }
  };
  double size_sum = 0;
  out.packing_fraction_stone_min = ns > 0 ? 1.0 : 0.0;
  for (int i = 0; i < ns; ++i) {
    out.packing_fraction_stone_min = std::min(out.packing_fraction_stone_min, stats[i + 1].packing_fraction);
    append(discs[i + 1], Material::Stone, i);
    const double a = regions[i + 1].area();
    area_stone += a;
    filled_stone += stats[i + 1].packing_fraction * a;
    size_sum += std::sqrt(4 * a / kPi);
  }
  out.stone_particles = out.discs.size();
  append(discs[0], Material::Mortar, kNone);
  out.mortar_particles = out.discs.size() - out.stone_particles;
  out.stone_area_fraction = area_stone / (s.width * s.height);
  out.packing_fraction_stone = area_stone > 0 ? filled_stone / area_stone : 0.0;
  out.packing_fraction_mortar = stats[0].packing_fraction;
  out.mean_stone_size = ns > 0 ? size_sum / ns : 0.0;

  // Thinnest joint: stone–stone outlines (bounding-box prefilter) and stone–boundary.
  double jmin = 1e300;
  for (int i = 0; i < ns; ++i) {
    const auto& a = out.stones[i].polygon;
    double ax0 = 1e300, ax1 = -1e300, ay0 = 1e300, ay1 = -1e300;
    for (const V2& v : a) {
      jmin = std::min({jmin, v.x, s.width - v.x, v.y, s.height - v.y});
      ax0 = std::min(ax0, v.x), ax1 = std::max(ax1, v.x), ay0 = std::min(ay0, v.y), ay1 = std::max(ay1, v.y);
    }
    for (int j = i + 1; j < ns; ++j) {
      const auto& b = out.stones[j].polygon;
      bool near = false;
      for (const V2& v : b)
        near = near || (v.x > ax0 - jmin && v.x < ax1 + jmin && v.y > ay0 - jmin && v.y < ay1 + jmin);
      if (near) jmin = std::min(jmin, stones::outline_distance(a, b));
    }
  }
  out.min_joint = ns > 0 ? jmin : 0.0;
  out.seconds_packing = std::chrono::duration<double>(clock::now() - t1).count();
  return out;
}

std::string describe_wall(const WallParticles& w) {
  std::size_t through = 0;
  for (const Stone& s : w.stones) through += s.through ? 1 : 0;
  return fmt::format(
      "wall: {} stones ({} through), stone area fraction {:.4f}, mean stone size {:.4f} m, "
      "thinnest joint {:.4f} m; particles: {} stone (packing {:.4f}, lowest stone {:.4f}), {} mortar "
      "(packing {:.4f}); stones {:.2f} s, packing {:.2f} s",
      w.stones.size(), through, w.stone_area_fraction, w.mean_stone_size, w.min_joint,
      w.stone_particles, w.packing_fraction_stone, w.packing_fraction_stone_min, w.mortar_particles,
      w.packing_fraction_mortar,
      w.seconds_stones, w.seconds_packing);
}

}  // namespace pm2d
