// Bar–particle interface kernel (docs/model.md §4.3, §4.5): Hermite shape functions, rigid
// motion without force, exact action–reaction between particle and nodes, axial bond
// plateau, stiffness bounds against the kernel's own stiffness matrix.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "kernels/bar_interface.hpp"
#include "kernels/frame_element.hpp"

namespace pm2d {
namespace {

constexpr Real kPi = 3.14159265358979323846;
// Steel connector (docs/model.md §4.1): 2 bars Ø12 mm, element length 0.40 m / 20; SB bond.
const FrameSection kSec = make_bar_section(200e9, 590e6, 2, 0.012);
constexpr Real kLe = 0.02, kK = 1000, kTau = 2.0e6, kR = 0.004;

BarInterfaceParams params(Real K = kK, Real R = kR) {
  return make_bar_interface_params(kSec.E * kSec.A, kSec.E * kSec.I, kLe, K, kTau, kSec.d,
                                   kSec.n_bars, R);
}

V2 rotate(V2 r, Real a) {
  return {std::cos(a) * r.x - std::sin(a) * r.y, std::sin(a) * r.x + std::cos(a) * r.y};
}

TEST(HermiteShape, PartitionRigidMotionAndDerivatives) {
  const Real L = 0.37;
  for (int k = 0; k <= 20; ++k) {
    const Real xi = k / 20.0, s = xi * L;
    const HermiteShape h = hermite_shape(xi, L);
    EXPECT_NEAR(h.N1 + h.N4, 1.0, 1e-15);
    EXPECT_NEAR(h.N2 + h.N5, 1.0, 1e-15);
    EXPECT_NEAR(h.dN1 + h.dN4, 0.0, 1e-14);
    EXPECT_NEAR(h.dN2 + h.dN5, 0.0, 1e-13);
    // Rigid transverse field v(s) = a + Ω s with nodal values (a, Ω), (a + Ω L, Ω).
    const Real a = 0.3, W = -1.7;
    const Real v = h.N2 * a + h.N5 * (a + W * L) + (h.N3 + h.N6) * W;
    const Real dv = h.dN2 * a + h.dN5 * (a + W * L) + (h.dN3 + h.dN6) * W;
    EXPECT_NEAR(v, a + W * s, 1e-14);
    EXPECT_NEAR(dv, W, 1e-13);
    // Derivatives along s against central differences of the functions.
    const Real e = 1e-6;
    const HermiteShape hp = hermite_shape(xi + e, L), hm = hermite_shape(xi - e, L);
    const Real ds = 2 * e * L;
    EXPECT_NEAR(h.dN1, (hp.N1 - hm.N1) / ds, 1e-6);
    EXPECT_NEAR(h.dN2, (hp.N2 - hm.N2) / ds, 1e-6);
    EXPECT_NEAR(h.dN3, (hp.N3 - hm.N3) / ds, 1e-6);
    EXPECT_NEAR(h.dN4, (hp.N4 - hm.N4) / ds, 1e-6);
    EXPECT_NEAR(h.dN5, (hp.N5 - hm.N5) / ds, 1e-6);
    EXPECT_NEAR(h.dN6, (hp.N6 - hm.N6) / ds, 1e-6);
  }
  // Hermite interpolation: nodal values and slopes.
  const HermiteShape h0 = hermite_shape(0, L), h1 = hermite_shape(1, L);
  EXPECT_DOUBLE_EQ(h0.N2, 1);
  EXPECT_DOUBLE_EQ(h0.N3, 0);
  EXPECT_DOUBLE_EQ(h0.dN3, 1);
  EXPECT_DOUBLE_EQ(h1.N5, 1);
  EXPECT_DOUBLE_EQ(h1.N6, 0);
  EXPECT_DOUBLE_EQ(h1.dN6, 1);
  EXPECT_DOUBLE_EQ(h0.dN2, 0);
  EXPECT_DOUBLE_EQ(h1.dN5, 0);
}

// A configuration: element at angle beta from x_i, particle at ξ with normal offset h.
struct Config {
  BodyState ni, nj, p;
};
Config make_config(V2 xi, Real beta, Real L, Real xi_p, Real h) {
  const V2 t{std::cos(beta), std::sin(beta)};
  Config c;
  c.ni.x = xi;
  c.nj.x = xi + L * t;
  c.p.x = xi + (xi_p * L) * t + h * perp(t);
  return c;
}
// Rigid velocity field: translation V plus spin W about the point o.
void set_rigid_velocity(Config& c, V2 V, Real W, V2 o) {
  for (BodyState* b : {&c.ni, &c.nj, &c.p}) {
    b->v = V + cross(W, b->x - o);
    b->w = W;
  }
}

TEST(BarInterface, RigidMotionGivesNoForce) {
  const BarInterfaceParams prm = params();
  for (const Real beta : {0.0, 0.8, -2.4}) {
    for (const Real xi_p : {0.0, 0.3, 0.77, 1.0}) {
      Config c = make_config({0.12, -0.4}, beta, kLe, xi_p, 0.006);
      set_rigid_velocity(c, {1.3e-6, -0.4e-6}, 2.1e-5, {0.5, 0.2});
      BarInterfaceHistory h;
      const BarInterfaceForces f = bar_interface_step(prm, c.ni, c.nj, c.p, 1.0, h);
      // Scale: the force a relative slip of the same size as the motion would give.
      const Real scale = prm.k_a * 1e-6;
      EXPECT_LT(std::fabs(h.F_a) / scale, 1e-9) << beta << " " << xi_p;
      EXPECT_LT(std::fabs(h.F_t) / scale, 1e-9) << beta << " " << xi_p;
      EXPECT_LT(std::fabs(h.M) / (prm.k_r * 2.1e-5), 1e-9) << beta << " " << xi_p;
      EXPECT_LT(norm(f.f_p) / scale, 1e-9);
    }
  }
  // A finite rigid rotation (1 rad in 1000 steps) of a preloaded link: the springs keep
  // their chord-frame values and the force on the particle turns with the bar. Tolerance
  // 1e-6 relative: each step adds round-off k ε |v| Δt with the SB springs (k_t ≈ 6e14
  // N/m, |v| ≈ 7e-5 m/step), measured ~1e-8 after 1000 steps.
  Config c = make_config({0.0, 0.0}, 0.2, kLe, 0.4, -0.005);
  BarInterfaceHistory h{150.0, -80.0, 0.3};
  const BarInterfaceHistory h0 = h;
  const V2 o{0.07, 0.01};
  const Real dt = 1.0, W = 1e-3;
  V2 F0{};
  for (int step = 0; step <= 1000; ++step) {
    set_rigid_velocity(c, {0, 0}, W, o);
    const BarInterfaceForces f = bar_interface_step(params(), c.ni, c.nj, c.p, dt, h);
    if (step == 0) F0 = f.f_p;
    if (step == 1000) {
      const V2 Fr = rotate(F0, 1.0);
      EXPECT_NEAR(f.f_p.x, Fr.x, 1e-6 * norm(F0));
      EXPECT_NEAR(f.f_p.y, Fr.y, 1e-6 * norm(F0));
    }
    // Exact rigid update of the positions by W dt about o.
    for (BodyState* b : {&c.ni, &c.nj, &c.p}) b->x = o + rotate(b->x - o, W * dt);
  }
  EXPECT_NEAR(h.F_a, h0.F_a, 1e-6 * std::fabs(h0.F_a));
  EXPECT_NEAR(h.F_t, h0.F_t, 1e-6 * std::fabs(h0.F_t));
  EXPECT_NEAR(h.M, h0.M, 1e-6 * std::fabs(h0.M));
}

// Action–reaction: for arbitrary states and histories the loads on particle and nodes sum
// to zero and so do their moments about any point (the exact-balance argument in the
// kernel header: Σ N = 1 and the Hermite moment identities). Includes projections at and
// beyond the element ends (clamped ξ).
TEST(BarInterface, ParticleAndNodeLoadsBalance) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<Real> U(-1, 1);
  const BarInterfaceParams prm = params();
  Real worst_f = 0, worst_m = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Real xi_p = 0.5 + 0.7 * U(rng);  // some outside [0, 1]
    Config c = make_config({U(rng), U(rng)}, kPi * U(rng), kLe * (1 + 0.01 * U(rng)), xi_p,
                           0.01 * U(rng));
    for (BodyState* b : {&c.ni, &c.nj, &c.p}) {
      b->v = 1e-7 * V2{U(rng), U(rng)};
      b->w = 1e-5 * U(rng);
    }
    BarInterfaceHistory h{2000 * U(rng), 1000 * U(rng), 5 * U(rng)};
    const BarInterfaceForces f = bar_interface_step(prm, c.ni, c.nj, c.p, 1.0, h);
    const Real Fs = norm(f.f_p) + std::fabs(h.M) / kLe;  // force scale
    const V2 sf = f.f_p + f.f_i + f.f_j;
    for (const V2 o : {V2{0, 0}, V2{3.0, -2.0}, c.p.x}) {
      const Real sm = cross(c.p.x - o, f.f_p) + f.m_p + cross(c.ni.x - o, f.f_i) + f.m_i +
                      cross(c.nj.x - o, f.f_j) + f.m_j;
      const Real lever = norm(c.p.x - o) + kLe;
      worst_m = std::fmax(worst_m, std::fabs(sm) / (Fs * lever));
    }
    worst_f = std::fmax(worst_f, norm(sf) / Fs);
  }
  std::printf("balance: worst |sum F|/F %.2e, worst |sum M|/(F lever) %.2e\n", worst_f,
              worst_m);
  EXPECT_LT(worst_f, 1e-13);
  EXPECT_LT(worst_m, 1e-12);
}

// Axial bond (docs/model.md §4.3): F_a grows by k_a Δx_a up to τ_b π d n 2R, then stays there;
// reversing the slip unloads elastically; the transverse spring is not capped.
TEST(BarInterface, AxialBondPlateau) {
  const BarInterfaceParams prm = params();
  const Real Fmax = kTau * kPi * kSec.d * kSec.n_bars * 2 * kR;
  EXPECT_DOUBLE_EQ(prm.Fa_max, Fmax);
  Config c = make_config({0, 0}, 0.5, kLe, 0.5, 0.003);
  const V2 t{std::cos(0.5), std::sin(0.5)};
  const Real slip = 1e-10;  // per step, bar minus particle along the axis
  c.ni.v = c.nj.v = slip * t;
  BarInterfaceHistory h;
  const int n_el = static_cast<int>(std::ceil(Fmax / (prm.k_a * slip)));
  Real prev = 0;
  for (int step = 0; step < 3 * n_el; ++step) {
    bar_interface_step(prm, c.ni, c.nj, c.p, 1.0, h);
    if (step < n_el - 1) {
      EXPECT_NEAR(h.F_a - prev, prm.k_a * slip, 1e-9 * prm.k_a * slip);
    }
    EXPECT_LE(h.F_a, Fmax);
    prev = h.F_a;
  }
  EXPECT_DOUBLE_EQ(h.F_a, Fmax);
  c.ni.v = c.nj.v = -slip * t;
  bar_interface_step(prm, c.ni, c.nj, c.p, 1.0, h);
  EXPECT_NEAR(h.F_a, Fmax - prm.k_a * slip, 1e-9 * Fmax);
  // Transverse: ten times F_a,max, still linear.
  BarInterfaceHistory ht;
  const Real slip_t = 10 * Fmax / prm.k_t;
  c.ni.v = c.nj.v = slip_t * perp(t);
  bar_interface_step(prm, c.ni, c.nj, c.p, 1.0, ht);
  EXPECT_NEAR(ht.F_t, 10 * Fmax, 1e-9 * ht.F_t);
  EXPECT_NEAR(ht.F_a, 0.0, 1e-12 * ht.F_t);  // round-off of the axial projection
}

// Stiffness matrix of the link from the kernel itself: column q = −(loads after a unit
// velocity of DOF q over a step dt), zero history, no cap. DOF order: particle (x, y, θ),
// node i (x, y, θ), node j (x, y, θ).
// Returns the kernel's loads at rest, for the ξ and x_CL it used.
BarInterfaceForces link_stiffness(const BarInterfaceParams& prm0, const Config& c0,
                                  Real K[9][9]) {
  BarInterfaceParams prm = prm0;
  prm.Fa_max = 1e300;
  for (int q = 0; q < 9; ++q) {
    Config c = c0;
    BodyState* b = q < 3 ? &c.p : (q < 6 ? &c.ni : &c.nj);
    const int dof = q % 3;
    (dof == 0 ? b->v.x : dof == 1 ? b->v.y : b->w) = 1.0;
    BarInterfaceHistory h;
    const BarInterfaceForces f = bar_interface_step(prm, c.ni, c.nj, c.p, 1.0, h);
    const Real col[9] = {f.f_p.x, f.f_p.y, f.m_p, f.f_i.x, f.f_i.y, f.m_i,
                         f.f_j.x, f.f_j.y, f.m_j};
    for (int r = 0; r < 9; ++r) K[r][q] = -col[r];
  }
  BarInterfaceHistory h;
  return bar_interface_step(prm, c0.ni, c0.nj, c0.p, 1.0, h);
}

Real scaled_lambda_max(const Real K[9][9], const Real D[9]) {
  Real x[9], y[9], lam = 0;
  for (int i = 0; i < 9; ++i) x[i] = 1.0 + 0.1 * i;
  for (int it = 0; it < 20000; ++it) {
    Real xy = 0, xx = 0, yy = 0;
    for (int i = 0; i < 9; ++i) {
      y[i] = 0;
      for (int j = 0; j < 9; ++j) y[i] += K[i][j] / std::sqrt(D[i] * D[j]) * x[j];
    }
    for (int i = 0; i < 9; ++i) xy += x[i] * y[i], xx += x[i] * x[i], yy += y[i] * y[i];
    lam = xy / xx;
    for (int i = 0; i < 9; ++i) x[i] = y[i] / std::sqrt(yy);
  }
  return lam;
}

// §4.5 bounds against the absolute row sums of that matrix, in the chord frame (for a bar
// along x, the chord frame is the global frame). Translation bounds are compared with the
// x row + y row (orientation-free form). Particle translation: §4.5 leaves out the
// coupling to the rotations (k_a d_B + k_t(|N3| + |N6|)), so it is compared with the
// translational columns; the full row is printed. Finally the bound matrix D must
// dominate K in the sense the explicit step needs: λ_max(D⁻¹K) ≤ 1.
TEST(BarInterface, StiffnessBoundsCoverRowSums) {
  Real worst_lam = 0, worst_excess = 0;
  for (const Real beta : {0.0, 0.6}) {
    for (const Real xi_p : {0.0, 0.25, 0.5, 0.9}) {
      for (const Real hoff : {0.0, 0.004, -0.012}) {
        const BarInterfaceParams prm = params();
        const Config c = make_config({0.1, 0.2}, beta, kLe, xi_p, hoff);
        Real Kg[9][9], K[9][9];
        const BarInterfaceForces at = link_stiffness(prm, c, Kg);
        // To the chord frame: rotate (x, y) pairs by −beta for rows and columns.
        const Real cs = std::cos(beta), sn = std::sin(beta);
        Real T[9][9] = {};
        for (int b = 0; b < 3; ++b) {
          T[3 * b][3 * b] = cs, T[3 * b][3 * b + 1] = sn;
          T[3 * b + 1][3 * b] = -sn, T[3 * b + 1][3 * b + 1] = cs;
          T[3 * b + 2][3 * b + 2] = 1;
        }
        for (int r = 0; r < 9; ++r)
          for (int q = 0; q < 9; ++q) {
            K[r][q] = 0;
            for (int a = 0; a < 9; ++a)
              for (int e = 0; e < 9; ++e) K[r][q] += T[r][a] * Kg[a][e] * T[q][e];
          }
        const BarInterfaceBounds bd = bar_interface_bounds(prm, at.xi, kLe, norm(c.p.x - at.x_cl));
        auto row = [&](int r, bool translations_only) {
          Real s = 0;
          for (int q = 0; q < 9; ++q)
            if (!translations_only || q % 3 != 2) s += std::fabs(K[r][q]);
          return s;
        };
        const Real tol = 1 + 1e-9;
        const Real p_t = row(0, true) + row(1, true), p_t_full = row(0, false) + row(1, false);
        EXPECT_LE(p_t, bd.kt_p * tol);
        EXPECT_NEAR(row(2, false), bd.kr_p, 1e-9 * bd.kr_p);  // exact in the chord frame
        EXPECT_LE(row(3, false) + row(4, false), bd.kt_i * tol);
        EXPECT_LE(row(5, false), bd.kr_i * tol);
        EXPECT_LE(row(6, false) + row(7, false), bd.kt_j * tol);
        EXPECT_LE(row(8, false), bd.kr_j * tol);
        Real D[9] = {bd.kt_p, bd.kt_p, bd.kr_p, bd.kt_i, bd.kt_i,
                     bd.kr_i, bd.kt_j, bd.kt_j, bd.kr_j};
        // A bound vanishes where the shape functions do (node j at ξ = 0): that DOF's row
        // and column are then zero, and any positive scale leaves λ unchanged.
        for (int r = 0; r < 9; ++r)
          if (D[r] == 0) {
            EXPECT_EQ(row(r, false), 0.0) << r;
            D[r] = 1;
          }
        const Real lam = scaled_lambda_max(Kg, D);
        worst_lam = std::fmax(worst_lam, lam);
        worst_excess = std::fmax(worst_excess, p_t_full / bd.kt_p - 1);
        EXPECT_LE(lam, 1 + 1e-6);
      }
    }
  }
  std::printf("interface bounds: worst lambda_max(D^-1 K) %.4f; particle translation: full "
              "row incl. rotation coupling exceeds 2(k_a + k_t) by at most %.2f%%\n",
              worst_lam, 100 * worst_excess);
}

}  // namespace
}  // namespace pm2d
