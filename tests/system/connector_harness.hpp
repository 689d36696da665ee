// A reinforced step driven through FrameModule's public API, in the order documented in
// src/frame/frame_module.hpp, for the connector tests until Solver calls the module itself.
// setup() mirrors Solver::setup (particle bounds from pair and wall contacts, then the
// module's bounds, then masses), step() mirrors Solver::step with the module's phases.
#pragma once
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/hash.hpp"
#include "forces/forces.hpp"
#include "frame/frame_module.hpp"
#include "kernels/integrator.hpp"
#include "scene/assemble.hpp"

namespace pm2d::testing {

struct Reinforced {
  World w;
  std::unique_ptr<FrameModule> fm;
  LawTable lt;
  std::vector<WallKin> wk;
  double dt_crit = 0;
  std::string dt_who;
  double work_platens = 0;  ///< J, work of the imposed platen motion on the assembly
  std::vector<V2> prev_wall_force;
  bool parallel = false;  ///< as Solver: small scenes step on one thread (same bits)
  bool energy = true;

  explicit Reinforced(const Case& cs) : w(assemble(cs)) {
    fm = FrameModule::build(w.cs, w);
    colour_contacts(w);  // the plate contacts join the wall-contact batches
    lt = make_law_table(w.cs);
    parallel = w.C.size() >= 4096;
    setup();
  }

  void setup() {
    ParticleStore& P = w.P;
    const std::size_t n = P.size();
    std::fill(P.k_t.begin(), P.k_t.end(), 0.0);
    std::fill(P.k_th.begin(), P.k_th.end(), 0.0);
    for (std::size_t i = 0; i < w.C.size(); ++i) {
      const law::Params& p = lt.params[static_cast<int>(w.C.type[i])];
      const Real kn = p.E_bar * w.C.A[i] / w.C.d0[i], ks = p.alpha * kn;
      const Real dA = w.C.fa[i] * w.C.d0[i], dB = w.C.d0[i] - dA;
      P.k_t[w.C.a[i]] += 2 * (kn + ks);
      P.k_t[w.C.b[i]] += 2 * (kn + ks);
      P.k_th[w.C.a[i]] += ks * dA * (dA + dB);
      P.k_th[w.C.b[i]] += ks * dB * (dA + dB);
    }
    for (std::size_t i = 0; i < w.WC.size(); ++i) {
      const law::Params& p = lt.params[static_cast<int>(w.WC.type[i])];
      const Real kn = p.E_bar * w.WC.A[i] / w.WC.h0[i], ks = p.alpha * kn;
      P.k_t[w.WC.p[i]] += 2 * (kn + ks);
      P.k_th[w.WC.p[i]] += ks * w.WC.h0[i] * w.WC.h0[i];
    }
    if (fm) fm->add_stiffness_bounds(w);  // hook: links (particle + node side), plates
    const SolverSection& S = w.cs.solver;
    if (S.mass == MassMode::DensityScaling) {
      w.dt = 1.0;
      for (std::size_t i = 0; i < n; ++i) {
        P.m[i] = integ::scaled_mass(P.k_t[i], w.dt, S.safety);
        P.I[i] = integ::scaled_mass(P.k_th[i], w.dt, S.safety);
      }
      if (fm) fm->set_masses(w, w.dt, S.safety, S.mass);
      dt_crit = w.dt / S.safety;
    } else {
      const Real t = w.cs.specimen.thickness;
      dt_crit = INFINITY;
      for (std::size_t i = 0; i < n; ++i) {
        const Real rho = P.material[i] == Material::Stone ? w.cs.materials.density_stone
                                                          : w.cs.materials.density_mortar;
        P.m[i] = rho * M_PI * P.r[i] * P.r[i] * t;
        P.I[i] = 0.5 * P.m[i] * P.r[i] * P.r[i];
        const Real dc = std::min(integ::critical_dt(P.m[i], P.k_t[i]), integ::critical_dt(P.I[i], P.k_th[i]));
        if (dc < dt_crit) { dt_crit = dc; dt_who = "particle " + std::to_string(i); }
      }
      if (fm) {
        fm->set_masses(w, 0.0, S.safety, S.mass);
        std::string who;
        const double dn = fm->critical_dt(&who);  // hook: the nodes' critical step
        if (dn < dt_crit) { dt_crit = dn; dt_who = who; }
      }
      w.dt = S.dt > 0 ? S.dt : S.safety * dt_crit;
    }
    for (std::size_t i = 0; i < n; ++i) {
      P.inv_m[i] = P.m[i] > 0 ? 1.0 / P.m[i] : 0.0;
      P.inv_I[i] = P.I[i] > 0 ? 1.0 / P.I[i] : 0.0;
    }
    prev_wall_force.assign(w.walls.size(), V2{});
  }

  /// Walls: reactions, work of the imposed platen velocities, platen translation (the
  /// platens' rotation is not integrated here: tests set rot_free = false).
  void walls_single() {
    wall_reactions(w);
    for (std::size_t k = 0; k < 2 && k < w.walls.size(); ++k) {
      Wall& W = w.walls[k];
      work_platens += -0.5 * dot(prev_wall_force[k] + W.F, W.v) * w.dt;
      prev_wall_force[k] = W.F;
      if (W.moves) W.X = W.X + w.dt * W.v;
    }
  }

  void integrate_particles_omp() {
    ParticleStore& P = w.P;
    const Index n = static_cast<Index>(P.size());
    const Real a = w.cs.solver.damping, dt = w.dt;
#pragma omp for schedule(static)
    for (Index i = 0; i < n; ++i) {
      Real pw = integ::damped_dof(P.x[i], P.vx[i], P.fx[i], P.inv_m[i], a, dt);
      pw += integ::damped_dof(P.y[i], P.vy[i], P.fy[i], P.inv_m[i], a, dt);
      pw += integ::damped_dof(P.th[i], P.w[i], P.mz[i], P.inv_I[i], a, dt);
      P.e_damp[i] -= pw * dt;
    }
  }

  void step() {
    if (fm) fm->sync_plates(w);  // hook: before wall_kinematics
    wall_kinematics(w, wk);
#pragma omp parallel if (parallel)
    {
      zero_forces_omp(w);
      pair_forces_omp(w, lt, energy);
      wall_forces_omp(w, lt, wk, energy);
      if (fm) fm->forces_omp(w);  // hook: after the particle batches
#pragma omp single
      {
        walls_single();
        if (fm) fm->plate_reactions(w);  // hook: after wall_reactions
      }
      integrate_particles_omp();
      if (fm) fm->integrate_omp(w, w.cs.solver.damping, w.dt);  // hook: nodes
    }
    ++w.step;
  }

  double kinetic() const {
    const ParticleStore& P = w.P;
    double e = 0;
    for (std::size_t i = 0; i < P.size(); ++i)
      e += 0.5 * (P.m[i] * (P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i]) + P.I[i] * P.w[i] * P.w[i]);
    return e + (fm ? fm->kinetic_energy() : 0.0);
  }
  double contact_strain() const {
    double u = 0;
    auto tally = [&](const auto& C, auto dist, auto type) {
      for (std::size_t i = 0; i < C.size(); ++i) {
        const law::Params& p = lt.params[static_cast<int>(type(i))];
        const Real kn = p.E_bar * C.A[i] / dist(i), ks = p.alpha * kn;
        u += 0.5 * C.Fn[i] * C.Fn[i] / kn + 0.5 * C.Fs[i] * C.Fs[i] / ks;
      }
    };
    tally(w.C, [&](std::size_t i) { return w.C.d0[i]; }, [&](std::size_t i) { return w.C.type[i]; });
    tally(w.WC, [&](std::size_t i) { return w.WC.h0[i]; }, [&](std::size_t i) { return w.WC.type[i]; });
    return u;
  }
  double strain() const { return contact_strain() + (fm ? fm->strain_energy() : 0.0); }
  double damping() const {
    double e = 0;
    for (const Real x : w.P.e_damp) e += x;
    return e + (fm ? fm->damping_work() : 0.0);
  }
  double dissipated() const {
    double e = 0;
    for (const Real x : w.C.dissipated) e += x;
    for (const Real x : w.WC.dissipated) e += x;
    return e + (fm ? fm->dissipated() : 0.0);
  }
  double external() const { return work_platens + (fm ? fm->external_work() : 0.0); }

  std::string hash() {
    Hasher h;
    const std::string s = state_hash(w);
    h.bytes(s.data(), s.size());
    if (fm) fm->hash(h);
    return h.hex();
  }
};

}  // namespace pm2d::testing
