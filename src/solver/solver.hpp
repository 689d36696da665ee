// The solver: set-up (bounds, masses, Δt), the step (src/solver/step.cpp: start reading
// there), the loading control, the monitors and the stability guard.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "forces/forces.hpp"
#include "solver/control_state.hpp"
#include "solver/monitor.hpp"
#include "scene/world.hpp"

namespace pm2d {

/// Why a run ends. PlatenOverrun: past the peak, a platen has passed through a particle (the
/// guard's test, docs/model.md §5); the model does not hold beyond that state, and the run
/// ends there with what it has (before the peak the same finding fails the run).
enum class StopReason { None, MaxSteps, MaxDisp, PostPeak, PlatenOverrun };

/// The particles' damped leap-frog (docs/model.md §1): v(t+½), x(t+Δt) and the damping's
/// work from the step's force sums, in SIMD lanes of the CPU's widest instruction set,
/// bitwise the scalar loop (tests/system/test_wide.cpp). An `omp for`: call it from every
/// thread of a parallel region, or outside one.
void integrate_particles_omp(ParticleStore& P, Real damping, Real dt, bool gravity);

class Solver {
 public:
  /// A new run: computes the stiffness bounds, masses and Δt into W (setup()) and takes the
  /// energy at set-up.
  explicit Solver(World& w);
  /// A resumed run: W and CTL are a checkpoint's, complete; nothing of W is recomputed (the
  /// masses and wall inertias are the stored ones), only what is derived for messages.
  Solver(World& w, const ControlState& ctl);

  /// Masses (density scaling or real), wall inertia, Δt. Throws InputError for a user Δt
  /// above the critical value. Call again whenever contacts are added.
  void setup();

  /// Advance one step.
  void step();
  /// The serial reference path for one step (tests): same phases, reference force loop.
  void step_reference();

  Monitor measure() const;
  /// The stop condition of the state after the last step (reads only: a resumed run stops
  /// where the uninterrupted one would). PlatenOverrun is tested on guard steps.
  StopReason check_stop() const;
  /// True once the stress has fallen below kPastPeakFraction of a peak that lies behind the
  /// platen (the peak the post-peak stop measures from: quasi-static with
  /// loading.stop_kinetic_ratio > 0): the softening branch.
  bool past_peak() const;
  static constexpr double kPastPeakFraction = 0.95;
  /// The peak the post-peak criteria measure from (Pa).
  double peak_for_stop() const;
  /// The guard's platen test: a message naming a particle that lies wholly beyond a platen's
  /// surface within its span, or empty.
  std::string platen_overrun() const;

  /// Stability guard (docs/model.md §5); throws InstabilityError naming the step, the entity and
  /// the likely cause: non-finite state, or kinetic energy above all the energy put in
  /// (platen work + initial energy), which no stable explicit step can produce; a non-finite
  /// damping or dissipation tally; before the peak, a particle centre beyond a platen's
  /// surface (the platen has passed through it; past the peak check_stop ends the run
  /// instead). FULL (the last step of a run) also takes the whole energy tally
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

  /// Loading-control and monitor state (checkpointed from its field table).
  ControlState ctl;

  /// Run the step's parallel region even for a small scene (tests of the parallel path).
  void set_parallel(bool on) { parallel_ = on; }

  double stress() const;    ///< σ_v, Pa, compression positive (docs/model.md §3.2)
  double disp() const;      ///< δ_v, m, shortening positive

 private:
  /// That peak lies behind the platen (beyond 2 % of the displacement limit, short of δ_v).
  bool peak_behind() const;
  /// The reference is the quasi-static peak (sampled when the post-peak stop and its kinetic
  /// condition are on), else the largest σ_v.
  bool qs_reference() const;
  void integrate_omp();
  void walls_single();
  void control_single();
  void derive_critical_dt();
  double modules_external_work() const;
  void adapt_rate_single(double ratio);
  /// The top platen moves at the controller's rate (times the start-up ramp) in step `step`;
  /// a held platen stays put.
  void impose_top_velocity(std::uint64_t step);
  void sample_quasi_static_peak();
  std::vector<double> sum_scratch_;
  World& w_;
  LawTable lt_;
  /// Small scenes run on one thread: a barrier per batch costs more than the work. The
  /// result is the same bitwise either way (fixed accumulation order).
  bool parallel_ = true;
  std::vector<WallKin> wk_;
  double dt_crit_ = 0;
  std::string dt_who_;
};

}  // namespace pm2d
