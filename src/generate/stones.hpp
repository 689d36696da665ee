// Polygon geometry for the stones (implemented with CGAL in stones_cgal.cpp, the only file of
// the stone code that may include CGAL; see CMakeLists.txt) plus small std-only helpers.
#pragma once
#include <string>
#include <vector>

#include "core/types.hpp"

namespace pm2d::stones {

/// A convex cell of a power diagram; edge k runs from vertex k to vertex k+1 and carries
/// label[k]: ≥ 0 the neighbouring seed, < 0 the clip polygon's edge −1 − label.
struct Cell {
  std::vector<V2> v;
  std::vector<int> label;
};

/// Power (Laguerre) diagram of SEEDS with weights W (power distance |x − p|² − w), each cell
/// clipped by the convex counter-clockwise polygon CLIP. A seed whose cell is empty (hidden
/// in the regular triangulation, or outside CLIP) gets an empty cell. Deterministic.
std::vector<Cell> power_cells(const std::vector<V2>& seeds, const std::vector<double>& w,
                              const std::vector<V2>& clip);

/// True when the closed polygon through P (last vertex ≠ first) is simple (no edge crosses
/// or touches a non-adjacent edge, no repeated vertex). Exact predicates.
bool is_simple(const std::vector<V2>& p);

/// Area of the intersection of the interiors of two simple polygons (any orientation);
/// exact construction, so touching polygons give exactly 0.
double overlap_area(const std::vector<V2>& a, const std::vector<V2>& b);

/// Stone K (0-based, in file order) of the stones file PATH, for messages: "stone 7 (lines
/// 30–34)" (its id and line range); implemented with the reader in stone_file.cpp.
std::string file_stone_label(const std::string& path, std::size_t k);

// ---- std-only helpers (inline) ----

inline double signed_area(const std::vector<V2>& p) {
  double a = 0;
  for (std::size_t i = 0, n = p.size(); i < n; ++i) a += cross(p[i], p[(i + 1) % n]);
  return 0.5 * a;
}

inline V2 centroid(const std::vector<V2>& p) {
  double a = 0, cx = 0, cy = 0;
  for (std::size_t i = 0, n = p.size(); i < n; ++i) {
    const V2 u = p[i], w = p[(i + 1) % n];
    const double c = cross(u, w);
    a += c, cx += (u.x + w.x) * c, cy += (u.y + w.y) * c;
  }
  if (a == 0) return p.empty() ? V2{} : p[0];
  return {cx / (3 * a), cy / (3 * a)};
}

/// Even–odd point-in-polygon test.
inline bool inside(const std::vector<V2>& p, V2 q) {
  bool in = false;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    const V2 a = p[j], b = p[i];
    if ((a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x)) in = !in;
  }
  return in;
}

/// Distance from Q to the segment [A, B].
inline double segment_distance(V2 a, V2 b, V2 q) {
  const V2 e = b - a;
  const double ee = dot(e, e);
  double t = ee > 0 ? dot(q - a, e) / ee : 0.0;
  t = t < 0 ? 0.0 : (t > 1 ? 1.0 : t);
  return norm(q - (a + t * e));
}

/// Smallest distance between the outlines of two disjoint polygons (vertex–edge distances).
inline double outline_distance(const std::vector<V2>& a, const std::vector<V2>& b) {
  double d = 1e300;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) {
      d = std::fmin(d, segment_distance(b[j], b[(j + 1) % b.size()], a[i]));
      d = std::fmin(d, segment_distance(a[i], a[(i + 1) % a.size()], b[j]));
    }
  return d;
}

}  // namespace pm2d::stones
