#include "solver/solver.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "core/det_sum.hpp"
#include "kernels/integrator.hpp"

namespace pm2d {

Solver::Solver(World& w) : w_(w), lt_(make_law_table(w.cs)) {
  ctl.rate = w.cs.loading.rate;
  parallel_ = w.C.size() >= 4096;
  setup();
  const Monitor m0 = measure();
  ctl.energy_in0 = m0.kinetic + m0.strain;
}

Solver::Solver(World& w, const ControlState& restored) : ctl(restored), w_(w), lt_(make_law_table(w.cs)) {
  parallel_ = w.C.size() >= 4096;
  derive_critical_dt();
}

// Gerschgorin stiffness bounds (docs/model.md §2.6) → masses (§1).
void Solver::setup() {
  ParticleStore& P = w_.P;
  const std::size_t n = P.size();
  std::fill(P.k_t.begin(), P.k_t.end(), 0.0);
  std::fill(P.k_th.begin(), P.k_th.end(), 0.0);
  const ContactStore& C = w_.C;
  for (std::size_t i = 0; i < C.size(); ++i) {
    const law::Stiffness k = law::stiffness(lt_.params[static_cast<int>(C.type[i])], C.A[i], C.d0[i]);
    const Real dA = C.fa[i] * C.d0[i], dB = C.d0[i] - dA;
    const law::StiffnessBounds b = law::contact_stiffness_bounds(k.kn, k.ks, dA, dB);
    P.k_t[C.a[i]] += b.kt;
    P.k_t[C.b[i]] += b.kt;
    P.k_th[C.a[i]] += b.ktheta_A;
    P.k_th[C.b[i]] += b.ktheta_B;
  }
  for (Wall& W : w_.walls) W.k_th = 0;
  const WallContactStore& WC = w_.WC;
  for (std::size_t i = 0; i < WC.size(); ++i) {
    const law::Stiffness k = law::stiffness(lt_.params[static_cast<int>(WC.type[i])], WC.A[i], WC.h0[i]);
    const Real kn = k.kn, ks = k.ks;
    // A wall contact is a contact whose other body is the wall: d_A = h, d_B = 0.
    const law::StiffnessBounds b = law::contact_stiffness_bounds(kn, ks, WC.h0[i], 0.0);
    P.k_t[WC.p[i]] += b.kt;
    P.k_th[WC.p[i]] += b.ktheta_A;
    // Wall rotation about X [choice, docs/model.md is silent]: Σ 2 (k_n r_t² + k_s r_n²) with r
    // the lever of the contact point in the wall frame.
    Wall& W = w_.walls[WC.wall[i]];
    const V2 r = V2{P.x[WC.p[i]], P.y[WC.p[i]]} - W.X;
    const V2 nn = W.normal();
    const Real rt = dot(r, perp(nn)), rn = dot(r, nn);
    W.k_th += 2 * (kn * rt * rt + ks * rn * rn);
  }
  // Modules add to the particles' bounds and bound their own bodies (bars: links, element,
  // link and plate bounds of the nodes, §4.5).
  w_.modules.each([&](Module& m) { m.add_stiffness_bounds(w_); });
  const SolverSection& S = w_.cs.solver;
  if (S.mass == MassMode::DensityScaling) {
    w_.dt = 1.0;
    for (std::size_t i = 0; i < n; ++i) {
      P.m[i] = integ::scaled_mass(P.k_t[i], w_.dt, S.safety);
      P.I[i] = integ::scaled_mass(P.k_th[i], w_.dt, S.safety);
    }
    w_.modules.each([&](Module& m) { m.set_masses(w_, w_.dt, S.safety, S.mass); });
    derive_critical_dt();
  } else {
    const Real t = w_.cs.specimen.thickness;
    for (std::size_t i = 0; i < n; ++i) {
      const Real rho = P.material[i] == Material::Stone ? w_.cs.materials.density_stone
                                                        : w_.cs.materials.density_mortar;
      P.m[i] = rho * M_PI * P.r[i] * P.r[i] * t;
      P.I[i] = 0.5 * P.m[i] * P.r[i] * P.r[i];
    }
    w_.modules.each([&](Module& m) { m.set_masses(w_, 0.0, S.safety, S.mass); });
    derive_critical_dt();
    if (S.dt > 0) {
      if (S.dt > dt_crit_)
        throw InputError(fmt::format(
            "{}: solver.dt = {:g} s is above the critical timestep {:g} s ({}); use "
            "solver.dt <= {:g} or 0 for automatic",
            w_.cs.source_file, S.dt, dt_crit_, dt_who_, dt_crit_));
      w_.dt = S.dt;
    } else {
      w_.dt = S.safety * dt_crit_;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    P.inv_m[i] = P.m[i] > 0 ? 1.0 / P.m[i] : 0.0;  // an isolated particle feels no force
    P.inv_I[i] = P.I[i] > 0 ? 1.0 / P.I[i] : 0.0;
  }
  for (Wall& W : w_.walls) {
    W.I = integ::scaled_mass(W.k_th, w_.dt, S.safety);
    W.inv_I = (W.rot_free && W.I > 0) ? 1.0 / W.I : 0.0;
  }
  w_.modules.each([&](Module& m) { m.after_masses(w_); });  // e.g. new contacts' stiffness caps
}

// The critical timestep from the masses and bounds in the World (both modes), and with real
// masses the entity that sets it. Reads only: a resumed Solver calls it on the stored state.
void Solver::derive_critical_dt() {
  const SolverSection& S = w_.cs.solver;
  if (S.mass == MassMode::DensityScaling) {
    dt_crit_ = w_.dt / S.safety;  // by construction: 2√(m/k) = Δt / s
    dt_who_.clear();
    return;
  }
  const ParticleStore& P = w_.P;
  dt_crit_ = INFINITY;
  Index worst = kNone;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Real dc = std::min(integ::critical_dt(P.m[i], P.k_t[i]), integ::critical_dt(P.I[i], P.k_th[i]));
    if (dc < dt_crit_) { dt_crit_ = dc; worst = static_cast<Index>(i); }
  }
  dt_who_ = worst >= 0 ? fmt::format("particle {}, radius {:g} m, stiffness bound {:g} N/m", worst, P.r[worst],
                                     P.k_t[worst])
                       : std::string("no particle");
  w_.modules.each([&](const Module& m) {
    std::string who;
    const double dm = m.critical_dt(&who);
    if (dm < dt_crit_) { dt_crit_ = dm; dt_who_ = who; }
  });
}

double Solver::stress() const {
  const SpecimenSection& s = w_.cs.specimen;
  return top_platen_load(w_.walls) / (s.width * s.thickness);
}
double Solver::disp() const { return top_platen_shortening(w_.walls); }

double Solver::modules_external_work() const {
  double e = 0.0;
  w_.modules.each([&](const Module& m) { e += m.external_work(); });
  return e;
}

double Solver::unbalanced_ratio_omp() {
  const ParticleStore& P = w_.P;
  const double fres = det_sum_omp(P.size(), sum_scratch_, [&](std::size_t i) {
    return std::sqrt(P.fx[i] * P.fx[i] + P.fy[i] * P.fy[i]);
  });
  const ContactStore& C = w_.C;
  const double fcon = det_sum_omp(C.size(), sum_scratch_, [&](std::size_t i) {
    return std::sqrt(C.Fn[i] * C.Fn[i] + C.Fs[i] * C.Fs[i]);
  });
  if (fcon <= 0 || P.size() == 0 || C.size() == 0) return 0.0;
  return (fres / static_cast<double>(P.size())) / (fcon / static_cast<double>(C.size()));
}

// Every guard interval, and only while σ_v exceeds the reference (the rising branch): one
// energy tally (measure()) per interval. Only runs with a post-peak stop pay it.
void Solver::sample_quasi_static_peak() {
  const LoadingSection& L = w_.cs.loading;
  if (L.stop_fraction <= 0 || L.stop_kinetic_ratio <= 0) return;
  if (w_.step % guard_interval(w_.cs) != 0) return;
  const double s = stress();
  if (s > ctl.qs_peak_stress && measure().kinetic_strain_ratio <= L.stop_kinetic_ratio) {
    ctl.qs_peak_stress = s;
    ctl.qs_disp_at_peak = disp();
  }
}

Monitor Solver::measure() const {
  Monitor m;
  const ParticleStore& P = w_.P;
  m.step = w_.step;
  m.disp_mm = disp() * 1e3;
  m.stress_MPa = stress() * 1e-6;
  const SpecimenSection& sp = w_.cs.specimen;
  if (has_platens(w_.walls)) {
    m.bottom_stress_MPa = -platen(w_.walls, Platen::Bottom).F.y / (sp.width * sp.thickness) * 1e-6;
    m.platen_rot = platen(w_.walls, Platen::Top).phi;
  }
  m.rate = ctl.rate;
  double fres = 0, fcon = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    m.kinetic += 0.5 * (P.m[i] * (P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i]) + P.I[i] * P.w[i] * P.w[i]);
    m.damping += P.e_damp[i];
    fres += std::sqrt(P.fx[i] * P.fx[i] + P.fy[i] * P.fy[i]);
  }
  for (const Wall& W : w_.walls) {
    if (!W.rot_free) continue;  // plates: their mass is in the end node's
    m.kinetic += 0.5 * W.I * W.w * W.w;
    m.damping += W.work;
  }
  w_.modules.each([&](const Module& mod) { mod.add_energy(m); });
  auto tally = [&](const auto& C, auto dist, auto type, bool pair) {
    for (std::size_t i = 0; i < C.size(); ++i) {
      const law::State st{C.Fn[i], C.Fs[i]};
      m.strain += law::elastic_energy(lt_.params[static_cast<int>(type(i))], C.A[i], dist(i), st);
      m.dissipated += C.dissipated[i];
      if (pair) fcon += std::sqrt(C.Fn[i] * C.Fn[i] + C.Fs[i] * C.Fs[i]);
      if (C.crack[i] == 1) ++m.cracks_tensile;
      if (C.crack[i] == 2) ++m.cracks_shear;
      if (C.crack[i] != 0 && C.Fn[i] < 0) ++m.cracked_in_compression;
    }
  };
  tally(w_.C, [&](std::size_t i) { return w_.C.d0[i]; }, [&](std::size_t i) { return w_.C.type[i]; }, true);
  tally(w_.WC, [&](std::size_t i) { return w_.WC.h0[i]; }, [&](std::size_t i) { return w_.WC.type[i]; }, false);
  m.unbalanced_ratio = (fcon > 0 && P.size() > 0 && w_.C.size() > 0)
                           ? (fres / static_cast<double>(P.size())) / (fcon / static_cast<double>(w_.C.size()))
                           : 0.0;
  m.work_ext = ctl.work_ext + modules_external_work();
  m.kinetic_strain_ratio = m.strain > 0 ? m.kinetic / m.strain : 0.0;
  const double balance = m.kinetic + m.strain + m.damping + m.dissipated;
  m.energy_error = m.work_ext > 0 ? std::fabs(m.work_ext - balance) / m.work_ext : 0.0;
  return m;
}

StopReason Solver::check_stop() const {
  const Case& cs = w_.cs;
  if (cs.run.max_steps > 0 && w_.step >= cs.run.max_steps) return StopReason::MaxSteps;
  const double maxd = max_displacement(cs);
  if (has_platens(w_.walls) && disp() >= maxd) return StopReason::MaxDisp;
  // The post-peak criterion is armed only once the peak lies beyond 2 % of the displacement
  // limit: the start-up transient of the platen makes an early, tiny stress spike that
  // must not count as the specimen's peak.
  // And only quasi-statically (loading.stop_kinetic_ratio > 0): under density scaling the
  // strongly bonded bars make their linked particles and nodes far heavier than the rest, and
  // at the start of loading they can overshoot and fall back (a stress hump with kinetic /
  // strain energy ≈ 0.3, no cracking); neither that hump is the specimen's peak nor its fall
  // the softening. So the reference is the largest σ_v sampled in a quasi-static state, and
  // the state must be quasi-static when the stop is taken (one energy tally, only on steps
  // where the stress criterion holds).
  const bool qs = cs.loading.stop_kinetic_ratio > 0;
  if (cs.loading.stop_fraction > 0 && peak_behind() && stress() < cs.loading.stop_fraction * peak_for_stop() &&
      (!qs || measure().kinetic_strain_ratio <= cs.loading.stop_kinetic_ratio))
    return StopReason::PostPeak;
  // On the guard's steps (the guard fails a run for this before the peak)
  if (w_.step % guard_interval(cs) == 0 && past_peak() && !platen_overrun().empty()) return StopReason::PlatenOverrun;
  return StopReason::None;
}

// The quasi-static reference where it is sampled (sample_quasi_static_peak: with the
// post-peak stop and its kinetic condition on), else the largest σ_v.
bool Solver::qs_reference() const {
  return w_.cs.loading.stop_fraction > 0 && w_.cs.loading.stop_kinetic_ratio > 0;
}
double Solver::peak_for_stop() const { return qs_reference() ? ctl.qs_peak_stress : ctl.peak_stress; }

// The peak lies behind the platen: beyond 2 % of the displacement limit (the start-up spike
// is not the specimen's peak) and short of the present displacement.
bool Solver::peak_behind() const {
  const Case& cs = w_.cs;
  if (!has_platens(w_.walls)) return false;
  const double maxd = max_displacement(cs);
  const double dpk = qs_reference() ? ctl.qs_disp_at_peak : ctl.disp_at_peak;
  return peak_for_stop() > 0 && dpk >= 0.02 * maxd && disp() > dpk;
}

// In the softening branch: 5 % below the peak, beyond the fluctuations of a quasi-static
// curve before its peak (the reference is sampled every guard interval, so the stress right
// after a sample can dip below it while the specimen still hardens).
bool Solver::past_peak() const { return peak_behind() && stress() < kPastPeakFraction * peak_for_stop(); }

void Solver::check_energy(const Monitor& m) const {
  const std::pair<const char*, double> e[] = {{"kinetic", m.kinetic},   {"strain", m.strain},
                                              {"damping", m.damping},   {"dissipated", m.dissipated},
                                              {"external work", m.work_ext}};
  for (const auto& [what, v] : e)
    if (!std::isfinite(v))
      throw InstabilityError(fmt::format(
          "non-finite {} energy ({}) at step {}: the energy tally has diverged (Δt = {:g}, critical {:g}); "
          "the state is not a result",
          what, v, w_.step, w_.dt, dt_crit_));
}

void Solver::guard(bool full) const {
  const ParticleStore& P = w_.P;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (!std::isfinite(P.e_damp[i]))
      throw InstabilityError(fmt::format("non-finite damping energy at step {} in particle {} (stable id {})", w_.step,
                                         i, P.id[i]));
    if (!std::isfinite(P.x[i]) || !std::isfinite(P.y[i]) || !std::isfinite(P.vx[i]) ||
        !std::isfinite(P.vy[i]) || !std::isfinite(P.w[i]) || !std::isfinite(P.th[i]))
      throw InstabilityError(fmt::format(
          "non-finite state at step {} in particle {} (stable id {}, radius {:g} m): the timestep "
          "is probably above the critical value (Δt = {:g}, critical {:g}) or the stiffness "
          "contrast of its contacts is too high",
          w_.step, i, P.id[i], P.r[i], w_.dt, dt_crit_));
  }
  for (std::size_t i = 0; i < w_.C.size(); ++i)
    if (!std::isfinite(w_.C.Fn[i]) || !std::isfinite(w_.C.Fs[i]) || !std::isfinite(w_.C.dissipated[i]))
      throw InstabilityError(fmt::format("non-finite {} at step {} in contact {} (particles {}–{})",
                                         std::isfinite(w_.C.dissipated[i]) ? "force" : "dissipated energy", w_.step, i,
                                         w_.C.a[i], w_.C.b[i]));
  if (!std::isfinite(ctl.work_ext))
    throw InstabilityError(fmt::format("non-finite platen work at step {} (Δt = {:g}, critical {:g})", w_.step, w_.dt,
                                       dt_crit_));
  w_.modules.each([&](const Module& m) {
    const std::string bad = m.non_finite();
    if (!bad.empty())
      throw InstabilityError(fmt::format(
          "non-finite state at step {} in {} ({} module): the timestep is probably above the critical value "
          "(Δt = {:g}, critical {:g}) or the stiffness contrast of its springs is too high",
          w_.step, bad, m.name(), w_.dt, dt_crit_));
  });
  // Energy: kinetic energy can never exceed all the energy put in (strain energy, damping
  // and dissipation are ≥ 0). A 10 % margin and a floor cover the leap-frog's half-step
  // kinetic energy; an unstable step grows exponentially and crosses it within a few steps.
  double ek = 0, ek_max = 0;
  Index worst = kNone;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double e = 0.5 * (P.m[i] * (P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i]) + P.I[i] * P.w[i] * P.w[i]);
    ek += e;
    if (e > ek_max) { ek_max = e; worst = static_cast<Index>(i); }
  }
  w_.modules.each([&](const Module& m) { ek += m.kinetic_energy(); });
  const double input = ctl.work_ext + ctl.energy_in0 + modules_external_work();
  if (ek > 1.1 * input + 1e-30 && worst != kNone) {
    // The likely cause: the timestep against this particle's stiffness, or a stiffness
    // contrast among its contacts.
    double kmin = INFINITY, kmax = 0;
    for (std::size_t c = 0; c < w_.C.size(); ++c) {
      if (w_.C.a[c] != worst && w_.C.b[c] != worst) continue;
      const double kn = law::stiffness(lt_.params[static_cast<int>(w_.C.type[c])], w_.C.A[c], w_.C.d0[c]).kn;
      kmin = std::min(kmin, kn);
      kmax = std::max(kmax, kn);
    }
    const double dt_p = std::min(integ::critical_dt(P.m[worst], P.k_t[worst]), integ::critical_dt(P.I[worst], P.k_th[worst]));
    const bool bonded = kmax > 0;
    const std::string stiff = bonded ? fmt::format("contact stiffness {:.3g} … {:.3g} N/m, ratio {:.3g}", kmin, kmax, kmax / kmin)
                                     : std::string("no bonded contacts");
    const std::string cause =
        !bonded ? fmt::format("forces from contacts or links that its mass does not account for (Δt = {:.4g}; "
                              "with real masses give solver.dt = 0 for the automatic step)", w_.dt)
        : w_.dt > dt_p ? fmt::format("the timestep Δt = {:.4g} is above this particle's critical value {:.4g}", w_.dt, dt_p)
                       : fmt::format("the stiffness contrast of its contacts (ratio {:.3g}) with Δt = {:.4g}, critical {:.4g}",
                                     kmax / kmin, w_.dt, dt_p);
    throw InstabilityError(fmt::format(
        "kinetic energy {:.4g} J exceeds the energy put in ({:.4g} J) at step {}: the most "
        "energetic entity is particle {} (stable id {}, radius {:g} m, {}, {}). Likely cause: {}",
        ek, input, w_.step, worst, P.id[worst], P.r[worst],
        P.material[worst] == Material::Stone ? "stone" : "mortar", stiff, cause));
  }
  // Last, so that a diverging state is reported by its cause above. Past the peak the same
  // finding ends the run (check_stop) instead of failing it.
  if (!past_peak()) {
    const std::string overrun = platen_overrun();
    if (!overrun.empty())
      throw InstabilityError(overrun + " (loading too fast for the contact stiffness, or a fragment pushed through; "
                                       "materials.new_contacts = true lets fragments bear on the platens)");
  }
  if (full) check_energy(measure());
}

// A platen has passed through a particle when the whole disc lies beyond the platen's surface
// (the normal points from the particles into the wall): its centre is more than its radius
// past the surface. (A centre just past the surface occurs in valid fast-loaded runs, where a
// corner particle is overrun by up to ≈ 0.05 r and pushed back; a disc entirely beyond is
// never pushed back.) A platen spans the specimen's width: a fragment that has left a side
// face and lies beside the platen (its centre outside that span) has not been passed
// through, whatever its height.
std::string Solver::platen_overrun() const {
  if (!has_platens(w_.walls)) return {};
  const ParticleStore& P = w_.P;
  const double half_span = 0.5 * w_.cs.specimen.width;
  for (const Platen k : {Platen::Top, Platen::Bottom}) {
    const Wall& W = platen(w_.walls, k);
    const V2 n = W.normal();
    for (std::size_t i = 0; i < P.size(); ++i) {
      const V2 rel = V2{P.x[i], P.y[i]} - W.X;
      const double beyond = dot(rel, n);
      if (beyond > P.r[i] && std::fabs(dot(rel, perp(n))) <= half_span)
        return fmt::format("particle {} (stable id {}, radius {:g} m, at x = {:g}, y = {:g} m) lies {:g} m beyond the {} "
                           "platen (its centre, more than its radius) at step {}: the platen has passed through it",
                           i, P.id[i], P.r[i], P.x[i], P.y[i], beyond, platen_label(k), w_.step);
    }
  }
  return {};
}

}  // namespace pm2d
