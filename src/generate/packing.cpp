// Dense random disc packing inside a polygonal region (docs/model.md §3.1 step 2).
//
// Method: adaptive "grow and relax" (a soft-disc jamming protocol) with radius re-assignment.
//  1. Radii r_k uniform in [r_min, r_max] are drawn until Σ π r² reaches
//     target_fraction × region area; centres are drawn uniformly inside the region.
//  2. All radii are scaled by a common factor s, starting where the scaled packing fraction
//     is 0.5. The discs move to minimise the harmonic overlap energy
//     E = ½ Σ_pairs δ² + ½ k_w Σ_walls δ_w²  (δ = overlap, δ_w = disc–wall overlap)
//     with FIRE (Bitzek et al., PRL 97, 170201, 2006): damped inertial descent, far faster
//     than plain gradient descent near jamming.
//  3. s grows by 0.1 % on every iteration whose largest relative overlap is below 3 %, so
//     the packing is compressed about as fast as it relaxes; the walls are packed against
//     by the same process (no separate boundary seeding).
//  4. Every 30 iterations the radii are permuted: the disc with the k-th most room gets the
//     k-th largest radius. A permutation keeps the drawn radius distribution exactly, and
//     letting sizes move to the cavities that fit them (the idea of swap moves, cf. Brito,
//     Lerner & Wyart, PRX 8, 031050, 2018) lifts the jammed fraction by ≈ 0.01–0.015 over
//     plain compression (measured: 0.04 m square 0.818 → 0.835; 0.1 m square 0.833 → 0.848).
//     A greedy pairwise swap between neighbours was tried and gave nothing.
//  5. At full size (radii inflated by 1e-5) the discs relax until every inflated overlap is
//     below 1e-5 (true overlaps ≤ 0), or for 1000 iterations (the last 500 without
//     permutation); if the largest overlap is then ≤ ½ overlap_tolerance the packing is
//     accepted, else the target was above this region's random jamming density: the 0.5 %
//     most overlapped discs are removed and the round repeats. A small overlap_tolerance
//     therefore buys near-zero overlaps for a lower packing fraction. Should the growth
//     itself stall (jammed far below the target, e.g. discs squeezed into a sliver between
//     stones) the missing share of discs (φ ∝ s²) is removed, the most overlapped first.
//  6. A final exact check (every pair on a cell grid, every disc against every nearby
//     boundary segment and a point-in-region test) removes any disc that still violates
//     the tolerance (a safety net; normally nothing is removed), then measures the stats.
//
// Measured (Release, one core): 0.04 m square, r 0.714–1.19 mm: φ 0.832–0.839 over seeds
// 1–5, max overlap ≈ 0.005–0.009 R, 0.15 s; 0.2 m square, r 3–5 mm: φ 0.843;
// 0.2 × 0.6 m, mortar radii: 35 077 discs, φ 0.850, 4.9 s.
//
// Neighbours: a Verlet list (pairs within r_i + r_j + skin, built on a uniform cell grid)
// rebuilt when the accumulated displacement plus radius growth could exceed the skin.
// Boundary segments sit in their own cell grid, each stored in every cell it could reach.
// Wall distance is unsigned (nearest point on a segment): a centre cannot cross a wall
// because each step is capped at a small fraction of r_min and the wall is stiffer than a
// disc pair; the final check catches a centre that did.
//
// Determinism (docs/architecture.md lesson 3): serial, fixed iteration order, std::mt19937_64 with our
// own 53-bit mapping to [0, 1) (std::uniform_real_distribution is implementation-defined),
// only +, −, ×, ÷ and sqrt (correctly rounded), compiled with -ffp-contract=off.
#include "generate/packing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace pm2d {

namespace {

constexpr double kPi = 3.14159265358979323846;

double signed_area(const std::vector<V2>& p) {
  double a = 0;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) a += cross(p[i], p[(i + 1) % n]);
  return 0.5 * a;
}

/// Even–odd crossing test (the polygon is simple, so even–odd equals non-zero winding).
bool in_polygon(const std::vector<V2>& p, V2 q) {
  bool in = false;
  const std::size_t n = p.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const V2 a = p[j], b = p[i];
    if ((a.y > q.y) != (b.y > q.y)) {
      const double xc = a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x);
      if (q.x < xc) in = !in;
    }
  }
  return in;
}

struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(V2 q) const { return q.x >= x0 && q.x <= x1 && q.y >= y0 && q.y <= y1; }
};

Box bbox(const std::vector<V2>& p) {
  Box b{p[0].x, p[0].y, p[0].x, p[0].y};
  for (const V2& v : p) {
    b.x0 = std::min(b.x0, v.x), b.y0 = std::min(b.y0, v.y);
    b.x1 = std::max(b.x1, v.x), b.y1 = std::max(b.y1, v.y);
  }
  return b;
}

/// Squared distance from q to segment [a, b] and the parameter t ∈ [0, 1] of the nearest point.
double seg_dist2(V2 a, V2 b, V2 q, double& t, V2& c) {
  const V2 e = b - a;
  const double ee = dot(e, e);
  t = ee > 0 ? dot(q - a, e) / ee : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  c = a + t * e;
  const V2 d = q - c;
  return dot(d, d);
}

/// 64-bit draw → double in [0, 1) with 53 random bits: identical on every platform.
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

/// Uniform cell grid over a box; cell (i, j) is row-major.
struct Grid {
  double x0 = 0, y0 = 0, h = 1;
  int nx = 1, ny = 1;
  void init(const Box& b, double cell) {
    x0 = b.x0, y0 = b.y0, h = cell;
    nx = std::max(1, static_cast<int>(std::ceil((b.x1 - b.x0) / h)));
    ny = std::max(1, static_cast<int>(std::ceil((b.y1 - b.y0) / h)));
  }
  int ix(double x) const { return std::clamp(static_cast<int>((x - x0) / h), 0, nx - 1); }
  int iy(double y) const { return std::clamp(static_cast<int>((y - y0) / h), 0, ny - 1); }
  int cell(double x, double y) const { return iy(y) * nx + ix(x); }
  int cells() const { return nx * ny; }
};

/// The boundary of a region as segments, each stored in every grid cell whose points could
/// lie within `reach` of it (so a query from a disc centre looks in one cell only).
struct Boundary {
  std::vector<V2> a, b;
  Grid grid;
  std::vector<int> start, items;  // CSR: cell → segments

  void build(const Region& region, const Box& box, double cell, double reach) {
    auto add = [&](const std::vector<V2>& p) {
      for (std::size_t i = 0; i < p.size(); ++i) {
        a.push_back(p[i]);
        b.push_back(p[(i + 1) % p.size()]);
      }
    };
    add(region.outer);
    for (const auto& h : region.holes) add(h);
    grid.init(box, cell);
    const double half_diag = 0.5 * std::sqrt(2.0) * cell;
    const double lim = half_diag + reach;
    std::vector<std::pair<int, int>> cs;  // (cell, segment)
    for (std::size_t s = 0; s < a.size(); ++s) {
      const int i0 = grid.ix(std::min(a[s].x, b[s].x) - reach);
      const int i1 = grid.ix(std::max(a[s].x, b[s].x) + reach);
      const int j0 = grid.iy(std::min(a[s].y, b[s].y) - reach);
      const int j1 = grid.iy(std::max(a[s].y, b[s].y) + reach);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const V2 c{grid.x0 + (i + 0.5) * cell, grid.y0 + (j + 0.5) * cell};
          double t;
          V2 q;
          if (seg_dist2(a[s], b[s], c, t, q) <= lim * lim)
            cs.emplace_back(j * grid.nx + i, static_cast<int>(s));
        }
    }
    start.assign(grid.cells() + 1, 0);
    for (const auto& p : cs) ++start[p.first + 1];
    for (int c = 0; c < grid.cells(); ++c) start[c + 1] += start[c];
    items.resize(cs.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (const auto& p : cs) items[fill[p.first]++] = p.second;  // segment order kept
  }
};

struct RegionTest {
  const Region& region;
  Box outer_box;
  std::vector<Box> hole_box;
  explicit RegionTest(const Region& r) : region(r), outer_box(bbox(r.outer)) {
    for (const auto& h : r.holes) hole_box.push_back(bbox(h));
  }
  bool inside(V2 q) const {
    if (!outer_box.contains(q) || !in_polygon(region.outer, q)) return false;
    for (std::size_t k = 0; k < region.holes.size(); ++k)
      if (hole_box[k].contains(q) && in_polygon(region.holes[k], q)) return false;
    return true;
  }
};

// Tuning of the protocol (dimensionless; lengths relative to r_min). Chosen by measurement
// on the rectangles of the tests: they change speed and density by a few per mille.
constexpr double kInflate = 1e-5;       // radii inflation at the end: true overlaps ≤ 0
constexpr double kGrowth = 1e-3;        // relative growth of s per relaxed iteration
constexpr double kGrowBelow = 3e-2;     // grow only while max overlap / r < this
constexpr double kWallStiffness = 4;    // wall spring / pair spring
constexpr double kSkin = 0.4;           // Verlet skin / r_min
constexpr double kMaxStep = 0.05;       // max displacement per iteration / r_min
constexpr int kStallIterations = 300;   // no growth this long: jammed during the growth
constexpr int kFinalIterations = 1000;  // relaxation budget at full size per round
constexpr double kAccept = 0.5;         // accept overlaps ≤ kAccept × overlap_tolerance
constexpr double kRemoveShare = 5e-3;   // share of discs removed per jammed round
constexpr int kRankEvery = 30;          // iterations between radius re-assignments

class Packer {
 public:
  Packer(const Region& region, const PackingParams& p) : region_(region), test_(region), p_(p) {}

  Discs run(PackingStats* stats);

 private:
  void place();
  void sort_spatially();
  void build_lists();
  double forces();  // returns max relative overlap; fills fx_, fy_, over_
  void rank_assign();
  void remove(const std::vector<char>& kill);
  Discs validate(PackingStats* stats);

  const Region& region_;
  RegionTest test_;
  PackingParams p_;
  Box box_;
  Boundary bnd_;
  Grid grid_;
  std::vector<double> x_, y_, r0_, vx_, vy_, fx_, fy_, over_, xb_, yb_;
  std::vector<int> pi_, pj_, wi_, ws_;  // pair list, wall list (wall list sorted by disc)
  std::vector<int> adj_start_, adj_, wstart_;  // CSR: disc → listed neighbours / walls
  double s_ = 1, s_built_ = 1, skin_ = 0;
  long iterations_ = 0;
  std::size_t removed_jammed_ = 0;
};

void Packer::place() {
  std::mt19937_64 g(p_.seed);
  const double target = p_.target_fraction * region_.area();
  const double dr = p_.r_max - p_.r_min;
  double sum = 0;
  while (sum < target) {
    const double r = p_.r_min + dr * uniform01(g);
    r0_.push_back(r);
    sum += kPi * r * r;
  }
  // The last disc overshoots; drop it when that is closer to the target.
  if (!r0_.empty() && sum - target > 0.5 * kPi * r0_.back() * r0_.back()) r0_.pop_back();
  const double w = box_.x1 - box_.x0, h = box_.y1 - box_.y0;
  const std::size_t n = r0_.size();
  x_.resize(n), y_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int tries = 0;; ++tries) {
      const V2 q{box_.x0 + w * uniform01(g), box_.y0 + h * uniform01(g)};
      if (test_.inside(q)) {
        x_[i] = q.x, y_[i] = q.y;
        break;
      }
      if (tries > 100000) throw std::runtime_error("pack_region: cannot place a point in the region");
    }
  }
}

/// Cell order (row-major) so that neighbours are close in memory.
void Packer::sort_spatially() {
  const std::size_t n = r0_.size();
  std::vector<int> key(n), order(n);
  for (std::size_t i = 0; i < n; ++i) key[i] = grid_.cell(x_[i], y_[i]);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  auto perm = [&](std::vector<double>& v) {
    std::vector<double> t(n);
    for (std::size_t i = 0; i < n; ++i) t[i] = v[order[i]];
    v.swap(t);
  };
  perm(x_), perm(y_), perm(r0_);
}

void Packer::build_lists() {
  const int n = static_cast<int>(r0_.size());
  std::vector<int> start(grid_.cells() + 1, 0), items(n);
  std::vector<int> cell(n);
  for (int i = 0; i < n; ++i) ++start[(cell[i] = grid_.cell(x_[i], y_[i])) + 1];
  for (int c = 0; c < grid_.cells(); ++c) start[c + 1] += start[c];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) items[fill[cell[i]]++] = i;
  }
  pi_.clear(), pj_.clear(), wi_.clear(), ws_.clear();
  for (int i = 0; i < n; ++i) {
    const double ri = s_ * r0_[i];
    const int cx = cell[i] % grid_.nx, cy = cell[i] / grid_.nx;
    for (int jy = std::max(0, cy - 1); jy <= std::min(grid_.ny - 1, cy + 1); ++jy)
      for (int jx = std::max(0, cx - 1); jx <= std::min(grid_.nx - 1, cx + 1); ++jx) {
        const int c = jy * grid_.nx + jx;
        for (int k = start[c]; k < start[c + 1]; ++k) {
          const int j = items[k];
          if (j <= i) continue;
          const double dx = x_[j] - x_[i], dy = y_[j] - y_[i];
          const double lim = ri + s_ * r0_[j] + skin_;
          if (dx * dx + dy * dy < lim * lim) pi_.push_back(i), pj_.push_back(j);
        }
      }
    const int bc = bnd_.grid.cell(x_[i], y_[i]);
    for (int k = bnd_.start[bc]; k < bnd_.start[bc + 1]; ++k) {
      const int sg = bnd_.items[k];
      double t;
      V2 c;
      const double lim = ri + skin_;
      if (seg_dist2(bnd_.a[sg], bnd_.b[sg], {x_[i], y_[i]}, t, c) < lim * lim)
        wi_.push_back(i), ws_.push_back(sg);
    }
  }
  adj_start_.assign(n + 1, 0);
  for (std::size_t k = 0; k < pi_.size(); ++k) ++adj_start_[pi_[k] + 1], ++adj_start_[pj_[k] + 1];
  for (int i = 0; i < n; ++i) adj_start_[i + 1] += adj_start_[i];
  adj_.resize(2 * pi_.size());
  {
    std::vector<int> fill(adj_start_.begin(), adj_start_.end() - 1);
    for (std::size_t k = 0; k < pi_.size(); ++k) adj_[fill[pi_[k]]++] = pj_[k], adj_[fill[pj_[k]]++] = pi_[k];
  }
  wstart_.assign(n + 1, 0);
  for (int i : wi_) ++wstart_[i + 1];
  for (int i = 0; i < n; ++i) wstart_[i + 1] += wstart_[i];
  xb_ = x_, yb_ = y_;
  s_built_ = s_;
}

/// Give the largest radii to the discs with the most room: a permutation of the radii,
/// so the radius distribution is kept exactly.
void Packer::rank_assign() {
  const int n = static_cast<int>(r0_.size());
  std::vector<double> room(n);
  for (int i = 0; i < n; ++i) {
    double a = s_ * r0_[i] + skin_;
    for (int k = adj_start_[i]; k < adj_start_[i + 1]; ++k) {
      const int m = adj_[k];
      const double dx = x_[m] - x_[i], dy = y_[m] - y_[i];
      const double d = std::sqrt(dx * dx + dy * dy);
      // share the gap (or overlap) in proportion to the radii
      const double ri = s_ * r0_[i], rm = s_ * r0_[m];
      a = std::min(a, d * ri / (ri + rm));
    }
    for (int k = wstart_[i]; k < wstart_[i + 1]; ++k) {
      double t;
      V2 c;
      a = std::min(a, std::sqrt(seg_dist2(bnd_.a[ws_[k]], bnd_.b[ws_[k]], {x_[i], y_[i]}, t, c)));
    }
    room[i] = a / s_;
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return room[a] < room[b]; });
  std::vector<double> radii = r0_;
  std::sort(radii.begin(), radii.end());
  for (int q = 0; q < n; ++q) r0_[order[q]] = radii[q];
}


double Packer::forces() {
  const std::size_t n = r0_.size();
  std::fill(fx_.begin(), fx_.end(), 0.0);
  std::fill(fy_.begin(), fy_.end(), 0.0);
  std::fill(over_.begin(), over_.end(), 0.0);
  double maxrel = 0;
  for (std::size_t k = 0; k < pi_.size(); ++k) {
    const int i = pi_[k], j = pj_[k];
    const double dx = x_[j] - x_[i], dy = y_[j] - y_[i];
    const double ri = s_ * r0_[i], rj = s_ * r0_[j], rs = ri + rj;
    const double d2 = dx * dx + dy * dy;
    if (d2 >= rs * rs) continue;
    const double d = std::sqrt(d2);
    const double delta = rs - d;
    double nx = 1, ny = 0;  // coincident centres: any fixed direction separates them
    if (d > 0) nx = dx / d, ny = dy / d;
    fx_[i] -= delta * nx, fy_[i] -= delta * ny;
    fx_[j] += delta * nx, fy_[j] += delta * ny;
    const double rel = delta / std::min(ri, rj);
    over_[i] = std::max(over_[i], rel), over_[j] = std::max(over_[j], rel);
    maxrel = std::max(maxrel, rel);
  }
  for (std::size_t k = 0; k < wi_.size(); ++k) {
    const int i = wi_[k], sg = ws_[k];
    double t;
    V2 c;
    const double ri = s_ * r0_[i];
    const double d2 = seg_dist2(bnd_.a[sg], bnd_.b[sg], {x_[i], y_[i]}, t, c);
    // A vertex is owned by the segment that starts there, so it pushes once.
    if (d2 >= ri * ri || t >= 1.0) continue;
    const double d = std::sqrt(d2);
    if (d <= 0) continue;  // centre on the wall: the final check removes it if it stays
    const double delta = ri - d;
    fx_[i] += kWallStiffness * delta * (x_[i] - c.x) / d;
    fy_[i] += kWallStiffness * delta * (y_[i] - c.y) / d;
    over_[i] = std::max(over_[i], delta / ri);
    maxrel = std::max(maxrel, delta / ri);
  }
  (void)n;
  return maxrel;
}

void Packer::remove(const std::vector<char>& kill) {
  std::size_t m = 0;
  for (std::size_t i = 0; i < r0_.size(); ++i) {
    if (kill[i]) continue;
    x_[m] = x_[i], y_[m] = y_[i], r0_[m] = r0_[i], vx_[m] = vx_[i], vy_[m] = vy_[i];
    ++m;
  }
  for (auto* v : {&x_, &y_, &r0_, &vx_, &vy_, &fx_, &fy_, &over_}) v->resize(m);
}

Discs Packer::run(PackingStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(p_.r_min > 0) || p_.r_max < p_.r_min)
    throw std::invalid_argument("pack_region: need 0 < r_min <= r_max");
  if (region_.outer.size() < 3) throw std::invalid_argument("pack_region: outer polygon needs 3 vertices");
  box_ = bbox(region_.outer);
  skin_ = kSkin * p_.r_min;
  const double rmax_end = p_.r_max * (1 + kInflate);
  grid_.init(box_, 2 * rmax_end + skin_);
  bnd_.build(region_, box_, 2 * rmax_end + skin_, rmax_end + skin_);

  place();
  const std::size_t n0 = r0_.size();
  sort_spatially();
  vx_.assign(n0, 0), vy_.assign(n0, 0), fx_.assign(n0, 0), fy_.assign(n0, 0), over_.assign(n0, 0);

  const double s_end = 1 + kInflate;
  s_ = std::min(s_end, std::sqrt(0.5 / p_.target_fraction));
  build_lists();

  // FIRE constants (Bitzek et al. 2006, their recommended set); unit mass and stiffness,
  // so the time unit is 1/√(k/m) and the stable step ≈ 2/√(2·contacts·k_w) ≈ 0.4.
  const double dt_max = 0.25, f_inc = 1.1, f_dec = 0.5, a_start = 0.1, f_a = 0.99;
  const int n_min = 5;
  double dt = 0.05, alpha = a_start;
  int n_pos = 0, since_progress = 0;
  const double max_step = kMaxStep * p_.r_min;
  const long max_iter = 200000 + 50 * static_cast<long>(n0);
  long it = 0;
  for (; it < max_iter; ++it) {
    const std::size_t n = r0_.size();
    // Verlet-list validity: pairs move closer by ≤ 2·max displacement and grow by
    // ≤ 2·(s − s_built)·r_max.
    double md2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = x_[i] - xb_[i], dy = y_[i] - yb_[i];
      md2 = std::max(md2, dx * dx + dy * dy);
    }
    if (2 * std::sqrt(md2) + 2 * (s_ - s_built_) * p_.r_max >= skin_) build_lists();

    const double maxrel = forces();
    // Overlap removal: discs with an overlap above `limit`, the worst first, at most k.
    auto remove_worst = [&](std::size_t k, double limit) {
      std::vector<int> order(n);
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return over_[a] > over_[b]; });
      k = std::clamp<std::size_t>(k, 1, n);
      std::vector<char> kill(n, 0);
      std::size_t killed = 0;
      for (std::size_t q = 0; q < k && over_[order[q]] > limit; ++q) kill[order[q]] = 1, ++killed;
      if (killed == 0) kill[order[0]] = 1, killed = 1;
      removed_jammed_ += killed;
      remove(kill);
      build_lists();
      std::fill(vx_.begin(), vx_.end(), 0.0), std::fill(vy_.begin(), vy_.end(), 0.0);
      dt = 0.05, alpha = a_start, n_pos = 0, since_progress = 0;
    };
    if (s_ < s_end) {
      if (maxrel < kGrowBelow) {
        s_ = std::min(s_end, s_ * (1 + kGrowth));
        since_progress = 0;
      } else if (++since_progress > kStallIterations) {
        // Jammed well below the target: remove the missing growth's share (φ ∝ s²) of
        // the discs, the most overlapped first.
        const double share = 1 - (s_ * s_) / (s_end * s_end) + 2e-3;
        remove_worst(static_cast<std::size_t>(share * n), 0.0);
        continue;
      }
    } else {
      if (maxrel < kInflate) break;  // converged: true overlaps ≤ 0
      if (++since_progress > kFinalIterations) {
        // Not relaxed to zero overlap: accept overlaps within half the tolerance, else
        // the packing is jammed above its random close packing; thin it and go on.
        if (maxrel <= kAccept * p_.overlap_tolerance) break;
        remove_worst(static_cast<std::size_t>(kRemoveShare * n), kAccept * p_.overlap_tolerance);
        continue;
      }
    }
    if (kRankEvery > 0 && it > 0 && it % static_cast<long>(kRankEvery) == 0 && (s_ < s_end || since_progress < kFinalIterations / 2)) rank_assign();
    // FIRE step (semi-implicit Euler).
    double P = 0, vv = 0, ff = 0;
    for (std::size_t i = 0; i < n; ++i) {
      P += fx_[i] * vx_[i] + fy_[i] * vy_[i];
      vv += vx_[i] * vx_[i] + vy_[i] * vy_[i];
      ff += fx_[i] * fx_[i] + fy_[i] * fy_[i];
    }
    if (P > 0) {
      const double mix = ff > 0 ? alpha * std::sqrt(vv / ff) : 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        vx_[i] = (1 - alpha) * vx_[i] + mix * fx_[i];
        vy_[i] = (1 - alpha) * vy_[i] + mix * fy_[i];
      }
      if (++n_pos > n_min) dt = std::min(dt * f_inc, dt_max), alpha *= f_a;
    } else {
      std::fill(vx_.begin(), vx_.end(), 0.0), std::fill(vy_.begin(), vy_.end(), 0.0);
      dt *= f_dec, alpha = a_start, n_pos = 0;
    }
    for (std::size_t i = 0; i < n; ++i) {
      vx_[i] += dt * fx_[i], vy_[i] += dt * fy_[i];
      double ux = dt * vx_[i], uy = dt * vy_[i];
      const double u2 = ux * ux + uy * uy;
      if (u2 > max_step * max_step) {
        const double c = max_step / std::sqrt(u2);
        ux *= c, uy *= c;
      }
      x_[i] += ux, y_[i] += uy;
    }
  }
  iterations_ = it;
  Discs out = validate(stats);
  if (stats) stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

/// Exact check at the true radii; removes what violates the tolerance, then measures.
Discs Packer::validate(PackingStats* stats) {
  const int n = static_cast<int>(r0_.size());
  const double tol = p_.overlap_tolerance;
  std::vector<char> kill(n, 0);
  // Walls: centre in the region, disc clear of every segment (within tol × R).
  std::vector<double> wall_rel(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const V2 q{x_[i], y_[i]};
    if (!test_.inside(q)) {
      kill[i] = 1;
      continue;
    }
    const int bc = bnd_.grid.cell(q.x, q.y);
    double dmin2 = 1e300;
    for (int k = bnd_.start[bc]; k < bnd_.start[bc + 1]; ++k) {
      const int sg = bnd_.items[k];
      double t;
      V2 c;
      dmin2 = std::min(dmin2, seg_dist2(bnd_.a[sg], bnd_.b[sg], q, t, c));
    }
    const double dmin = std::sqrt(dmin2);
    wall_rel[i] = std::max(0.0, (r0_[i] - dmin) / r0_[i]);
    if (wall_rel[i] > tol) kill[i] = 1;
  }
  // Pairs on a cell grid at the true radii, every pair once (j > i).
  Grid g;
  g.init(box_, 2 * p_.r_max);
  std::vector<int> start(g.cells() + 1, 0), items(n), cell(n);
  for (int i = 0; i < n; ++i) ++start[(cell[i] = g.cell(x_[i], y_[i])) + 1];
  for (int c = 0; c < g.cells(); ++c) start[c + 1] += start[c];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) items[fill[cell[i]]++] = i;
  }
  struct Bad {
    int i, j;
  };
  std::vector<Bad> bad;
  std::vector<int> nbad(n, 0);
  auto pair_rel = [&](int i, int j) {
    const double dx = x_[j] - x_[i], dy = y_[j] - y_[i];
    const double rs = r0_[i] + r0_[j];
    const double d2 = dx * dx + dy * dy;
    if (d2 >= rs * rs) return 0.0;
    return (rs - std::sqrt(d2)) / std::min(r0_[i], r0_[j]);
  };
  auto for_pairs = [&](auto&& f) {
    for (int i = 0; i < n; ++i) {
      const int cx = cell[i] % g.nx, cy = cell[i] / g.nx;
      for (int jy = std::max(0, cy - 1); jy <= std::min(g.ny - 1, cy + 1); ++jy)
        for (int jx = std::max(0, cx - 1); jx <= std::min(g.nx - 1, cx + 1); ++jx) {
          const int c = jy * g.nx + jx;
          for (int k = start[c]; k < start[c + 1]; ++k)
            if (items[k] > i) f(i, items[k]);
        }
    }
  };
  for_pairs([&](int i, int j) {
    if (pair_rel(i, j) > tol) bad.push_back({i, j}), ++nbad[i], ++nbad[j];
  });
  // Greedy: for each violating pair still standing, drop the disc in more violations.
  for (const Bad& b : bad)
    if (!kill[b.i] && !kill[b.j]) kill[nbad[b.j] > nbad[b.i] ? b.j : b.i] = 1;

  Discs out;
  double area_sum = 0, wall_max = 0, pair_max = 0;
  for (int i = 0; i < n; ++i) {
    if (kill[i]) continue;
    out.x.push_back(x_[i]), out.y.push_back(y_[i]), out.r.push_back(r0_[i]);
    // Σ πR² clipped to the region: a disc within tolerance of a wall loses the circular
    // segment beyond its nearest wall (zero in the normal case, overlaps being ≤ 0).
    const double r = r0_[i], hgt = wall_rel[i] * r;
    double cap = 0;
    if (hgt > 0) cap = r * r * std::acos((r - hgt) / r) - (r - hgt) * std::sqrt(2 * r * hgt - hgt * hgt);
    area_sum += kPi * r * r - cap;
    wall_max = std::max(wall_max, wall_rel[i]);
  }
  for_pairs([&](int i, int j) {
    if (!kill[i] && !kill[j]) pair_max = std::max(pair_max, pair_rel(i, j));
  });
  if (stats) {
    const double a = region_.area();
    stats->packing_fraction = a > 0 ? area_sum / a : 0.0;
    stats->max_overlap_rel = pair_max;
    stats->max_wall_overlap_rel = wall_max;
    stats->iterations = iterations_;
    stats->removed_jammed = removed_jammed_;
    stats->removed_invalid = static_cast<std::size_t>(std::count(kill.begin(), kill.end(), 1));
  }
  return out;
}

}  // namespace

double Region::area() const {
  double a = outer.size() >= 3 ? std::abs(signed_area(outer)) : 0.0;
  for (const auto& h : holes)
    if (h.size() >= 3) a -= std::abs(signed_area(h));
  return a;
}

Region Region::rectangle(double x0, double y0, double x1, double y1) {
  Region r;
  r.outer = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  return r;
}

Discs pack_region(const Region& region, const PackingParams& params, PackingStats* stats) {
  Packer p(region, params);
  return p.run(stats);
}

}  // namespace pm2d
