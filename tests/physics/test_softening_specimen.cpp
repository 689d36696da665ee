// Specimen-level behaviour of the softening law (docs/model.md §2.4, §3.3): the mortar specimen
// has a peak and softens after it, cracks appear, and a halved loading rate gives the same
// curve within a tolerance established by a rate-convergence study (see the comment below).
#include <gtest/gtest.h>

#include <cmath>

#include "driver/measure.hpp"
#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;

namespace {
struct Result {
  double peak, disp_at_peak, E, final_stress;
  std::uint64_t cracks;
  PlatenBalance balance;
};
Result run(double rate) {
  Case cs = load_case(case_path("quick/tiny.toml"));
  cs.run.max_steps = 0;
  cs.loading.rate = rate;
  cs.loading.max_disp = 4e-4;
  cs.loading.stop_fraction = 0.7;
  World w = assemble(cs);
  Solver s(w);
  CurveRecorder rec(w);
  const std::uint64_t every = static_cast<std::uint64_t>(2e-6 / rate);  // a row every 2 µm
  while (s.check_stop() == StopReason::None) {
    s.step();
    if (w.step % every == 0) rec.record(s);
  }
  const CurvePoint& last = rec.record(s);
  const Elastic el = fit_elastic(rec.points(), cs.specimen.height);
  return {s.ctl.peak_stress, s.ctl.disp_at_peak, el.E, last.m.stress_MPa * 1e6,
          last.m.cracks_tensile + last.m.cracks_shear, platen_balance(rec.points())};
}
}  // namespace

TEST(SofteningSpecimen, PeakThenSofteningAndHalvedRateAgrees) {
  const Result a = run(1e-8);   // the default rate
  const Result b = run(5e-9);   // halved
  std::printf("rate 1e-8: peak %.5f MPa at %.4f mm, E %.4f GPa; rate 5e-9: peak %.5f MPa at %.4f mm, E %.4f GPa\n",
              a.peak * 1e-6, a.disp_at_peak * 1e3, a.E * 1e-9, b.peak * 1e-6, b.disp_at_peak * 1e3, b.E * 1e-9);
  // A peak, then softening: the run stops post-peak below 70 % of the peak (before the
  // 0.4 mm limit), with cracks.
  EXPECT_GT(a.peak, 0.3e6);
  EXPECT_LT(a.final_stress, 0.7 * a.peak);
  EXPECT_GT(a.cracks, 10u);
  // Tolerance from the rate study on this specimen (peaks 0.6683, 0.6594, 0.6504, 0.6436,
  // 0.6425 MPa at 1e-7, 5e-8, 2.5e-8, 1e-8, 5e-9 m/step): the peak converges from above,
  // the default-to-halved step is 0.16 %; 0.5 % bounds it with margin for other seeds.
  EXPECT_NEAR(b.peak / a.peak, 1.0, 5e-3);
  EXPECT_NEAR(b.E / a.E, 1.0, 5e-3);
  EXPECT_NEAR(b.disp_at_peak / a.disp_at_peak, 1.0, 0.03);
  EXPECT_LE(b.peak, a.peak * (1 + 1e-3)) << "a slower rate should not raise the peak";
  // Equilibrium between the platens (nothing else loads the specimen vertically): the two
  // reactions agree on the rising branch and at the peak of a quasi-static run.
  std::printf("platen imbalance: 1e-8 %.2e pre-peak, %.2e at the peak; 5e-9 %.2e, %.2e; bottom peak %.5f MPa\n",
              a.balance.pre_peak, a.balance.at_peak, b.balance.pre_peak, b.balance.at_peak, a.balance.bottom_peak_MPa);
  for (const Result* r : {&a, &b}) {
    EXPECT_LT(std::fabs(r->balance.pre_peak), 5e-3);
    EXPECT_LT(std::fabs(r->balance.at_peak), 1e-2);
    EXPECT_NEAR(r->balance.bottom_peak_MPa / (r->peak * 1e-6), 1.0, 1e-2);
  }
}

// The platen balance of a curve, from rows made by hand: a top stress 10 % above the bottom's
// everywhere is an imbalance of 1/11 at the peak and before it; rows below 10 % of the peak
// do not count, and the bottom platen's own peak is its largest row.
TEST(SofteningSpecimen, PlatenBalanceOfHandMadeRows) {
  std::vector<CurvePoint> pts;
  for (const double top : {0.01, 0.2, 0.5, 1.0, 0.6}) {
    CurvePoint p;
    p.m.stress_MPa = top;
    p.m.bottom_stress_MPa = top / 1.1;
    pts.push_back(p);
  }
  pts[0].m.bottom_stress_MPa = 0.0;  // below 10 % of the peak: left out of the average
  const PlatenBalance b = platen_balance(pts);
  EXPECT_NEAR(b.at_peak, 0.1 / 1.1, 1e-15);
  EXPECT_NEAR(b.pre_peak, 0.1 / 1.1, 1e-15);
  EXPECT_NEAR(b.bottom_peak_MPa, 1.0 / 1.1, 1e-15);
  pts[1].m.bottom_stress_MPa = 0.2;  // one balanced row of the three before the peak
  EXPECT_NEAR(platen_balance(pts).pre_peak, 2.0 / 3.0 * (0.1 / 1.1), 1e-15);
  EXPECT_TRUE(std::isnan(platen_balance({}).at_peak));
}

// The post-peak stop needs a quasi-static state (loading.stop_kinetic_ratio): the same state
// that stops the run stops it no longer once kinetic energy is added (a rigid-body drift of
// the whole specimen, which changes no contact force), and stops it again when the condition
// is switched off or the velocities are restored.
TEST(SofteningSpecimen, PostPeakStopNeedsAQuasiStaticState) {
  Case cs = load_case(case_path("quick/tiny.toml"));
  cs.run.max_steps = 0;
  cs.loading.rate = 2e-8;
  cs.loading.max_disp = 4e-4;
  cs.loading.stop_fraction = 0.7;
  World w = assemble(cs);
  Solver s(w);
  while (s.check_stop() == StopReason::None) s.step();
  ASSERT_EQ(s.check_stop(), StopReason::PostPeak) << "the tiny specimen should soften below 70 % before 0.4 mm";
  const Monitor m0 = s.measure();
  EXPECT_LE(m0.kinetic_strain_ratio, cs.loading.stop_kinetic_ratio) << "the real post-peak stop is quasi-static";
  // This specimen's peak is quasi-static: the sampled reference (every 100 steps) is the peak.
  EXPECT_NEAR(s.ctl.qs_peak_stress / s.ctl.peak_stress, 1.0, 2e-3);

  // Drift every particle sideways so that kinetic energy = 0.2 × strain energy.
  double mass = 0;
  for (std::size_t i = 0; i < w.P.size(); ++i) mass += w.P.m[i];
  const double v = std::sqrt(2 * 0.2 * m0.strain / mass);
  const auto vx0 = w.P.vx;
  for (std::size_t i = 0; i < w.P.size(); ++i) w.P.vx[i] += v;
  const Monitor m1 = s.measure();
  EXPECT_GT(m1.kinetic_strain_ratio, 0.15);
  EXPECT_NEAR(m1.stress_MPa, m0.stress_MPa, 1e-12) << "the drift changes no force";
  EXPECT_EQ(s.check_stop(), StopReason::None) << "a fall seen in a dynamic state must not stop the run";
  w.cs.loading.stop_kinetic_ratio = 0;  // the condition off: the stress criterion alone
  EXPECT_EQ(s.check_stop(), StopReason::PostPeak);
  w.cs.loading.stop_kinetic_ratio = cs.loading.stop_kinetic_ratio;
  w.P.vx = vx0;
  EXPECT_EQ(s.check_stop(), StopReason::PostPeak);

  // A higher peak reached in a dynamic state (here: the overall peak raised, the quasi-static
  // reference put where the present stress is 80 % of it) is not the reference of the stop.
  const double qs0 = s.ctl.qs_peak_stress;
  s.ctl.peak_stress = 3 * qs0;
  s.ctl.qs_peak_stress = s.stress() / 0.8;
  EXPECT_EQ(s.check_stop(), StopReason::None) << "σ_v is above 70 % of the quasi-static peak";
  w.cs.loading.stop_kinetic_ratio = 0;  // the condition off: the overall peak is the reference
  EXPECT_EQ(s.check_stop(), StopReason::PostPeak);
}

// A disc wholly beyond a platen (the platen has passed through it): before the peak the
// guard fails the run; past the peak the run ends there (check_stop, on the guard's steps),
// with what it has, and the guard lets that last state through.
TEST(SofteningSpecimen, PlatenOverrunFailsARunBeforeThePeakAndEndsItPast) {
  Case cs = load_case(case_path("quick/tiny.toml"));
  cs.run.max_steps = 0;
  cs.loading.rate = 2e-8;
  cs.loading.max_disp = 4e-4;
  cs.loading.stop_fraction = 0;  // no post-peak stop: the overrun is the only one
  World w = assemble(cs);
  Solver s(w);
  const std::uint64_t every = std::max<std::uint64_t>(1, cs.solver.guard_every_steps);
  std::size_t top = 0;  // the highest particle, under the top platen's span
  for (std::size_t i = 0; i < w.P.size(); ++i)
    if (w.P.y[i] > w.P.y[top]) top = i;
  // its centre 1.01 radii beyond the top platen's (possibly rotated) surface, at its own x
  auto place_beyond = [&] {
    const Wall& W = platen(w.walls, Platen::Top);
    const V2 n = W.normal();
    w.P.y[top] = W.X.y + (1.01 * w.P.r[top] - (w.P.x[top] - W.X.x) * n.x) / n.y;
  };
  for (std::uint64_t k = 0; k < 2 * every; ++k) s.step();
  ASSERT_FALSE(s.past_peak());
  const double y0 = w.P.y[top];
  place_beyond();
  EXPECT_THROW(s.guard(), InstabilityError) << "before the peak an overrun fails the run";
  EXPECT_EQ(s.check_stop(), StopReason::None);
  w.P.y[top] = y0;

  while (!s.past_peak() && s.disp() < cs.loading.max_disp) s.step();
  while (w.step % every != 0) s.step();
  ASSERT_TRUE(s.past_peak()) << "the tiny specimen softens before 0.4 mm";
  EXPECT_EQ(s.peak_for_stop(), s.ctl.peak_stress) << "no post-peak stop: the largest stress is the reference";
  EXPECT_EQ(s.check_stop(), StopReason::None);
  EXPECT_NO_THROW(s.guard(true));
  const double y1 = w.P.y[top];
  place_beyond();
  EXPECT_EQ(s.check_stop(), StopReason::PlatenOverrun);
  EXPECT_NO_THROW(s.guard(true)) << "past the peak the guard leaves the overrun to check_stop";
  const std::string why = s.platen_overrun();
  EXPECT_NE(why.find("particle " + std::to_string(top) + " "), std::string::npos) << why;
  EXPECT_NE(why.find("top platen"), std::string::npos) << why;
  w.P.y[top] = y1;
  EXPECT_EQ(s.check_stop(), StopReason::None);
  EXPECT_TRUE(s.platen_overrun().empty());
}
