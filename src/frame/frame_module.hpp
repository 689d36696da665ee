// The reinforced model's module (MODEL.md §4): steel connectors as plane-frame elements
// (src/frame/frame_store.*), bar–particle links (src/interface/), and rigid end plates (walls
// of World::walls with plate contacts in World::WC). A scene without bars has no
// FrameModule at all: the step tests one pointer and pays nothing else (STYLE.md lesson 6).
//
// How the step calls it (src/solver/solver.cpp), inside the step's OpenMP parallel region:
//   single   sync_plates        plate walls take their end node's position/velocity/rotation
//            … pair and wall-contact batches (particles) …
//   all      forces_omp         zero node forces; element batches (even / odd: no shared
//                               node); link batch (one link per particle → parallel over
//                               links writing particles, node shares stored per link);
//                               node gather (parallel over nodes, links in fixed order)
//   single   plate_reactions    after wall_reactions: each plate's reaction → its end node
//            … particle integration …
//   all      integrate_omp      nodes (damped leap-frog; plates move with their node)
// Every accumulation order is fixed, so the reinforced step is as deterministic as the rest.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "scene/case.hpp"

namespace pm2d {

struct World;

/// One row of bars.csv (CASES.md §4): the mid-span element's axial stress of one level.
struct BarRow {
  int level;
  double height_m;
  double axial_stress_MPa;
};

/// Concrete class (no calls): its stores are public members declared below the
/// interface, each with a `for_each_field` table so that checkpoint and hash reach every
/// column.
class FrameModule {
 public:

  /// nullptr when the case has no bars. Builds bars, links (particle selection, MODEL.md
  /// §4.3), plates and their contacts (appended to w.WC / w.walls; the caller recolours).
  static std::unique_ptr<FrameModule> build(const Case& cs, World& w);

  /// Set-up, after the particles' own bounds (pair + wall contacts) are summed: adds the
  /// link bounds to w.P.k_t / k_th (§4.5 particle side) and computes the node bounds
  /// (elements + links node side + plate contacts).
  void add_stiffness_bounds(World& w);
  /// Node (and plate) masses: density scaling m = k (Δt/2s)², or real steel masses.
  void set_masses(const World& w, double dt, double safety, MassMode mode);
  /// Real-mass mode: the smallest 2√(m/k) over nodes (+ entity description for messages).
  double critical_dt(std::string* who) const;

  void sync_plates(World& w);
  void forces_omp(World& w);
  void plate_reactions(World& w);
  void integrate_omp(World& w, double damping, double dt);

  /// Monitors and output.
  std::vector<BarRow> bar_rows(const World& w) const;
  std::size_t links() const;
  double kinetic_energy() const;
  double strain_energy() const;      ///< elements + links, J
  double damping_work() const;       ///< cumulative, J
  double dissipated() const;         ///< plastic work of elements + bond slip, J
  void vtk(const std::string& dir, const std::string& tag, std::vector<std::string>& files) const;
  /// Hash of node state, element and link history (added to the state hash).
  void hash(struct Hasher& h) const;
  /// Non-finite check; returns a description of the first bad entity or "".
  std::string non_finite() const;
  std::vector<std::string> modules() const;  ///< e.g. {"frame", "links", "plates"}

  // ---- stores (public, like World's): declared by the frame module's implementation ----
};

}  // namespace pm2d
