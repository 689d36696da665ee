// Geometric statistics of a stone layout, printed in summary.json ("layout") by generate and
// run: what makes a wall rubble rather than block masonry, measured on the stone outlines.
// They let a user compare a generated layout with a traced one or with a survey of a real
// wall, and they are what the rubble defaults were chosen from (docs: the wall generator),
// never strength results.
//
// Definitions (stones with at least 3 vertices; areas and lengths in m):
//  - size D = √(4A/π), the equal-area diameter; mean, coefficient of variation, and the
//    number of "small" stones (D < 0.6 × the median size: wedges and infill);
//  - aspect = √(λ_max/λ_min) of the stone's second-moment (inertia) tensor about its
//    centroid (1 for a disc or a square; 2 for an ellipse or rectangle twice as long as
//    thick); orientation = angle of its long axis from the horizontal, in (−90°, 90°];
//    the spread is the axial standard deviation √(−ln R̄₂)/2 of the doubled angles
//    (0 when all stones are parallel; a uniform spread gives ∞, reported as 90°);
//  - joint orientation: every outline edge weighted by its length, its inclination from
//    the horizontal in [0°, 90°]: the length fractions within 15° of horizontal (bed-like)
//    and of vertical (head-like), and the length-weighted mean inclination (block masonry:
//    fractions near 0.5/0.5, mean near 45° but bimodal; isotropic rubble: ≈ 1/6 each and 45°);
//  - interface per stone area: Σ perimeter / Σ area (1/m), and the mean roundness
//    P / (π D) (1 for a disc; irregular stones more);
//  - minimum trace (the "line of minimum trace" of masonry quality surveys: the shortest
//    path from one side of the wall to the other through mortar only, over the straight
//    distance; computed on a raster of W/200 cells with 8-neighbour steps, so a straight
//    joint reads ≈ 1.00–1.01): horizontal, face to face within the middle 3/4 of the height
//    (away from the bedding mortar at the platens): 1 for a continuous straight bed joint,
//    larger as the joints are staggered and inclined; vertical, platen to platen within
//    the middle 3/4 of the width (away from the mortar cover of the faces): about 1 for a
//    straight leaf joint without ties, infinite (reported as 0: no path) when full-width
//    bands cut it, larger as through-stones and interlocking stones deflect it.
#pragma once
#include <cstddef>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

struct LayoutStats {
  std::size_t stones = 0, through = 0, small = 0;
  double size_mean = 0, size_cv = 0;        ///< m; σ/mean
  double aspect_mean = 0;
  double orientation_spread_deg = 0;
  double joint_horizontal_fraction = 0, joint_vertical_fraction = 0, joint_mean_inclination_deg = 0;
  double interface_per_area = 0;            ///< 1/m
  double roundness_mean = 0;
  double trace_horizontal = 0, trace_vertical = 0;  ///< ≥ 1; 0: no path
};

/// STONES: counter-clockwise outlines; THROUGH: per stone, whether it is a through-stone;
/// the domain is [0, W] × [0, H].
LayoutStats layout_statistics(const std::vector<std::vector<V2>>& stones, const std::vector<bool>& through,
                              double W, double H);

}  // namespace pm2d
