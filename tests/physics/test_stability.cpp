// Stability suite, short cases (docs/model.md §5): stiff and extreme settings must either run
// stably (finite state, kinetic energy bounded by the energy put in, energy balance kept) or
// be refused with a clear message — and a deliberately unstable run must be caught.
// Bar cases (K = 1000, 1e6, steel–mortar contrast) are in tests/system/test_connectors.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;

namespace {
Case tiny() {
  Case cs = load_case(case_path("quick/tiny.toml"));
  cs.run.max_steps = 0;
  cs.loading.rate = 1e-8;
  return cs;
}

struct Outcome {
  Monitor last;
  double max_kinetic_over_work = 0;
};

/// Runs `steps` steps with the guard every 100 (throws InstabilityError on failure).
Outcome run_guarded(World& w, Solver& s, int steps) {
  Outcome o;
  for (int i = 0; i < steps; ++i) {
    s.step();
    if (w.step % 100 == 0) {
      s.guard();
      const Monitor m = s.measure();
      if (m.work_ext > 0) o.max_kinetic_over_work = std::max(o.max_kinetic_over_work, m.kinetic / m.work_ext);
    }
  }
  o.last = s.measure();
  return o;
}

void expect_stable(const Outcome& o, double energy_tol) {
  EXPECT_TRUE(std::isfinite(o.last.stress_MPa));
  EXPECT_LT(o.max_kinetic_over_work, 1.0) << "kinetic energy must stay below the work put in";
  EXPECT_LT(o.last.energy_error, energy_tol) << "energy balance";
  EXPECT_GT(o.last.stress_MPa, 0.0);
}
}  // namespace

TEST(Stability, LoadingTenTimesFasterThanDefault) {
  Case cs = tiny();
  cs.loading.rate = 1e-7;
  World w = assemble(cs);
  Solver s(w);
  expect_stable(run_guarded(w, s, 3000), 0.02);
}

TEST(Stability, NoDampingAndHeavyDamping) {
  for (double a : {0.0, 0.9}) {
    Case cs = tiny();
    cs.solver.damping = a;
    World w = assemble(cs);
    Solver s(w);
    const Outcome o = run_guarded(w, s, 5000);
    expect_stable(o, 0.02);
    if (a == 0.0) EXPECT_NEAR(o.last.damping, 0.0, 1e-30);
    else EXPECT_GT(o.last.damping, 0.0);
  }
}

TEST(Stability, RadiusRatioTenBetweenNeighbours) {
  Case cs = tiny();
  cs.specimen.radius_min = 0.3e-3;
  cs.specimen.radius_max = 3.0e-3;
  World w = assemble(cs);
  double ratio = 0;
  for (std::size_t c = 0; c < w.C.size(); ++c) {
    const double ra = w.P.r[w.C.a[c]], rb = w.P.r[w.C.b[c]];
    ratio = std::max(ratio, std::max(ra, rb) / std::min(ra, rb));
  }
  ASSERT_GT(ratio, 6.0) << "the assembly must contain strongly unequal neighbours";
  Solver s(w);
  expect_stable(run_guarded(w, s, 5000), 0.02);
}

TEST(Stability, FullyCrackedAssemblyStaysFrictionalAndStable) {
  Case cs = tiny();
  World w = assemble(cs);
  for (auto& c : w.C.crack) c = 1;
  for (auto& c : w.WC.crack) c = 1;
  Solver s(w);
  const Outcome o = run_guarded(w, s, 5000);
  expect_stable(o, 0.05);
  for (std::size_t c = 0; c < w.C.size(); ++c) {
    ASSERT_LE(w.C.Fn[c], 0.0) << "a cracked contact carries no tension";
    ASSERT_LE(std::fabs(w.C.Fs[c]), w.cs.materials.mm.mu * std::fabs(w.C.Fn[c]) * (1 + 1e-12) + 1e-300);
  }
}

TEST(Stability, RealMassUserTimestepAboveCriticalIsRefused) {
  Case cs = tiny();
  cs.solver.mass = MassMode::Real;
  double crit;
  {
    World w = assemble(cs);
    Solver s(w);
    crit = s.critical_dt();
  }
  cs.solver.dt = 1.5 * crit;
  World w = assemble(cs);
  try {
    Solver s(w);
    FAIL() << "a timestep above the critical value must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("critical"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("solver.dt"), std::string::npos) << e.what();
  }
  cs.solver.dt = 0.9 * crit;  // below: accepted and stable
  World w2 = assemble(cs);
  Solver s2(w2);
  EXPECT_EQ(w2.dt, cs.solver.dt);
  EXPECT_NO_THROW(run_guarded(w2, s2, 500));
}

TEST(Stability, GuardCatchesAForcedUnstableRun) {
  // Test-only path: after set-up, the timestep is forced to 3× the critical value.
  Case cs = tiny();
  cs.solver.mass = MassMode::Real;
  World w = assemble(cs);
  Solver s(w);
  w.dt = 3.0 * s.critical_dt();
  try {
    run_guarded(w, s, 5000);
    FAIL() << "the unstable run was not caught";
  } catch (const InstabilityError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("step"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle"), std::string::npos) << msg;
    EXPECT_NE(msg.find("timestep"), std::string::npos) << msg;
    EXPECT_LE(w.step, 1000u) << "caught early";
  }
}

TEST(Stability, GuardCatchesDensityScalingWithMassesTooSmall) {
  Case cs = tiny();
  World w = assemble(cs);
  Solver s(w);
  for (auto& im : w.P.inv_m) im *= 30.0;  // test-only: masses far below the scaled ones
  for (auto& iI : w.P.inv_I) iI *= 30.0;
  EXPECT_THROW(run_guarded(w, s, 5000), InstabilityError);
}

// A bar held by a single particle (docs/model.md §5's "single particle linked to a bar"): the
// largest mass and stiffness contrast a link can meet — one light disc against a whole
// steel bar's nodes, through a strong (K = 1000) or extreme (K = 1e6) interface. Density
// scaling and real masses must both stay finite with kinetic energy bounded by the work.
TEST(Stability, SingleParticleLinkedToABar) {
  for (const MassMode mode : {MassMode::DensityScaling, MassMode::Real}) {
    for (const double K : {1000.0, 1e6}) {
      Case cs = load_case(case_path("quick/bar-block.toml"));
      cs.run.max_steps = 0;
      cs.bars.K = K;
      cs.bars.plates = false;
      cs.solver.mass = mode;
      cs.loading.rate = mode == MassMode::Real ? 1.0 : 1e-8;  // m/s real, m/step scaled
      World w = assemble(cs);
      ASSERT_TRUE(bars_of(w));
      LinkStore& L = bars_of(w)->link;
      ASSERT_GT(L.size(), 2);
      // Keep only the link nearest the bar's mid-length.
      const Index keep = L.size() / 2;
      L.for_each_field([&](const char*, auto& col, unsigned) {
        auto v = col[keep];
        col.assign(1, v);
      });
      L.build_node_index(bars_of(w)->frame);
      ASSERT_EQ(bars_of(w)->links(), 1u);
      // Pull the bar's right end axially (the single link carries it into the block) while
      // the platen compresses: both do work.
      FrameStore& F = bars_of(w)->frame;
      const Index end = F.bars[0].first_node + F.bars[0].n_nodes - 1;
      // Prescribed before the set-up, so the node's own kinetic energy counts as put in.
      F.nodes.fix[end] = kFixAll;
      F.nodes.vx[end] = mode == MassMode::Real ? 1.0 : 1e-8;
      F.nodes.vy[end] = 0;
      F.nodes.w[end] = 0;
      Solver s(w);
      const int steps = mode == MassMode::Real ? 3000 : 4000;
      // The pulled node's kinetic energy is constant (prescribed) and was there at set-up
      // (energy_in0): it is taken off the kinetic energy before the balance.
      const double e0 = s.ctl.energy_in0;
      double max_ke = 0;
      Monitor m;
      try {
        for (int k = 1; k <= steps; ++k) {
          s.step();
          if (k % 100 == 0) {
            s.guard();
            m = s.measure();
            if (m.work_ext > 0) max_ke = std::max(max_ke, (m.kinetic - e0) / m.work_ext);
          }
        }
      } catch (const InstabilityError& e) {
        FAIL() << "K = " << K << ", mode " << static_cast<int>(mode) << ": " << e.what();
      }
      const double err = std::fabs(m.work_ext - (m.kinetic - e0 + m.strain + m.damping + m.dissipated)) / m.work_ext;
      std::printf("single link, K = %g, %s: dt %.3g, %d steps, work %.3g J, max (KE - KE0)/work %.3g, energy error %.2e\n",
                  K, mode == MassMode::Real ? "real masses" : "density scaling", w.dt, steps, m.work_ext, max_ke, err);
      EXPECT_GT(m.work_ext, 0.0) << "the platen and the pulled bar did work";
      EXPECT_EQ(bars_of(w)->non_finite(), "") << "K = " << K;
      EXPECT_TRUE(std::isfinite(m.kinetic) && std::isfinite(m.strain));
      EXPECT_LT(max_ke, 1.0) << "K = " << K << ", mode " << static_cast<int>(mode);
      EXPECT_LT(err, 1e-2) << "K = " << K << ", mode " << static_cast<int>(mode);
    }
  }
}
