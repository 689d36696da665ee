// The bars module (docs/model.md §4): steel connectors as plane-frame elements
// (src/frame/frame_store.*), bar–particle links (src/interface/), and rigid end plates (walls
// of World::walls with plate contacts in World::WC). A scene without bars has no such
// module in World::modules and pays nothing for it (src/modules/module.hpp).
//
// Its hooks in the step (src/solver/step.cpp), inside the step's OpenMP parallel region:
//   serial   sync_plates        plate walls take their end node's position/velocity/rotation
//            … pair and wall-contact batches (particles) …
//   all      forces_omp         link loop (one link per particle → parallel over links
//                               writing particles, node shares stored per link); node
//                               gather (parallel over nodes, links in CSR order; it ASSIGNS
//                               the node sums, so no separate zeroing pass); element
//                               batches even then odd (no shared node within a batch)
//   single   plate_reactions    after wall_reactions: each plate's reaction → its end node
//            … particle integration …
//   all      integrate_omp      nodes (damped leap-frog; plates move with their node:
//                               the plates are re-synced at its end, so walls are current
//                               for outputs between steps)
// Every accumulation order is fixed, so the reinforced step is as deterministic as the rest.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/field_table.hpp"
#include "core/types.hpp"
#include "frame/frame_store.hpp"
#include "interface/links.hpp"
#include "modules/module.hpp"
#include "scene/case.hpp"

namespace pm2d {

struct World;
struct Hasher;

/// Per-node columns the module keeps beside FrameNodes (same order, same size): masses
/// (for energies and messages), initial positions (VTK displacement), and the node's
/// cumulative damping work and work of its prescribed DOFs (energy balance), each written
/// by the node's own iteration of the integration loop and summed in fixed order at
/// output (as ParticleStore::e_damp). 6 × 8 = 48 B/node, cold.
struct FrameNodeTally {
  std::vector<Real> m, I;        ///< kg, kg·m² (density-scaled or real)
  std::vector<Real> x0, y0;      ///< m, initial position
  std::vector<Real> e_damp;      ///< J, cumulative local-damping dissipation
  std::vector<Real> e_ext;       ///< J, cumulative work done on the model by prescribed DOFs

  template <class F>
  void for_each_field(F&& f) {
    f("mass", m, kCheckpoint);
    f("inertia", I, kCheckpoint);
    f("x0", x0, kCheckpoint);
    f("y0", y0, kCheckpoint);
    f("e_damp", e_damp, kCheckpoint);
    f("e_ext", e_ext, kCheckpoint);
  }
};

/// Per-element tally: cumulative plastic work N Δe_p + M_i Δθ_p,i + M_j Δθ_p,j (J), 8 B.
struct FrameElementTally {
  std::vector<Real> plastic_work;

  template <class F>
  void for_each_field(F&& f) {
    f("plastic_work", plastic_work, kCheckpoint);
  }
};

/// End plates (docs/model.md §4.4). The plate's rigid body is a Wall of World::walls (index
/// `wall`), slaved to its bar end node; its contacts are World::WC entries of type Plate
/// whose `wall` is this plate's wall. Per plate: wall, node, bar (12 B), side (1 B),
/// mass, inertia, k_t, k_r (32 B).
struct PlateStore {
  std::vector<Index> wall;          ///< index into World::walls
  std::vector<Index> node;          ///< the bar end node it is tied to
  std::vector<Index> bar;           ///< bar (= level) index
  std::vector<std::uint8_t> side;   ///< 0: left face x = 0, 1: right face x = W
  std::vector<Real> mass, inertia;  ///< steel plate (real-mass mode), about the node
  std::vector<Real> k_t, k_r;       ///< its contacts' bounds, added to the node's

  Index size() const { return static_cast<Index>(wall.size()); }

  template <class F>
  void for_each_field(F&& f) {
    f("wall", wall, kCheckpoint);
    f("node", node, kCheckpoint);
    f("bar", bar, kCheckpoint);
    f("side", side, kCheckpoint);
    f("mass", mass, kCheckpoint);
    f("inertia", inertia, kCheckpoint);
    f("k_t", k_t, kCheckpoint);
    f("k_r", k_r, kCheckpoint);
  }
};

/// One row of bars.csv: one level. The first three are the original contract (the
/// mid-span element's axial stress, tension > 0); the rest summarise the whole bar
/// (FrameModule::bar_profile) and the level's share of the load.
struct BarRow {
  int level;
  double height_m;
  double axial_stress_MPa;
  double max_axial_stress_MPa = 0;  ///< largest |N|/A over the bar's elements
  double max_fibre_stress_MPa = 0;  ///< largest extreme-fibre stress over the elements
  /// Mid-span N of this level / the current vertical load on the top platen, σ_v W t (the
  /// top platen's reaction, compression > 0); 0 while that load is exactly 0. Its sum over
  /// the levels of one step, Σ N / (σ_v W t), is how much of the applied load the ties
  /// carry as tension (hence the name).
  double sum_N_over_load = 0;
};

/// One row of bar_profile.csv: one element of one level, sampled at its mid-point.
/// Element forces: N is constant along the element; the bending moment is linear between
/// the end values and is reported at mid-element, M = (M_j − M_i)/2 with the local end
/// moments M_i, M_j counter-clockwise on the element (the VTK "moment"; > 0 when the
/// fibres on the −y side of a bar along +x are in tension). The extreme fibre uses the
/// elastic modulus of the lumped section, W_el = I/(d/2) = n π d³/32:
///     σ_fibre = |N|/A + |M|/W_el   (≥ 0, the larger fibre stress in magnitude);
/// at mid-element, so a peak at a node reads at most |V| L_e/2 / W_el low.
struct BarProfileRow {
  int level;        ///< 1-based, as bars.csv
  int element;      ///< 1-based within the bar, from the x = 0 end
  double x_mid_m;   ///< current x of the element's mid-point
  double N_kN, M_kNm;
  double axial_stress_MPa;          ///< N/A, tension > 0
  double extreme_fibre_stress_MPa;  ///< |N|/A + |M|/W_el
};

/// Its stores are public members declared below the interface, each with a
/// `for_each_field` table so that checkpoint and hash reach every column; the checkpoint
/// sections are in bars_checkpoint.cpp.
class FrameModule final : public Module {
 public:
  std::unique_ptr<Module> clone() const override { return std::make_unique<FrameModule>(*this); }
  const char* name() const override { return "bars"; }
  std::vector<std::string> parts() const override;
  static const ModuleType& type();

  /// A module of bare bars: STORE's nodes and elements, no links, no plates (the frame
  /// tests' closed forms step it through the production hooks: add_stiffness_bounds,
  /// set_masses, forces_omp, integrate_omp, on a World without particles).
  static FrameModule standalone(FrameStore store);

  /// nullptr when the case has no bars. Builds bars, links (particle selection, docs/model.md
  /// §4.3), plates and their contacts (appended to w.WC / w.walls; the caller recolours).
  static std::unique_ptr<FrameModule> build(const Case& cs, World& w);

  /// Set-up, after the particles' own bounds (pair + wall contacts) are summed: adds the
  /// link bounds to w.P.k_t / k_th (§4.5 particle side) and computes the node bounds
  /// (elements + links node side + plate contacts).
  void add_stiffness_bounds(World& w) override;
  /// Node (and plate) masses: density scaling m = k (Δt/2s)², or real steel masses.
  void set_masses(const World& w, double dt, double safety, MassMode mode) override;
  /// Real-mass mode: the smallest 2√(m/k) over nodes (+ entity description for messages).
  double critical_dt(std::string* who) const override;

  /// Validates the [bars] keys that depend on each other or on the specimen (list lengths,
  /// levels inside the height); throws InputError naming the key. Called by build().
  static void validate(const Case& cs);
  /// Out-of-plane width (m) on which the end plates of bar LEVEL (0-based) bear:
  /// min(t, per_level × bars.plate_width). A plate contact's area is its length along the
  /// face × this width, which sets its stiffness Ē A_c/h, forces, energy and bounds.
  static Real plate_bearing_width(const Case& cs, std::size_t level);

  void sync_plates(World& w);
  void forces_omp(World& w);
  void plate_reactions(World& w);
  void integrate_omp(World& w, double damping, double dt) override;
  // The step's hooks (module.hpp).
  void before_step(World& w) override { sync_plates(w); }
  void forces_omp(World& w, bool) override { forces_omp(w); }
  void after_walls_single(World& w) override { plate_reactions(w); }
  void add_energy(Monitor& m) const override;

  /// Monitors and output.
  std::vector<BarRow> bar_rows(const World& w) const;
  /// Every element of every level, level by level (output rows only: not in the step).
  std::vector<BarProfileRow> bar_profile() const;
  std::size_t links() const;
  double kinetic_energy() const override;
  double strain_energy() const;      ///< elements + links, J
  double damping_work() const;       ///< cumulative, J
  double dissipated() const;         ///< plastic work of elements + bond slip, J
  double external_work() const override;  ///< cumulative work of prescribed node DOFs, J
  /// Writes DIR/bars_TAG.vtu (and DIR/plates_TAG.vtu with plates; the plates' forces come
  /// from W's walls) and appends them to FILES (series "bars", "plates").
  void vtk(const World& w, const std::string& dir, const std::string& tag,
           std::vector<VtkFile>& files) const override;
  void summary(const World& w, JsonObject& j) const override;
  /// bars.csv and bar_profile.csv (bars_output.cpp).
  std::unique_ptr<ModuleRowOutput> row_output(const std::string& dir) const override;
  /// Hash of node state, element and link history (added to the state hash).
  void hash(Hasher& h) const override;
  /// Non-finite check; returns a description of the first bad entity or "".
  std::string non_finite() const override;

  /// Checkpoint restore (src/io/checkpoint_sections.cpp): once the public stores below have
  /// been read into a fresh module, rebuilds what is derived from them and not stored —
  /// the even/odd element batches, the link node index (CSR) — and sets the mass mode
  /// (from the case; the masses themselves are stored).
  void restore_derived(MassMode mode);

  // ---- stores (public, like World's) ----
  FrameStore frame;            ///< nodes, elements, sections, bars (bar b = level b)
  FrameNodeTally node_tally;   ///< masses, initial positions, energy columns per node
  FrameElementTally element_tally;
  LinkStore link;              ///< bar–particle links (empty with bond = "none")
  PlateStore plates;           ///< end plates (empty with plates = false)
  std::vector<double> level_heights;  ///< m, per bar

 private:
  void element_step(Index e);
  FrameBatches batches_;       ///< even / odd elements (no shared node within a batch)
  MassMode mass_mode_ = MassMode::DensityScaling;
};

}  // namespace pm2d
