// The step. Start reading here: every phase of one step, in order, is in this file.
//
//   one step t → t+Δt                                                 who
//   ┌ before_step          plate walls follow their bar end nodes      modules (bars), serial
//   ├ wall kinematics      each wall's motion over the step            serial
//   │  ── one OpenMP parallel region (none at one thread) ─────────────────────────────────
//   ├ before_forces_omp    new-contact list rebuilt when the skin is   modules (new contacts)
//   │                      used up
//   ├ zero forces                                                      omp for
//   ├ pair-contact batches F(x(t), v(t−½)), one colour at a time       omp for per batch
//   ├ wall-contact batches platens and plates                          omp for per batch
//   ├ forces_omp           bars: links, node gather, element batches;  modules
//   │                      new contacts: candidates, gather
//   ├ adaptive control     every 25 steps: unbalanced ratio → rate     omp single
//   ├ walls                reactions (+ wall_reactions_single: the new omp single
//   │                      contacts' platen share); platen control:
//   │                      work, peak, wall integration (boundary/
//   │                      platens), next velocity (start-up ramp);
//   │                      after_walls_single: plate reactions → nodes
//   ├ integrate particles  damping, v(t+½), x(t+Δt)                    omp for
//   ├ integrate_omp        bar nodes (plates re-synced)                modules
//   │  ── end of the region ────────────────────────────────────────────────────────────────
//   └ step + 1; the quasi-static peak sampled every guard interval     serial
//
// Each phase's loop is `omp for … nowait` and ends with team_barrier() (core/spin_barrier.hpp)
// where the next phase reads what it wrote: a spinning barrier of two atomics, a quarter of the
// cost of OpenMP's barrier at 2 threads or less, and nothing in a team of one (docs/results/
// performance.md, "Barriers"). A module's phases follow the same rule.
//
// A module's hooks run in registry order (src/modules/registry.cpp); a scene without a
// module does not have it in World::modules and runs none of its phases. Masses come from
// density scaling (default, Δt = 1) or are real with the critical Δt (docs/model.md §1). All
// accumulation orders are fixed, so the state after N steps is bitwise identical at any
// thread count (tests/system/test_determinism.cpp, tests/system/test_pinned.cpp).
#include <algorithm>
#include <cmath>

#include <omp.h>

#include "core/spin_barrier.hpp"
#include "kernels/integrator.hpp"
#include "solver/solver.hpp"

namespace pm2d {

// Adaptive platen control (docs/model.md §3.3). Every kAdaptEvery steps the unbalanced-force
// ratio r is smoothed (exponential average over ≈ 4 updates, so one noisy reading does not
// steer) and the rate is scaled by (target / r̄)^½, limited to −10 % … +2 % per update:
// quick to slow down when the assembly falls out of equilibrium, slow to speed up, so the
// rate never bursts while damage is developing (a burst followed by a hold damages more than
// a steady path and lowers the peak). The first kAdaptStart steps are the platen's start-up
// transient and are not used. The ratio comes from thread-count-independent sums, so
// adaptive runs stay bitwise deterministic.
constexpr std::uint64_t kAdaptEvery = 25, kAdaptStart = 500;

void Solver::step() {
  w_.modules.each([&](Module& m) { m.before_step(w_); });
  wall_kinematics(w_, wk_);
  const bool adapt = w_.cs.loading.mode == LoadingMode::Adaptive && (w_.step + 1) % kAdaptEvery == 0;
  // One thread: the phases run on the calling thread, outside a parallel region (their
  // worksharing constructs then run whole; a region of one thread would still cost a futex
  // call at its end).
  const auto phases = [&] {
    for (const ModulePtr& m : w_.modules) m->before_forces_omp(w_);
    pair_forces_omp(w_, lt_, ctl.energy);  // sets the forces: no zeroing pass
    wall_forces_omp(w_, lt_, wk_, ctl.energy);
    for (const ModulePtr& m : w_.modules) m->forces_omp(w_, ctl.energy);
    if (adapt) {
      const double r = unbalanced_ratio_omp();
#pragma omp single
      adapt_rate_single(r);
    }
#pragma omp single nowait
    walls_single();
    team_barrier();
    integrate_omp();
    for (const ModulePtr& m : w_.modules) m->integrate_omp(w_, w_.cs.solver.damping, w_.dt);
  };
  if (parallel_ && omp_get_max_threads() > 1) {
#pragma omp parallel
    phases();
  } else {
    phases();
  }
  ++w_.step;
  sample_quasi_static_peak();
}

// The serial reference path (tests): the same phases with the reference force loop.
void Solver::step_reference() {
  w_.modules.each([&](Module& m) { m.before_step(w_); });
  wall_kinematics(w_, wk_);
  w_.modules.each([&](Module& m) { m.before_forces_omp(w_); });
  reference_forces(w_, lt_, wk_, ctl.energy);
  w_.modules.each([&](Module& m) { m.forces_omp(w_, ctl.energy); });
  // reference_forces already summed the reactions; walls_single sums them again (same order).
  walls_single();
  integrate_omp();
  w_.modules.each([&](Module& m) { m.integrate_omp(w_, w_.cs.solver.damping, w_.dt); });
  ++w_.step;
  sample_quasi_static_peak();
}

namespace {

// One loop per gravity setting (no branch in the loop), as SIMD lanes: each particle's
// operations are elementwise and the same IEEE operations in either form (no contraction:
// the build has -ffp-contract=off), so the lanes give the scalar loop's bits. Compiled for
// AVX-512F, AVX2 and baseline x86-64; the CPU's widest runs (GCC's function multiversioning).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PM2D_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PM2D_SIMD_CLONES
#endif
template <bool Grav>
PM2D_SIMD_CLONES void integrate_lanes(ParticleStore& P, Real a, Real dt) {
  const Index n = static_cast<Index>(P.size());
  Real *x = P.x.data(), *y = P.y.data(), *th = P.th.data(), *vx = P.vx.data(), *vy = P.vy.data(), *w = P.w.data();
  const Real *fx = P.fx.data(), *fy = P.fy.data(), *mz = P.mz.data(), *inv_m = P.inv_m.data(), *inv_I = P.inv_I.data();
  const Real* m = P.m.data();
  Real* e_damp = P.e_damp.data();
#pragma omp for simd schedule(static) nowait
  for (Index i = 0; i < n; ++i) {
    const Real Fy = Grav ? fy[i] - 9.81 * m[i] : fy[i];
    Real pw = integ::damped_dof(x[i], vx[i], fx[i], inv_m[i], a, dt);
    pw += integ::damped_dof(y[i], vy[i], Fy, inv_m[i], a, dt);
    pw += integ::damped_dof(th[i], w[i], mz[i], inv_I[i], a, dt);
    e_damp[i] -= pw * dt;
  }
  team_barrier();
}

}  // namespace

void integrate_particles_omp(ParticleStore& P, Real damping, Real dt, bool gravity) {
  if (gravity) integrate_lanes<true>(P, damping, dt);
  else integrate_lanes<false>(P, damping, dt);
}

void Solver::integrate_omp() { integrate_particles_omp(w_.P, w_.cs.solver.damping, w_.dt, w_.cs.solver.gravity); }

// Walls: reaction, external work (trapezoid over the step's displacement, consistent with
// the incremental contact law), loading, integration. Serial and tiny.
void Solver::walls_single() {
  wall_reactions(w_);
  w_.modules.each([&](Module& m) { m.wall_reactions_single(w_); });
  control_single();
  w_.modules.each([&](Module& m) { m.after_walls_single(w_); });
}

// The platen control: work of the imposed motion, peak, wall integration, next velocity.
void Solver::control_single() {
  if (!has_platens(w_.walls)) return;
  Wall& top = platen(w_.walls, Platen::Top);
  const V2 F = top.F;
  // Work of the imposed translation on the assembly: the force on the assembly is −F.
  ctl.work_ext += -0.5 * dot(ctl.prev_top_force + F, top.v) * w_.dt;
  ctl.prev_top_force = F;
  const double s = stress();
  if (s > ctl.peak_stress) { ctl.peak_stress = s; ctl.disp_at_peak = disp(); }
  integrate_walls(w_.walls, w_.cs.solver.damping, w_.dt);
  impose_top_velocity(w_.step + 1);  // for the next step
}

void Solver::impose_top_velocity(std::uint64_t step) {
  if (!has_platens(w_.walls)) return;
  Wall& top = platen(w_.walls, Platen::Top);
  if (top.moves) top.v = {0.0, -ctl.rate * start_ramp(step, w_.cs.loading.ramp_steps)};  // compression
}


void Solver::adapt_rate_single(double ratio) {
  const LoadingSection& L = w_.cs.loading;
  ctl.ratio_avg = ctl.ratio_avg > 0 ? 0.75 * ctl.ratio_avg + 0.25 * ratio : ratio;
  ctl.last_ratio = ratio;
  if (w_.step < kAdaptStart || ctl.ratio_avg <= 0) return;
  const double f = std::clamp(std::sqrt(L.adaptive_target / ctl.ratio_avg), 0.90, 1.02);
  ctl.rate = std::clamp(ctl.rate * f, L.rate_min, L.rate_max);
  impose_top_velocity(w_.step);
}

}  // namespace pm2d
