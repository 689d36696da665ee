// Voronoi–Laguerre (power) diagram contacts of a disc assembly (docs/model.md §2.1).
// The weighted Delaunay triangulation is CGAL's Regular_triangulation_2 with weights R²;
// each power cell is clipped by the rectangular specimen domain.
#pragma once
#include <span>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

struct LaguerreEdge {
  Index a, b;     ///< particle indices, a < b
  double length;  ///< L_c: length of the shared power-cell edge inside the domain
};

/// Part of a clipped cell's boundary lying on a side of the domain rectangle.
enum class Side : std::uint8_t { Bottom = 0, Right = 1, Top = 2, Left = 3 };
struct BoundaryEdge {
  Index p;         ///< particle
  Side side;
  double s0, s1;   ///< extent along the side (x for bottom/top, y for left/right), s0 < s1
  double length() const { return s1 - s0; }
};

struct LaguerreResult {
  std::vector<LaguerreEdge> edges;          ///< sorted by (a, b)
  std::vector<BoundaryEdge> boundary;       ///< sorted by (p, side)
  std::vector<double> cell_area;            ///< per particle, of the clipped cell
  double mean_edge = 0;
  std::size_t dropped_short = 0;            ///< edges dropped (< drop_rel × mean edge)
  std::size_t dropped_short_boundary = 0;   ///< boundary pieces dropped (same threshold)
  /// Points with no power cell (hidden in the regular triangulation, duplicates, or an
  /// empty clipped cell), ascending: no edges, cell_area 0. Empty for non-overlapping discs.
  std::vector<Index> hidden;
};

/// Deterministic for given inputs. Edges shorter than drop_rel × mean edge are dropped.
LaguerreResult laguerre_contacts(std::span<const double> x, std::span<const double> y,
                                 std::span<const double> r, double x0, double y0, double x1,
                                 double y1, double drop_rel = 1e-3);

}  // namespace pm2d
