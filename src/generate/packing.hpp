// Dense random disc packing inside a polygonal region (docs/model.md §3.1 step 2).
#pragma once
#include <cstdint>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

/// A region: an outer simple polygon (counter-clockwise) minus holes (each a simple polygon).
/// Particles are packed so that each disc lies inside the outer polygon and outside every
/// hole (within the packing tolerance).
struct Region {
  std::vector<V2> outer;
  std::vector<std::vector<V2>> holes;
  double area() const;  ///< |outer| − Σ|holes|
  static Region rectangle(double x0, double y0, double x1, double y1);
};

struct PackingParams {
  double r_min = 0, r_max = 0;  ///< radii uniform in [r_min, r_max]
  std::uint64_t seed = 1;
  double overlap_tolerance = 0.02;  ///< max overlap allowed, relative to the smaller radius
  /// Σ πR² / area aimed at; reached unless the random packing jams first (then discs are
  /// removed and the fraction achieved is lower; see PackingStats).
  double target_fraction = 0.85;
};

struct Discs {
  std::vector<double> x, y, r;
  std::size_t size() const { return r.size(); }
};

struct PackingStats {
  double packing_fraction = 0;  ///< Σ πR² (clipped to the region) / region area
  double max_overlap_rel = 0;   ///< max over pairs of overlap / min(R_a, R_b)
  double max_wall_overlap_rel = 0;  ///< max over discs of wall overlap / R
  double seconds = 0;
  long iterations = 0;            ///< relaxation iterations
  std::size_t removed_jammed = 0;   ///< discs removed because the packing jammed
  std::size_t removed_invalid = 0;  ///< discs removed by the final exact check
};

/// Deterministic from params.seed (same seed → bitwise identical discs, any thread count).
/// Target: packing fraction ≥ 0.83, no overlap beyond params.overlap_tolerance.
Discs pack_region(const Region& region, const PackingParams& params, PackingStats* stats = nullptr);

}  // namespace pm2d
