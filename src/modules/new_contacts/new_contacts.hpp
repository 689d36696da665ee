// New unbonded contacts (docs/model.md §2.1, materials.new_contacts, off by default): particle
// pairs that were not Laguerre neighbours and come into contact after large displacements,
// and particles pushed against a platen they did not touch at the start (fragments would
// otherwise pass through it). The law is in kernels/new_contact.hpp.
//
// A scene without the option has no such module in World::modules and pays nothing for it
// (src/modules/module.hpp).
//
//   detection  Verlet list on a cell grid: candidates are the pairs within R_A + R_B + skin
//              that have no bonded contact, and the particles within R + skin of a platen they
//              have no platen contact with. Rebuilt when 2 × (largest particle displacement
//              since the last build) + (platen displacement) exceeds the skin, so no overlap
//              can be missed in between. Lists are sorted by (a, b): the same at any thread
//              count. Shear history is carried over by a merge of the sorted lists.
//   forces     one loop over candidates writing only the candidate's own slots (force,
//              moments), then a gather: each touched particle adds its candidates' shares in
//              candidate order (CSR). Race-free, no atomics, fixed order → bitwise
//              deterministic at any thread count, like the coloured batches.
//   walls      the platens' share is summed serially in candidate order after the platen
//              contacts' reaction (hook wall_reactions_single), so σ_v includes it.
//   stiffness  k_n = Ē A / d of the pair's contact type with A = t · 2R_AR_B/(R_A+R_B) and
//              d = R_A + R_B (against a platen: A = t R, d = R, platen material) [choice].
//              Masses are not recomputed when a contact forms (docs/model.md §1 would rescale them;
//              a contact that forms and breaks many times would then change the particle's
//              inertia back and forth): instead k_n is capped so that the particle's stiffness
//              bound with six such contacts stays below its critical value 4m/Δt² (and the
//              same for rotation) [choice]. With density scaling (s = 0.5) the cap is half the
//              particle's bonded bound, above the natural k_n of any ordinary pair.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/field_table.hpp"
#include "core/types.hpp"
#include "kernels/new_contact.hpp"
#include "modules/module.hpp"

namespace pm2d {

struct World;
struct Hasher;

/// Candidates of one kind. Pairs: a < b particles. Platen candidates: a particle, b the wall
/// index. Per candidate: a, b (8 B), delta0, Fn, Fs, dissipated (32 B) = 40 B.
struct NewContactStore {
  std::vector<Index> a, b;
  std::vector<Real> delta0;      ///< overlap at set-up (allowance), m
  std::vector<Real> Fn, Fs;      ///< N; Fn ≤ 0 (compression), Fs in the tangent frame
  std::vector<Real> dissipated;  ///< J, cumulative friction work while in the list

  std::size_t size() const { return a.size(); }
  template <class F>
  void for_each_field(F&& f) {
    f("a", a, kHot | kCheckpoint | kHash);
    f("b", b, kHot | kCheckpoint | kHash);
    f("delta0", delta0, kHot | kCheckpoint);
    f("Fn", Fn, kHot | kCheckpoint | kHash);
    f("Fs", Fs, kHot | kCheckpoint | kHash);
    f("dissipated", dissipated, kHot | kCheckpoint);
  }
};

/// Pairs (and particle–platen pairs) that overlapped at set-up: their overlap is an
/// allowance, kept for the whole run (usually empty or a handful: packing tolerance, or
/// Laguerre edges dropped as too short).
struct OverlapAllowance {
  std::vector<Index> a, b;  ///< pair (a < b), or particle and −1 − wall
  std::vector<Real> delta0;
  std::size_t size() const { return a.size(); }
  template <class F>
  void for_each_field(F&& f) {
    f("a", a, kCheckpoint);
    f("b", b, kCheckpoint);
    f("delta0", delta0, kCheckpoint);
  }
};

/// The module; its checkpoint section is in new_contacts_checkpoint.cpp.
class NewContacts final : public Module {
 public:
  std::unique_ptr<Module> clone() const override { return std::make_unique<NewContacts>(*this); }
  const char* name() const override { return "new-contacts"; }
  static const ModuleType& type();

  /// nullptr unless the case sets materials.new_contacts. Call after the bonded and platen
  /// contacts exist (they define what is excluded); records the set-up overlaps.
  static std::unique_ptr<NewContacts> build(World& w);

  /// After the masses are set (Solver::setup): stiffness caps, then the first list.
  void set_limits(const World& w);
  void after_masses(World& w) override { set_limits(w); }
  /// Inside the step's parallel region, before the forces: rebuild the list if the
  /// displacements since the last build may have used up the skin (every thread calls it).
  void update_omp(World& w);
  void before_forces_omp(World& w) override { update_omp(w); }
  /// Inside the parallel region, after the other contact loops: candidate loop + gather.
  void forces_omp(World& w, bool energy) override;
  /// Serial, after wall_reactions: adds the platen candidates' reaction to their walls.
  void wall_reactions(World& w) const;
  void wall_reactions_single(World& w) override { wall_reactions(w); }
  void add_energy(Monitor& m) const override;
  void vtk(const World& w, const std::string& dir, const std::string& tag,
           std::vector<VtkFile>& files) const override;
  void summary(const World& w, JsonObject& j) const override;

  /// Monitors.
  double strain_energy() const;
  double dissipated() const;
  std::size_t active_pairs() const;  ///< candidates in contact now
  std::size_t active_walls() const;
  std::uint64_t rebuilds() const { return rebuilds_; }
  void hash(Hasher& h) const override;
  std::string non_finite() const override;

  /// Checkpoint restore: after the stores and the reference state are read, rebuild what is
  /// derived (exclusions, gather lists, stiffnesses) from them and the World.
  void restore_derived(const World& w);

  // State (checkpointed).
  NewContactStore pairs, walls;
  OverlapAllowance allow;
  std::vector<Real> x_ref, y_ref;   ///< particle positions at the last build
  std::vector<V2> wall_X_ref;       ///< platen reference points at the last build
  std::vector<Real> wall_phi_ref;   ///< platen rotations at the last build
  Real skin = 0;                    ///< m
  Real closed_dissipated = 0;       ///< J, friction work of candidates dropped from the list
  std::uint64_t rebuilds_ = 0;

 private:
  void rebuild(const World& w);
  void derive_exclusions(const World& w);
  void derive_gather(std::size_t n_particles);
  void derive_springs(const World& w);
  Real allowance(Index a, Index b) const;

  // Derived (not checkpointed).
  std::vector<Index> excl_start_, excl_;      ///< bonded partners b > a of each particle a (CSR)
  std::vector<std::uint8_t> on_platen_;       ///< bit k: the particle has a contact with platen k
  std::vector<Real> cap_t_, cap_r_;           ///< per particle: stiffness headroom / 6
  std::vector<newc::Spring> pair_k_, wall_k_; ///< per candidate
  std::vector<Index> touched_, gather_start_, gather_;  ///< CSR over touched particles
  std::vector<V2> outF_, outXc_;              ///< per candidate slot (pairs, then walls)
  std::vector<Real> outMA_, outMB_, outDiss_;
  std::vector<double> scratch_;  ///< per block of particles: largest squared displacement
};

}  // namespace pm2d
