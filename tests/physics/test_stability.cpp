// Stability suite, short cases (MODEL.md §5): stiff and extreme settings must either run
// stably (finite state, kinetic energy bounded by the energy put in, energy balance kept) or
// be refused with a clear message — and a deliberately unstable run must be caught.
// Bar cases (K = 1000, 1e6, steel–mortar contrast) are in tests/system/test_connectors.cpp.
#include <gtest/gtest.h>

#include <cmath>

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
