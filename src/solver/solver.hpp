// The step. Start reading here.
//
//   one step (t → t+Δt), inside one OpenMP parallel region:
//   ┌ zero particle forces                                   omp for
//   ├ pair-contact batches  F(x(t), v(t−½))                  omp for per batch (coloured)
//   ├ wall-contact batches (platens, plates)                 omp for per batch
//   ├ wall reactions, loading control, wall integration      omp single (small, fixed order)
//   └ particle integration: damping, v(t+½), x(t+Δt)          omp for
//
// Masses come from density scaling (default, Δt = 1) or are real with the critical Δt
// (docs/model.md §1). All accumulation orders are fixed, so the state after N steps is bitwise
// identical at any thread count (tests/system/test_determinism.cpp).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "forces/forces.hpp"
#include "scene/world.hpp"

namespace pm2d {

/// One row of curve.csv plus the energy tally (docs/cases.md §4, docs/model.md §3.3).
struct Monitor {
  std::uint64_t step = 0;
  double disp_mm = 0, stress_MPa = 0, platen_rot = 0;
  std::uint64_t cracks_tensile = 0, cracks_shear = 0, cracked_in_compression = 0;
  double kinetic = 0, unbalanced_ratio = 0, strain = 0, kinetic_strain_ratio = 0;
  double work_ext = 0, damping = 0, dissipated = 0, energy_error = 0;
  double bottom_stress_MPa = 0;  ///< reaction of the bottom platen (equilibrium check)
  double rate = 0;               ///< current platen rate, m/step
};

enum class StopReason { None, MaxSteps, MaxDisp, PostPeak };

class Solver {
 public:
  explicit Solver(World& w);

  /// Masses (density scaling or real), wall inertia, Δt. Throws InputError for a user Δt
  /// above the critical value. Call again whenever contacts are added.
  void setup();

  /// Advance one step.
  void step();
  /// The serial reference path for one step (tests): same phases, reference force loop.
  void step_reference();

  Monitor measure() const;
  StopReason check_stop() const;

  /// Stability guard (docs/model.md §5); throws InstabilityError naming the step, the entity and
  /// the likely cause: non-finite state, or kinetic energy above all the energy put in
  /// (platen work + initial energy), which no stable explicit step can produce; a non-finite
  /// damping or dissipation tally; a particle centre beyond a platen's surface (the platen
  /// has passed through it). FULL (the last step of a run) also takes the whole energy tally
  /// (measure()) and checks it with check_energy.
  void guard(bool full = false) const;
  /// Throws InstabilityError when an energy of M (a measure() of this step) is not finite.
  void check_energy(const Monitor& m) const;

  /// Unbalanced-force ratio (mean |resultant| / mean |contact force|, docs/model.md §3.3) of the
  /// last step, by thread-count-independent sums. Called by every thread of a parallel
  /// region or serially.
  double unbalanced_ratio_omp();

  double critical_dt() const { return dt_crit_; }
  /// Real masses: the entity that sets the critical timestep (for messages).
  const std::string& critical_entity() const { return dt_who_; }
  const LawTable& laws() const { return lt_; }
  World& world() { return w_; }
  const World& world() const { return w_; }

  // Loading-control state (checkpointed).
  double rate = 0;          ///< current platen speed, m/step
  double peak_stress = 0;   ///< Pa
  double disp_at_peak = 0;  ///< m
  double work_ext = 0;      ///< J, work of the imposed platen motion
  V2 prev_top_force;        ///< for the trapezoidal work increment
  bool energy = true;       ///< tally dissipation per contact (template flag of the kernels)
  double energy_in0 = 0;    ///< kinetic + strain energy at set-up (for the guard)
  double last_ratio = 0;    ///< unbalanced ratio at the last adaptive update
  double ratio_avg = 0;     ///< its exponential average (adaptive control state)
  /// The post-peak stop's reference (loading.stop_kinetic_ratio > 0): the largest σ_v seen
  /// in a quasi-static state, sampled every solver.guard_every_steps. A peak reached in a
  /// dynamic state (kinetic/strain above the limit) does not count.
  double qs_peak_stress = 0;   ///< Pa
  double qs_disp_at_peak = 0;  ///< m

  /// Run the step's parallel region even for a small scene (tests of the parallel path).
  void set_parallel(bool on) { parallel_ = on; }

  double stress() const;    ///< σ_v, Pa, compression positive (docs/model.md §3.2)
  double disp() const;      ///< δ_v, m, shortening positive

 private:
  void integrate_omp();
  void walls_single();
  void adapt_rate_single(double ratio);
  void sample_quasi_static_peak();
  std::vector<double> sum_scratch_;
  World& w_;
  FrameModule* frame_ = nullptr;  ///< w_.frame, or null: the step's only branch on it
  NewContacts* newc_ = nullptr;   ///< w_.newc, or null (materials.new_contacts off)
  LawTable lt_;
  /// Small scenes run on one thread: a barrier per batch costs more than the work. The
  /// result is the same bitwise either way (fixed accumulation order).
  bool parallel_ = true;
  std::vector<WallKin> wk_;
  double dt_crit_ = 0;
  std::string dt_who_;
};

}  // namespace pm2d
