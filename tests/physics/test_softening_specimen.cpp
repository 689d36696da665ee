// Specimen-level behaviour of the softening law (MODEL.md §2.4, §3.3): the mortar specimen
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
  return {s.peak_stress, s.disp_at_peak, el.E, last.m.stress_MPa * 1e6,
          last.m.cracks_tensile + last.m.cracks_shear};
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
}
