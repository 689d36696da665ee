// Unit tests of the stateless contact law (kernels/contact_law.hpp, docs/model.md §2.2–2.6).
// One contact is driven through prescribed displacement paths in small increments and
// compared with closed forms of the bilinear law; energy tolerances are derived from the
// step size (trapezoidal error at a kink of the force–displacement curve).
#include "kernels/contact_law.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <type_traits>
#include <utility>
#include <vector>

namespace {

using namespace pm2d::law;

// docs/model.md §2.5 defaults (fracture energies in J/m², the N/mm reading).
Params stone() { return make_params(8.60e9, 0.11, 8.90e6, 35.7e6, 1.0, 383.8, 56140.3, 0.0); }
Params mortar() { return make_params(0.09e9, 0.43, 0.16e6, 0.16e6, 1.0, 1.3, 3.0, 0.80e6); }
// The source table read literally ("N/m"): every contact brittle.
Params stone_literal() { return make_params(8.60e9, 0.11, 8.90e6, 35.7e6, 1.0, 0.3838, 56.1403, 0.0); }
Params mortar_literal() { return make_params(0.09e9, 0.43, 0.16e6, 0.16e6, 1.0, 0.0013, 0.0030, 0.80e6); }

constexpr double kThick = 0.80;             // wall-model thickness t (m)
constexpr double kDs = 8e-3, kDm = 2e-3;    // typical centre distances: stone, mortar
constexpr double kAs = 4e-3 * kThick;       // A_c = L_c t
constexpr double kAm = 1e-3 * kThick;

struct Contact {
  Params p;
  double A, d;
  State s{};
  double kn() const { return stiffness(p, A, d).kn; }
  double ks() const { return stiffness(p, A, d).ks; }
  Envelope env() const { return envelope(p, d); }
};

template <Variant V>
double step(Contact& c, double dun, double dus) {
  return update<V, true>(c.p, c.A, c.d, dun, dus, c.s);
}

// Closed-form bilinear envelope (§2.4) for monotonic loading: F(u) for u ≥ 0.
double bilinear(double k, double F0, double up, double uu, double u) {
  if (u <= up) return k * u;
  if (u >= uu) return 0.0;
  return F0 * (uu - u) / (uu - up);
}

// Drive c by n equal increments to the target (u_n, u_s) totals *added* to the current ones.
template <Variant V>
double drive(Contact& c, double dun_total, double dus_total, int n) {
  double diss = 0;
  for (int i = 0; i < n; ++i) diss += step<V>(c, dun_total / n, dus_total / n);
  return diss;
}

TEST(ContactLaw, MakeParamsClosedForms) {
  const Params p = stone();
  EXPECT_DOUBLE_EQ(p.u_un, 2 * 383.8 / 8.90e6);
  EXPECT_DOUBLE_EQ(p.u_us, 2 * 56140.3 / 35.7e6);
  const Contact c{p, kAs, kDs};
  const Envelope e = c.env();
  // u_pn = F_t0/k_n, u_ps = C_0/k_s (§2.4)
  EXPECT_NEAR(e.u_pn, p.sigma_t * kAs / c.kn(), 1e-15 * e.u_pn);
  EXPECT_NEAR(e.u_ps, p.tau_c * kAs / c.ks(), 1e-15 * e.u_ps);
  EXPECT_DOUBLE_EQ(c.kn(), 8.60e9 * kAs / kDs);
  EXPECT_DOUBLE_EQ(c.ks(), 0.11 * c.kn());
  EXPECT_EQ(softening_variant(stone()), Variant::Softening);
  EXPECT_EQ(softening_variant(mortar()), Variant::SofteningCap);
  EXPECT_TRUE(std::isinf(stone().cap_stress));
  EXPECT_DOUBLE_EQ(mortar().cap_stress, 0.80e6);
}

TEST(ContactLaw, DuctilityRatiosOfDefaultMaterials) {
  const Envelope m = envelope(mortar(), kDm), s = envelope(stone(), kDs);
  const double mn = m.u_un / m.u_pn, ms = m.u_us / m.u_ps;
  const double sn = s.u_un / s.u_pn, ss = s.u_us / s.u_ps;
  std::printf("ductility u_u/u_p: mortar (d = 2 mm) tension %.2f shear %.2f; "
              "stone (d = 8 mm) tension %.2f shear %.2f\n", mn, ms, sn, ss);
  EXPECT_FALSE(m.brittle_n || m.brittle_s || s.brittle_n || s.brittle_s);
  for (double r : {mn, ms}) { EXPECT_GT(r, 4.0); EXPECT_LT(r, 6.0); }
  for (double r : {sn, ss}) { EXPECT_GT(r, 9.0); EXPECT_LT(r, 12.0); }
}

// Tension: force follows the bilinear law; the full softening dissipates G_n A_c.
TEST(ContactLaw, TensileCurveAndFractureEnergy) {
  Contact c{stone(), kAs, kDs};
  const Envelope e = c.env();
  const double kn = c.kn(), F0 = c.p.sigma_t * c.A;
  const double h = e.u_un / 397.3;  // step not commensurate with u_p or u_u
  const int n = static_cast<int>(1.1 * e.u_un / h);
  double diss = 0, Fpeak = 0, upeak = 0;
  for (int i = 0; i < n; ++i) {
    const bool was_intact = c.s.crack == 0;
    diss += step<Variant::Softening>(c, h, 0.0);
    ASSERT_NEAR(c.s.Fn, bilinear(kn, F0, e.u_pn, e.u_un, c.s.un), 1e-9 * F0) << "step " << i;
    EXPECT_EQ(c.s.Fs, 0.0);
    if (c.s.Fn > Fpeak) { Fpeak = c.s.Fn; upeak = c.s.un; }
    // Cracked exactly from the step the opening passes u_u.
    EXPECT_EQ(c.s.crack != 0, c.s.un >= e.u_un) << "step " << i;
    if (was_intact && c.s.crack != 0) {
      EXPECT_EQ(c.s.crack, kCrackTensile);
    }
  }
  EXPECT_NEAR(Fpeak, F0, kn * h);
  EXPECT_NEAR(upeak, e.u_pn, h);
  // Trapezoid error of a piecewise-linear curve at a kink inside a step ≤ |Δslope| h²/8.
  const double k_soft = F0 / (e.u_un - e.u_pn);
  const double GA = 383.8 * c.A;
  const double tol = (kn + k_soft) * h * h / 8 + k_soft * h * h / 8 + 1e-12 * GA;
  std::printf("tension: dissipated %.9g J, G_n A_c %.9g J, |error| %.3g <= tol %.3g\n", diss, GA,
              std::abs(diss - GA), tol);
  EXPECT_NEAR(diss, GA, tol);
  EXPECT_EQ(elastic_energy(c.p, c.A, c.d, c.s), 0.0);
}

// Shear (no normal force): bilinear in both slip directions; full softening dissipates G_s A_c.
TEST(ContactLaw, ShearCurveAndFractureEnergy) {
  for (double sign : {1.0, -1.0}) {
    Contact c{mortar(), kAm, kDm};
    const Envelope e = c.env();
    const double ks = c.ks(), C0 = c.p.tau_c * c.A;
    const double h = e.u_us / 311.7;
    const int n = static_cast<int>(1.1 * e.u_us / h);
    double diss = 0, Fpeak = 0, upeak = 0;
    for (int i = 0; i < n; ++i) {
      diss += step<Variant::SofteningCap>(c, 0.0, sign * h);
      ASSERT_NEAR(sign * c.s.Fs, bilinear(ks, C0, e.u_ps, e.u_us, std::abs(c.s.us)), 1e-9 * C0);
      EXPECT_EQ(c.s.Fn, 0.0);
      if (sign * c.s.Fs > Fpeak) { Fpeak = sign * c.s.Fs; upeak = std::abs(c.s.us); }
      EXPECT_EQ(c.s.crack != 0, std::abs(c.s.us) >= e.u_us);
    }
    EXPECT_EQ(c.s.crack, kCrackShear);
    EXPECT_NEAR(Fpeak, C0, ks * h);
    EXPECT_NEAR(upeak, e.u_ps, h);
    const double k_soft = C0 / (e.u_us - e.u_ps);
    const double GA = 3.0 * c.A;
    const double tol = (ks + 2 * k_soft) * h * h / 8 + 1e-12 * GA;
    std::printf("shear (%+.0f): dissipated %.9g J, G_s A_c %.9g J, |error| %.3g <= tol %.3g\n", sign,
                diss, GA, std::abs(diss - GA), tol);
    EXPECT_NEAR(diss, GA, tol);
  }
}

// The energy error is second order in the step (kinks only) for several step sizes, and far
// below the first-order error ≈ F_t0 h that a damage lagging one step behind would give.
TEST(ContactLaw, FractureEnergyErrorIsSecondOrderInStep) {
  for (const Params& p : {stone(), mortar()}) {
    for (double steps : {37.3, 74.6, 149.2, 1000.7}) {
      Contact c{p, kAm, kDm};
      const Envelope e = c.env();
      const double kn = c.kn(), F0 = p.sigma_t * c.A, h = e.u_un / steps;
      const double GA = 0.5 * F0 * e.u_un;  // = G_n A_c
      const double diss =
          drive<Variant::Softening>(c, h * std::floor(1.2 * steps), 0.0,
                                    static_cast<int>(std::floor(1.2 * steps)));
      const double k_soft = F0 / (e.u_un - e.u_pn);
      const double tol = (kn + 2 * k_soft) * h * h / 8 + 1e-12 * GA;
      EXPECT_NEAR(diss, GA, tol) << "u_u/h = " << steps;
      EXPECT_LT(tol, 0.25 * F0 * h);  // the test distinguishes the lagged ordering
    }
  }
}

// Energy = true: every elastic step dissipates exactly 0.0, in every variant.
TEST(ContactLaw, ElasticLoopsDissipateExactlyZero) {
  auto loop = [](auto variant_tag, Contact c, double un_amp, double un_mid, double us_amp) {
    constexpr Variant V = decltype(variant_tag)::value;
    constexpr double pi = std::numbers::pi;
    double un_prev = 0, us_prev = 0, total = 0;
    for (int i = 0; i <= 2000; ++i) {  // first step jumps to (un_mid, us(0)): also elastic
      const double t = i / 2000.0;
      const double un = un_mid + un_amp * std::sin(2 * pi * 3 * t);
      const double us = us_amp * std::sin(2 * pi * 5 * t + 0.3);
      const double dd = step<V>(c, un - un_prev, us - us_prev);
      EXPECT_EQ(dd, 0.0) << "step " << i;
      total += dd;
      un_prev = un;
      us_prev = us;
    }
    EXPECT_EQ(total, 0.0);
    EXPECT_EQ(c.s.crack, 0);
  };
  using E = std::integral_constant<Variant, Variant::Elastic>;
  using S = std::integral_constant<Variant, Variant::Softening>;
  using SC = std::integral_constant<Variant, Variant::SofteningCap>;
  using F = std::integral_constant<Variant, Variant::Frictional>;
  const Contact s{stone(), kAs, kDs}, m{mortar(), kAm, kDm};
  const Envelope es = s.env(), em = m.env();
  loop(E{}, s, 5 * es.u_un, 0.0, 5 * es.u_us);
  loop(S{}, s, 0.9 * es.u_pn, 0.0, 0.5 * es.u_ps);
  // Cap: F_c = 5 F_t0 for the mortar, so loops between −0.9 F_c and 0.9 F_t0 are elastic.
  const double uc = m.p.cap_stress * m.A / m.kn();
  loop(SC{}, m, 0.44 * uc, -0.45 * uc, 0.5 * em.u_ps);
  // Frictional: pre-compressed by N, shear loops below μN.
  const double N = 0.5 * uc * m.kn();
  loop(F{}, m, 0.2 * uc, -0.5 * uc, 0.3 * m.p.mu * (N - 0.2 * uc * m.kn()) / m.ks());
}

// The compact dissipation ½(F_old+F_new)(F_tr−F_new)/k equals the definition
// "trapezoidal work − Δ(½F²/k)" on every step of paths that do clip.
TEST(ContactLaw, DissipationMatchesTrapezoidMinusStoredEnergy) {
  Contact c{mortar(), kAm, kDm};
  const Envelope e = c.env();
  std::vector<std::pair<double, double>> path;  // (Δu_n, Δu_s)
  for (int i = 0; i < 200; ++i) path.push_back({0.5 * e.u_un / 200, 0.3 * e.u_us / 200});
  for (int i = 0; i < 200; ++i) path.push_back({-3 * e.u_un / 200, -0.1 * e.u_us / 200});
  for (int i = 0; i < 200; ++i) path.push_back({0.0, 1.5 * e.u_us / 200});
  for (int i = 0; i < 100; ++i) path.push_back({e.u_un / 50, -e.u_us / 50});
  double sum = 0, sum_ref = 0;
  for (auto [dun, dus] : path) {
    const State o = c.s;
    const double E0 = elastic_energy(c.p, c.A, c.d, o);
    const double dd = step<Variant::SofteningCap>(c, dun, dus);
    const double W = 0.5 * (o.Fn + c.s.Fn) * dun + 0.5 * (o.Fs + c.s.Fs) * dus;
    const double ref = W - (elastic_energy(c.p, c.A, c.d, c.s) - E0);
    const double scale = std::abs(W) + E0 + elastic_energy(c.p, c.A, c.d, c.s);
    ASSERT_NEAR(dd, ref, 1e-9 * scale + 1e-30);
    sum += dd;
    sum_ref += ref;
  }
  EXPECT_GT(sum, 0.0);
  EXPECT_NEAR(sum, sum_ref, 1e-9 * sum);
}

TEST(ContactLaw, EnergyFlagDoesNotChangeForces) {
  Contact a{mortar(), kAm, kDm}, b = a;
  const Envelope e = a.env();
  for (int i = 0; i < 500; ++i) {
    const double dun = e.u_un * 0.01 * std::sin(0.05 * i), dus = e.u_us * 0.01 * std::cos(0.03 * i);
    update<Variant::SofteningCap, false>(a.p, a.A, a.d, dun, dus, a.s);
    update<Variant::SofteningCap, true>(b.p, b.A, b.d, dun, dus, b.s);
    ASSERT_EQ(a.s.Fn, b.s.Fn);
    ASSERT_EQ(a.s.Fs, b.s.Fs);
    ASSERT_EQ(a.s.crack, b.s.crack);
  }
  EXPECT_EQ(update<Variant::SofteningCap>(a.p, a.A, a.d, 1e-3, 1e-3, a.s), 0.0);
}

// Mixed mode: D = D_n + D_s, and the shear damage lowers the tensile strength too.
TEST(ContactLaw, MixedModeDamageAddsUp) {
  Contact c{mortar(), kAm, kDm};
  const Envelope e = c.env();
  const double kn = c.kn(), F0 = c.p.sigma_t * c.A, C0 = c.p.tau_c * c.A;
  const double un1 = e.u_pn + 0.3 * (e.u_un - e.u_pn);
  drive<Variant::SofteningCap>(c, un1, 0.0, 400);
  EXPECT_NEAR(c.s.Fn, 0.7 * F0, 1e-9 * F0);
  step<Variant::SofteningCap>(c, -c.s.Fn / kn, 0.0);  // unload to zero normal force
  EXPECT_NEAR(c.s.Fn, 0.0, 1e-9 * F0);
  const double us1 = e.u_ps + 0.2 * (e.u_us - e.u_ps);
  drive<Variant::SofteningCap>(c, 0.0, us1, 400);
  const Damage D = damage(c.p, c.A, c.d, c.s);
  EXPECT_NEAR(D.Dn, 0.3, 1e-9);
  EXPECT_NEAR(D.Ds, 0.2, 1e-9);
  EXPECT_NEAR(D.D, D.Dn + D.Ds, 1e-15);
  EXPECT_NEAR(c.s.Fs, (1 - D.D) * C0, 1e-9 * C0);  // on the reduced cohesion
  // Reopen up to the previous largest opening: tension plateaus at (1 − D) F_t0.
  drive<Variant::SofteningCap>(c, un1 - c.s.un, 0.0, 400);
  EXPECT_NEAR(c.s.Fn, 0.5 * F0, 1e-9 * F0);
  EXPECT_EQ(c.s.crack, 0);
}

// Crack type: recorded the step D first reaches 1; tensile iff D_n ≥ D_s at that step.
TEST(ContactLaw, CrackTypeClassification) {
  struct Case { double Dn_first; std::uint8_t expect; };
  for (Case k : {Case{0.6, kCrackTensile}, Case{0.3, kCrackShear}, Case{0.0, kCrackShear},
                 Case{1.0, kCrackTensile}}) {
    Contact c{stone(), kAs, kDs};
    const Envelope e = c.env();
    drive<Variant::Softening>(c, e.u_pn + k.Dn_first * (e.u_un - e.u_pn) * (1 + 1e-9), 0.0, 500);
    if (k.Dn_first < 1) {
      EXPECT_EQ(c.s.crack, 0);
      step<Variant::Softening>(c, -c.s.Fn / c.kn(), 0.0);
      const double h = e.u_us / 1000;
      while (c.s.crack == 0 && std::abs(c.s.us) < 2 * e.u_us) {
        const Damage before = damage(c.p, c.A, c.d, c.s);
        step<Variant::Softening>(c, 0.0, h);
        if (c.s.crack != 0) {
          EXPECT_LT(before.D, 1.0);
        }
      }
    }
    const Damage D = damage(c.p, c.A, c.d, c.s);
    EXPECT_EQ(D.D, 1.0);
    EXPECT_EQ(c.s.crack, k.expect) << "D_n first = " << k.Dn_first << ", D_s " << D.Ds;
  }
}

// Cap: perfectly plastic plateau at −σ_c A, elastic unloading with slope k_n.
TEST(ContactLaw, CompressiveCapPlateauAndElasticUnloading) {
  Contact c{mortar(), kAm, kDm}, nocap = c;
  const double kn = c.kn(), Fc = c.p.sigma_c * c.A, uc = Fc / kn;
  const double h = uc / 97.1;
  const int n = static_cast<int>(3 * uc / h);
  double diss = 0;
  for (int i = 0; i < n; ++i) {
    diss += step<Variant::SofteningCap>(c, -h, 0.0);
    step<Variant::Softening>(nocap, -h, 0.0);
    ASSERT_NEAR(c.s.Fn, std::max(kn * c.s.un, -Fc), 1e-9 * Fc);
    ASSERT_NEAR(nocap.s.Fn, kn * nocap.s.un, 1e-9 * Fc);  // no cap: linear
  }
  EXPECT_DOUBLE_EQ(c.s.Fn, -Fc);
  const double umin = c.s.un;
  // Unload: slope k_n, force zero at the plastic offset umin + F_c/k_n.
  double F_prev = c.s.Fn, u_prev = c.s.un;
  for (int i = 0; i < 50; ++i) {
    diss += step<Variant::SofteningCap>(c, uc / 50, 0.0);
    EXPECT_NEAR((c.s.Fn - F_prev) / (c.s.un - u_prev), kn, 1e-6 * kn);
    F_prev = c.s.Fn;
    u_prev = c.s.un;
  }
  EXPECT_NEAR(c.s.Fn, 0.0, 1e-9 * Fc);
  EXPECT_NEAR(c.s.un, umin + uc, 1e-9 * uc);
  EXPECT_LT(c.s.un, 0.0);  // permanent plastic shortening
  // Dissipated = F_c × plastic shortening, trapezoid error at the one kink ≤ k_n h²/8.
  const double expect = Fc * (-umin - uc);
  EXPECT_NEAR(diss, expect, kn * h * h / 8 + 1e-12 * expect);
  EXPECT_EQ(c.s.crack, 0);
}

// Unloading from the softening branch: slope k_n, damage frozen, plastic offset; reloading
// returns elastically to the envelope and continues softening on it.
TEST(ContactLaw, ElasticUnloadingFromSofteningLeavesPlasticOffset) {
  Contact c{stone(), kAs, kDs};
  const Envelope e = c.env();
  const double kn = c.kn(), F0 = c.p.sigma_t * c.A;
  const double u1 = e.u_pn + 0.5 * (e.u_un - e.u_pn);
  drive<Variant::Softening>(c, u1, 0.0, 1000);
  const double F1 = c.s.Fn;
  EXPECT_NEAR(F1, 0.5 * F0, 1e-9 * F0);
  const double uoff = u1 - F1 / kn;
  EXPECT_GT(uoff, e.u_pn);  // offset beyond the peak opening: a real plastic opening
  const double D1 = damage(c.p, c.A, c.d, c.s).D;
  // Unload through zero into compression (−F1), 200 steps.
  double F_prev = c.s.Fn, u_prev = c.s.un;
  for (int i = 0; i < 200; ++i) {
    step<Variant::Softening>(c, -2 * F1 / kn / 200, 0.0);
    ASSERT_NEAR((c.s.Fn - F_prev) / (c.s.un - u_prev), kn, 1e-6 * kn);
    ASSERT_NEAR(c.s.Fn, kn * (c.s.un - uoff), 1e-9 * F0);
    F_prev = c.s.Fn;
    u_prev = c.s.un;
    EXPECT_EQ(damage(c.p, c.A, c.d, c.s).D, D1);
  }
  EXPECT_NEAR(c.s.Fn, -F1, 1e-9 * F0);
  // Reload past u1 to the crack: elastic to (u1, F1), then the envelope again.
  const double h = 2 * F1 / kn / 200;
  while (c.s.un < 1.05 * e.u_un) {
    step<Variant::Softening>(c, h, 0.0);
    const double expect = c.s.un <= u1 ? kn * (c.s.un - uoff)
                                        : bilinear(kn, F0, e.u_pn, e.u_un, c.s.un);
    ASSERT_NEAR(c.s.Fn, expect, 1e-9 * F0) << "u = " << c.s.un;
  }
  EXPECT_EQ(c.s.crack, kCrackTensile);
}

// Cracked: no tension, no cohesion, |F_s| ≤ μ|F_n|; reopens and recloses any number of times.
TEST(ContactLaw, CrackedContactIsFrictionalAndReopens) {
  Contact c{stone(), kAs, kDs};
  const Envelope e = c.env();
  const double kn = c.kn(), ks = c.ks(), mu = c.p.mu;
  drive<Variant::Softening>(c, 1.2 * e.u_un, 0.0, 600);
  ASSERT_EQ(c.s.crack, kCrackTensile);
  const double N = 2 * c.p.sigma_t * c.A;  // compression larger than the old tensile strength
  for (int cycle = 0; cycle < 3; ++cycle) {
    // Open further and shear: nothing carried.
    for (int i = 0; i < 50; ++i) {
      step<Variant::Softening>(c, e.u_pn / 10, e.u_ps / 10);
      ASSERT_EQ(c.s.Fn, 0.0);
      ASSERT_EQ(c.s.Fs, 0.0);
    }
    // Close: compression builds with slope k_n (incremental, from the current position).
    double F_prev = c.s.Fn;
    for (int i = 0; i < 100; ++i) {
      step<Variant::Softening>(c, -N / kn / 100, 0.0);
      ASSERT_LT(c.s.Fn, 0.0);
      ASSERT_NEAR(c.s.Fn - F_prev, -N / 100, 1e-9 * N);
      F_prev = c.s.Fn;
    }
    EXPECT_NEAR(c.s.Fn, -N, 1e-9 * N);
    // Slide both ways: |F_s| ≤ μ|F_n|, reached while sliding.
    const double sgn = cycle % 2 ? -1.0 : 1.0;
    for (int i = 0; i < 100; ++i) {
      step<Variant::Softening>(c, 0.0, sgn * 3 * mu * N / ks / 100);
      ASSERT_LE(std::abs(c.s.Fs), mu * std::abs(c.s.Fn) * (1 + 1e-15));
    }
    EXPECT_NEAR(c.s.Fs, sgn * mu * N, 1e-9 * N);
    // Reopen: compression released elastically, then no force at all.
    step<Variant::Softening>(c, 0.5 * N / kn, 0.0);
    EXPECT_NEAR(c.s.Fn, -0.5 * N, 1e-9 * N);
    EXPECT_NEAR(c.s.Fs, sgn * 0.5 * mu * N, 1e-9 * N);  // friction limit follows F_n
    step<Variant::Softening>(c, N / kn, 0.0);
    EXPECT_EQ(c.s.Fn, 0.0);
    EXPECT_EQ(c.s.Fs, 0.0);
    EXPECT_EQ(c.s.crack, kCrackTensile);
    EXPECT_EQ(damage(c.p, c.A, c.d, c.s).D, 1.0);
  }
}

// Mohr–Coulomb with compression: |F_s| = min(k_s u_s, (1 − D_s)C_0 + μN), then μN cracked.
TEST(ContactLaw, ShearUnderCompressionFollowsMohrCoulomb) {
  Contact c{stone(), kAs, kDs};
  const Envelope e = c.env();
  const double kn = c.kn(), ks = c.ks(), C0 = c.p.tau_c * c.A, mu = c.p.mu;
  const double N = 0.3 * C0;
  step<Variant::Softening>(c, -N / kn, 0.0);
  ASSERT_NEAR(c.s.Fn, -N, 1e-12 * N);
  const double h = e.u_us / 500.3;
  bool yielded_before_peak_disp = false;
  while (std::abs(c.s.us) < 1.2 * e.u_us) {
    step<Variant::Softening>(c, 0.0, h);
    const double u = c.s.us;
    const double Ds = std::clamp((u - e.u_ps) / (e.u_us - e.u_ps), 0.0, 1.0);
    const double expect = std::min(ks * u, (1 - Ds) * C0 + mu * N);
    ASSERT_NEAR(c.s.Fs, expect, 1e-9 * C0) << "u_s = " << u;
    if (c.s.Fs < ks * u * (1 - 1e-9) && u < e.u_ps) yielded_before_peak_disp = true;
    EXPECT_NEAR(c.s.Fn, -N, 1e-12 * N);
  }
  EXPECT_FALSE(yielded_before_peak_disp);  // compression raises the limit above C_0
  EXPECT_EQ(c.s.crack, kCrackShear);
  EXPECT_NEAR(c.s.Fs, mu * N, 1e-12 * N);
}

// Brittle fallback: the literal source values (N/m) give u_u < u_p; D jumps to 1 past u_p.
TEST(ContactLaw, LiteralSourceValuesAreBrittle) {
  for (const Params& p : {stone_literal(), mortar_literal()}) {
    const bool is_stone = p.E_bar > 1e9;
    Contact c{p, is_stone ? kAs : kAm, is_stone ? kDs : kDm};
    const Envelope e = c.env();
    EXPECT_TRUE(e.brittle_n && e.brittle_s);
    EXPECT_LT(p.u_un, e.u_pn);
    EXPECT_LT(p.u_us, e.u_ps);
    EXPECT_EQ(e.u_un, e.u_pn);
    const double kn = c.kn(), F0 = p.sigma_t * c.A;
    const double h = e.u_pn / 101.7;
    double diss = 0;
    while (c.s.crack == 0) {
      const double u_old = c.s.un;
      diss += step<Variant::SofteningCap>(c, h, 0.0);
      if (c.s.un <= e.u_pn) {
        ASSERT_NEAR(c.s.Fn, kn * c.s.un, 1e-9 * F0);
      } else {
        EXPECT_LT(u_old, e.u_pn * (1 + 1e-12));  // cracks on the first step past u_p
        EXPECT_EQ(c.s.Fn, 0.0);
      }
    }
    EXPECT_EQ(c.s.crack, kCrackTensile);
    // Released energy ½ k u_old u_new ∈ ½ k u_p (u_p ± h).
    EXPECT_NEAR(diss, 0.5 * F0 * e.u_pn, 0.5 * kn * h * (e.u_pn + h));
    // Shear: brittle too.
    Contact s{p, c.A, c.d};
    while (s.s.crack == 0) step<Variant::SofteningCap>(s, 0.0, e.u_ps / 101.7);
    EXPECT_EQ(s.s.crack, kCrackShear);
    EXPECT_GT(s.s.us, e.u_ps);
    EXPECT_LT(s.s.us, e.u_ps * (1 + 1.01 / 101.7));
    EXPECT_EQ(s.s.Fs, 0.0);
  }
  // No tensile strength or no fracture energy: brittle as well.
  EXPECT_TRUE(envelope(make_params(1e9, 0.2, 1e6, 1e6, 1, 0.0, 0.0, 0), 1e-3).brittle_n);
}

TEST(ContactLaw, ElasticVariantHasNoLimits) {
  Contact c{mortar(), kAm, kDm};
  const Envelope e = c.env();
  double diss = drive<Variant::Elastic>(c, 10 * e.u_un, 10 * e.u_us, 100);
  EXPECT_NEAR(c.s.Fn, c.kn() * 10 * e.u_un, 1e-12 * c.s.Fn);
  EXPECT_NEAR(c.s.Fs, c.ks() * 10 * e.u_us, 1e-12 * c.s.Fs);
  diss += drive<Variant::Elastic>(c, -20 * e.u_un, 0.0, 100);  // deep compression: no cap
  EXPECT_NEAR(c.s.Fn, -c.kn() * 10 * e.u_un, 1e-12 * std::abs(c.s.Fn));
  EXPECT_EQ(diss, 0.0);
  EXPECT_EQ(c.s.crack, 0);
  EXPECT_NEAR(c.s.un_max, 10 * e.u_un, 1e-12 * e.u_un);
}

TEST(ContactLaw, FrictionalVariantCompressionOnlyNoCohesion) {
  Contact c{mortar(), kAm, kDm};
  const double kn = c.kn(), ks = c.ks(), mu = c.p.mu;
  step<Variant::Frictional>(c, 1e-6, 1e-6);  // opening: nothing, not even cohesion
  EXPECT_EQ(c.s.Fn, 0.0);
  EXPECT_EQ(c.s.Fs, 0.0);
  const double N = 10.0;
  step<Variant::Frictional>(c, -N / kn, 0.0);  // incremental: compression from here on
  EXPECT_NEAR(c.s.Fn, -N, 1e-12 * N);
  // Slide by s_tot: stick for μN/k_s, then slide; dissipation = μN (s_tot − μN/k_s).
  const double stick = mu * N / ks, s_tot = 10 * stick, h = s_tot / 1000.3;
  const double us0 = c.s.us;
  double diss = 0;
  for (int i = 0; i < 1000; ++i) diss += step<Variant::Frictional>(c, 0.0, h);
  EXPECT_NEAR(c.s.Fs, mu * N, 1e-12 * N);
  const double slid = c.s.us - us0 - stick;
  EXPECT_NEAR(diss, mu * N * slid, ks * h * h / 8 + 1e-12 * mu * N * slid);
  EXPECT_EQ(c.s.crack, 0);
  step<Variant::Frictional>(c, 2 * N / kn, 0.0);  // lift off
  EXPECT_EQ(c.s.Fn, 0.0);
  EXPECT_EQ(c.s.Fs, 0.0);
  EXPECT_FALSE(std::signbit(c.s.Fs));  // +0.0, not −0.0: bitwise state hashes stay clean
}

TEST(ContactLaw, StiffnessBoundsClosedForm) {
  const double kn = 3.0e7, ks = 0.2 * kn, dA = 2e-3, dB = 5e-3;
  const StiffnessBounds b = contact_stiffness_bounds(kn, ks, dA, dB);
  EXPECT_DOUBLE_EQ(b.kt, 2 * (kn + ks));
  EXPECT_DOUBLE_EQ(b.ktheta_A, ks * dA * (dA + dB));
  EXPECT_DOUBLE_EQ(b.ktheta_B, ks * dB * (dA + dB));
  static_assert(contact_stiffness_bounds(1, 1, 1, 1).kt == 4.0);
}

}  // namespace
