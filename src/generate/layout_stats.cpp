#include "generate/layout_stats.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

#include "generate/stones.hpp"

namespace pm2d {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

/// Second moments about the centroid (Ixx = ∫(y−ȳ)², Iyy = ∫(x−x̄)², Ixy = ∫(x−x̄)(y−ȳ)).
struct Moments {
  double a, ixx, iyy, ixy;
};
Moments moments(const std::vector<V2>& p) {
  const V2 c = stones::centroid(p);
  double a = 0, ixx = 0, iyy = 0, ixy = 0;
  for (std::size_t i = 0, n = p.size(); i < n; ++i) {
    const V2 u = p[i] - c, w = p[(i + 1) % n] - c;
    const double k = cross(u, w);
    a += 0.5 * k;
    ixx += k * (u.y * u.y + u.y * w.y + w.y * w.y) / 12;
    iyy += k * (u.x * u.x + u.x * w.x + w.x * w.x) / 12;
    ixy += k * (u.x * w.y + 2 * u.x * u.y + 2 * w.x * w.y + w.x * u.y) / 24;
  }
  return {a, ixx, iyy, ixy};
}
/// Shortest 8-connected path through MORTAR cells (nx × ny, cell size hx × hy) from the
/// first to the last column (ACROSS) or row, inside the middle 3/4 of the other direction;
/// 0 when there is none. Dijkstra with a binary heap.
double min_trace(const std::vector<char>& mortar, int nx, int ny, double hx, double hy, bool across) {
  const int lo = across ? ny / 8 : nx / 8, hi = across ? ny - ny / 8 : nx - nx / 8;
  auto ok = [&](int i, int j) {
    if (i < 0 || j < 0 || i >= nx || j >= ny) return false;
    const int band = across ? j : i;
    return band >= lo && band < hi && mortar[static_cast<std::size_t>(j) * nx + i];
  };
  std::vector<double> dist(mortar.size(), 1e300);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  const int starts = across ? ny : nx;
  for (int k = 0; k < starts; ++k) {
    const int i = across ? 0 : k, j = across ? k : 0;
    if (!ok(i, j)) continue;
    const std::size_t c = static_cast<std::size_t>(j) * nx + i;
    dist[c] = 0.5 * (across ? hx : hy);
    q.push({dist[c], c});
  }
  const double hd = std::hypot(hx, hy);
  while (!q.empty()) {
    const auto [d, c] = q.top();
    q.pop();
    if (d > dist[c]) continue;
    const int i = static_cast<int>(c % nx), j = static_cast<int>(c / nx);
    if (across ? i == nx - 1 : j == ny - 1) return d + 0.5 * (across ? hx : hy);
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if ((di == 0 && dj == 0) || !ok(i + di, j + dj)) continue;
        const double step = di != 0 && dj != 0 ? hd : (di != 0 ? hx : hy);
        const std::size_t n = static_cast<std::size_t>(j + dj) * nx + (i + di);
        if (d + step < dist[n]) dist[n] = d + step, q.push({dist[n], n});
      }
  }
  return 0;
}
}  // namespace

LayoutStats layout_statistics(const std::vector<std::vector<V2>>& stones, const std::vector<bool>& through,
                              double W, double H) {
  LayoutStats s;
  std::vector<double> size;
  double c2 = 0, s2 = 0;  // doubled-angle resultant of the long axes
  double perim = 0, area = 0, round = 0, len_h = 0, len_v = 0, len_all = 0, incl = 0, aspect = 0;
  for (std::size_t i = 0; i < stones.size(); ++i) {
    const auto& p = stones[i];
    if (p.size() < 3) continue;
    ++s.stones;
    if (i < through.size() && through[i]) ++s.through;
    const Moments m = moments(p);
    const double D = std::sqrt(4 * m.a / kPi);
    size.push_back(D);
    // Principal values of [[Iyy, −Ixy], [−Ixy, Ixx]] (the spread of x and y about the centroid).
    const double mean = 0.5 * (m.ixx + m.iyy), dev = std::hypot(0.5 * (m.iyy - m.ixx), m.ixy);
    const double lmax = mean + dev, lmin = std::max(mean - dev, 1e-300);
    aspect += std::sqrt(lmax / lmin);
    const double theta = 0.5 * std::atan2(2 * m.ixy, m.iyy - m.ixx);  // long axis from x
    c2 += std::cos(2 * theta), s2 += std::sin(2 * theta);
    double P = 0;
    for (std::size_t k = 0, n = p.size(); k < n; ++k) {
      const V2 e = p[(k + 1) % n] - p[k];
      const double l = norm(e);
      P += l;
      const double inc = std::atan2(std::abs(e.y), std::abs(e.x)) * kDeg;  // [0, 90]
      len_all += l, incl += l * inc;
      if (inc <= 15) len_h += l;
      if (inc >= 75) len_v += l;
    }
    perim += P, area += m.a, round += P / (kPi * D);
  }
  if (s.stones == 0) return s;
  const double n = static_cast<double>(s.stones);
  double sum = 0, sq = 0;
  for (double D : size) sum += D;
  s.size_mean = sum / n;
  for (double D : size) sq += (D - s.size_mean) * (D - s.size_mean);
  s.size_cv = s.stones > 1 ? std::sqrt(sq / (n - 1)) / s.size_mean : 0.0;
  std::vector<double> sorted = size;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (double D : size) s.small += D < 0.6 * median ? 1 : 0;
  s.aspect_mean = aspect / n;
  const double R = std::hypot(c2, s2) / n;
  s.orientation_spread_deg = R > 1e-12 ? std::min(90.0, 0.5 * std::sqrt(-2 * std::log(R)) * kDeg) : 90.0;
  s.joint_horizontal_fraction = len_h / len_all;
  s.joint_vertical_fraction = len_v / len_all;
  s.joint_mean_inclination_deg = incl / len_all;
  s.interface_per_area = perim / area;
  s.roundness_mean = round / n;
  // Minimum traces on a raster of the mortar (cell centres outside every stone).
  const double h = W / 200;
  const int nx = 200, ny = std::max(1, static_cast<int>(std::lround(H / h)));
  std::vector<char> mortar(static_cast<std::size_t>(nx) * ny, 1);
  for (const auto& p : stones) {
    if (p.size() < 3) continue;
    for (int j = 0; j < ny; ++j) {
      const double y = (j + 0.5) * H / ny;
      std::vector<double> xs;
      for (std::size_t k = 0, m = p.size(); k < m; ++k) {
        const V2 a = p[k], b = p[(k + 1) % m];
        if ((a.y > y) != (b.y > y)) xs.push_back(a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x));
      }
      std::sort(xs.begin(), xs.end());
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2)
        for (int i = std::max(0, static_cast<int>(std::ceil(xs[k] / h - 0.5))); i < nx && (i + 0.5) * h < xs[k + 1]; ++i)
          mortar[static_cast<std::size_t>(j) * nx + i] = 0;
    }
  }
  s.trace_horizontal = min_trace(mortar, nx, ny, h, H / ny, true) / W;
  s.trace_vertical = min_trace(mortar, nx, ny, h, H / ny, false) / H;
  return s;
}

}  // namespace pm2d
