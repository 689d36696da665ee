// Corotational frame element and frame module (docs/model.md §4.1, §4.5, §1): closed forms
// solved by dynamic relaxation (damped leap-frog with density-scaled masses), patch tests
// of one element, axial yield plateau and a plastic hinge. The bars are stepped by the
// production path: the bars module's bounds, masses, force and integration hooks
// (FrameModule::standalone on a World without particles), so these closed forms test the
// integrator a run uses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "frame/frame_store.hpp"
#include "modules/bars/bars_module.hpp"
#include "scene/world.hpp"
#include "kernels/frame_element.hpp"

namespace pm2d {
namespace {

// Steel connector of docs/model.md §4.1: E = 200 GPa, σ_y = 590 MPa, 2 bars Ø12 mm,
// bar length 0.40 m in 20 elements.
constexpr Real kE = 200e9, kSy = 590e6, kD = 0.012, kN = 2, kL = 0.40;
constexpr Real kPi = 3.14159265358979323846;

FrameSection steel() { return make_bar_section(kE, kSy, kN, kD); }

/// One bar of N_EL elements from (0, y) to (L, y), as the bars module of a run.
FrameModule bar_module(Real y, Index n_el) {
  FrameStore s;
  const Index sec = s.add_section(steel());
  frame_build_straight_bar(s, 0.0, kL, y, sec, n_el);
  return FrameModule::standalone(std::move(s));
}

/// Density scaling with Δt = 1 and safety 0.5 (the solver's defaults), local damping 0.7.
constexpr Real kDt = 1.0, kSafety = 0.5, kDamping = 0.7;

struct Cantilever {
  World w;  // no particles, no walls: the bar alone
  FrameModule m;
  FrameStore& s;
  Index tip = 0;
  explicit Cantilever(Index n_el = 20) : m(bar_module(0.1, n_el)), s(m.frame) {
    m.add_stiffness_bounds(w);
    m.set_masses(w, kDt, kSafety, MassMode::DensityScaling);
    s.nodes.fix[0] = kFixAll;
    tip = s.nodes.size() - 1;
  }
  void forces() { m.forces_omp(w); }  // the node sums are assigned (no links), then the elements add
  void integrate() { m.integrate_omp(w, kDamping, kDt); }
};

// Dynamic relaxation: per step element forces → external load → (check) → leap-frog.
// Stops when the largest unbalanced force is below ftol and moment below mtol.
template <class Load>
long relax(Cantilever& c, Load&& load, Real ftol, Real mtol, long max_steps,
           long min_steps = 0) {
  for (long step = 0; step < max_steps; ++step) {
    c.forces();
    load(c.s, step);
    const FrameResidual r = frame_max_unbalanced(c.s);
    if (step >= min_steps && r.force < ftol && r.moment < mtol) return step;
    c.integrate();
  }
  return -1;
}

TEST(FrameSection, ClosedForms) {
  const FrameSection sec = steel();
  EXPECT_DOUBLE_EQ(sec.A, kN * kPi * kD * kD / 4);
  EXPECT_DOUBLE_EQ(sec.I, kN * kPi * std::pow(kD, 4) / 64);
  EXPECT_DOUBLE_EQ(sec.N_y, kSy * sec.A);
  EXPECT_DOUBLE_EQ(sec.M_p, kSy * kN * std::pow(kD, 3) / 6);
}

// Cantilever, tip load P: δ = PL³/3EI, φ = PL²/2EI. P = 10 N gives PL²/EI ≈ 4e-3 rad, so
// the geometric nonlinearity (relative O((PL²/EI)²) ≈ 1e-5 with a small coefficient) is
// negligible; Hermite elements are nodally exact for a point load, so the only other error
// is the relaxation residual, stopped at 1e-6 P (the round-off floor of the nodal forces
// is ~2e-8 P: EA/L_e × ulp of the coordinates). Tolerance 1e-4 relative: ≥ 10× above both.
TEST(Frame, CantileverTipLoadDynamicRelaxation) {
  Cantilever c;
  const FrameSection sec = steel();
  const Real P = 10.0, EI = sec.E * sec.I;
  const long steps = relax(
      c, [&](FrameStore& s, long) { s.nodes.fy[c.tip] -= P; }, 1e-6 * P, 1e-6 * P * kL,
      2000000);
  ASSERT_GE(steps, 0) << "dynamic relaxation did not converge";
  const Real delta = c.s.nodes.y[0] - c.s.nodes.y[c.tip];
  const Real phi = -c.s.nodes.th[c.tip];
  const Real delta_ref = P * kL * kL * kL / (3 * EI);
  const Real phi_ref = P * kL * kL / (2 * EI);
  const Real e_d = std::fabs(delta / delta_ref - 1), e_p = std::fabs(phi / phi_ref - 1);
  std::printf("cantilever: %ld steps, delta %.9e (ref %.9e, rel err %.2e), phi %.9e (ref "
              "%.9e, rel err %.2e)\n",
              steps, delta, delta_ref, e_d, phi, phi_ref, e_p);
  EXPECT_LT(e_d, 1e-4);
  EXPECT_LT(e_p, 1e-4);
  // Fixed-end reaction: moment P L, shear P (element 0 end i).
  EXPECT_NEAR(c.s.elements.hist[0].M_i, P * kL, 1e-4 * P * kL);
  // The element history stayed elastic.
  for (const auto& h : c.s.elements.hist) {
    EXPECT_EQ(h.e_p, 0.0);
    EXPECT_EQ(h.thp_i, 0.0);
    EXPECT_EQ(h.thp_j, 0.0);
  }
}

// One element: stress-free geometry, then rigid translation and large rigid rotations
// (beyond π, so the wrap is exercised) must give zero force; a deformed element turned
// rigidly must keep its local forces (corotational objectivity) and its node forces
// must turn with it; forces and moments always balance.
TEST(FrameElement, RigidMotionAndObjectivity) {
  const FrameSection sec = steel();
  const Real L0 = kL / 20, beta0 = 0.3;
  const V2 xi0{0.05, -0.02}, xj0 = xi0 + L0 * V2{std::cos(beta0), std::sin(beta0)};
  const Real scaleF = sec.E * sec.A;  // force scale for the zero checks
  auto rot = [](V2 p, V2 c, Real a) {
    const V2 r = p - c;
    return c + V2{std::cos(a) * r.x - std::sin(a) * r.y, std::sin(a) * r.x + std::cos(a) * r.y};
  };
  for (const Real a : {0.0, 0.7, -2.0, 3.1, 4.0, -7.5}) {
    FrameElementHistory h;
    const V2 c{0.3, 0.9}, shift{1.5, -0.25};
    const V2 xi = rot(xi0, c, a) + shift, xj = rot(xj0, c, a) + shift;
    const FrameNodeForces f = frame_element_forces(sec, L0, beta0, xi, a, xj, a, h);
    EXPECT_LT(norm(f.f_i) / scaleF, 1e-12) << a;
    EXPECT_LT(norm(f.f_j) / scaleF, 1e-12) << a;
    EXPECT_LT(std::fabs(f.m_i) / (scaleF * L0), 1e-12) << a;
    EXPECT_LT(std::fabs(f.m_j) / (scaleF * L0), 1e-12) << a;
  }
  // Deformed state: stretched by 1e-5 L0, ends rotated (elastic), then turned rigidly.
  const V2 t0{std::cos(beta0), std::sin(beta0)};
  const V2 xjd = xi0 + (L0 * (1 + 1e-5)) * t0;
  FrameElementHistory h0;
  const FrameNodeForces f0 = frame_element_forces(sec, L0, beta0, xi0, 2e-3, xjd, -5e-4, h0);
  EXPECT_NEAR(h0.N, sec.E * sec.A * 1e-5, 1e-9 * sec.E * sec.A * 1e-5);
  const Real k = 2 * sec.E * sec.I / L0;
  EXPECT_NEAR(h0.M_i, k * (2 * 2e-3 - 5e-4), 1e-9 * k * 3e-3);
  EXPECT_NEAR(h0.M_j, k * (2e-3 - 2 * 5e-4), 1e-9 * k * 3e-3);
  for (const Real a : {1.0, -2.5, 3.5}) {
    FrameElementHistory h;
    const V2 c{-0.2, 0.4};
    const FrameNodeForces f = frame_element_forces(sec, L0, beta0, rot(xi0, c, a), 2e-3 + a,
                                                   rot(xjd, c, a), -5e-4 + a, h);
    // Local forces unchanged. Tolerance: the chord is a difference of coordinates ~0.5 m
    // for a length of 0.02 m, so relative round-off in the 1e-5 strain is ~1e-9.
    EXPECT_NEAR(h.N, h0.N, 1e-6 * std::fabs(h0.N));
    EXPECT_NEAR(h.M_i, h0.M_i, 1e-9 * std::fabs(h0.M_i));
    EXPECT_NEAR(h.M_j, h0.M_j, 1e-9 * std::fabs(h0.M_j));
    const V2 fi_rot = rot(f0.f_i, {0, 0}, a);
    EXPECT_NEAR(f.f_i.x, fi_rot.x, 1e-6 * norm(f0.f_i));
    EXPECT_NEAR(f.f_i.y, fi_rot.y, 1e-6 * norm(f0.f_i));
    EXPECT_NEAR(f.m_i, f0.m_i, 1e-9 * std::fabs(f0.m_i));
    // Balance: Σf = 0, moment about an arbitrary point o = 0.
    const V2 o{3.0, -1.0};
    const V2 sf = f.f_i + f.f_j;
    const Real sm = cross(rot(xi0, c, a) - o, f.f_i) + cross(rot(xjd, c, a) - o, f.f_j) +
                    f.m_i + f.m_j;
    EXPECT_LT(norm(sf), 1e-12 * norm(f.f_i));
    EXPECT_LT(std::fabs(sm), 1e-9 * (std::fabs(f.m_i) + norm(f.f_i) * 3.0));
  }
}

// Moment return map of one element (chord fixed along x, so θ̄ = θ): elastic inside the
// box; once end i hinges at M_p, end j sees the condensed stiffness 3EI/L0 (a pinned-fixed
// beam), not 4EI/L0 as independent clamping of the two ends would give; unloading is
// elastic with the full stiffness; with both ends hinged M = (±M_p, ±M_p). In every state
// M = K(θ̄ − θ_p) holds (the plastic rotations are the history).
TEST(FrameElement, PlasticMomentReturnMap) {
  const FrameSection sec = steel();
  const Real L0 = kL / 20, EI = sec.E * sec.I, Mp = sec.M_p, k = 2 * EI / L0;
  const V2 xi{0, 0}, xj{L0, 0};
  FrameElementHistory h;
  auto at = [&](Real ti, Real tj) {
    frame_element_forces(sec, L0, 0.0, xi, ti, xj, tj, h);
    EXPECT_NEAR(h.M_i, k * (2 * (ti - h.thp_i) + (tj - h.thp_j)), 1e-9 * Mp);
    EXPECT_NEAR(h.M_j, k * ((ti - h.thp_i) + 2 * (tj - h.thp_j)), 1e-9 * Mp);
  };
  const Real ty = Mp / (2 * k);  // θ_i that yields end i with θ_j = 0
  at(0.5 * ty, 0);
  EXPECT_EQ(h.thp_i, 0.0);
  EXPECT_NEAR(h.M_i, 0.5 * Mp, 1e-12 * Mp);
  at(3 * ty, 0);  // hinge at i
  EXPECT_DOUBLE_EQ(h.M_i, Mp);
  EXPECT_NEAR(h.M_j, 0.5 * Mp, 1e-12 * Mp);
  EXPECT_NEAR(h.thp_i, 2 * ty, 1e-12 * ty);
  EXPECT_EQ(h.thp_j, 0.0);
  const Real Mj0 = h.M_j, dj = 0.1 * ty;
  at(3 * ty, dj);  // end j loaded through the hinge: 3EI/L0
  EXPECT_DOUBLE_EQ(h.M_i, Mp);
  EXPECT_NEAR(h.M_j - Mj0, 3 * EI / L0 * dj, 1e-9 * 3 * EI / L0 * dj);
  const Real Mi1 = h.M_i, Mj1 = h.M_j;
  at(3 * ty - dj, dj);  // unload end i: elastic, full stiffness
  EXPECT_NEAR(h.M_i - Mi1, -2 * k * dj, 1e-9 * 2 * k * dj);
  EXPECT_NEAR(h.M_j - Mj1, -k * dj, 1e-9 * k * dj);
  at(3 * ty, -10 * ty);  // reverse bending of end j beyond yield: two hinges
  EXPECT_DOUBLE_EQ(std::fabs(h.M_j), Mp);
  EXPECT_LT(h.M_j, 0.0);
  EXPECT_LE(std::fabs(h.M_i), Mp);
  at(20 * ty, 20 * ty);  // double curvature-free rotation: both ends at +M_p
  EXPECT_DOUBLE_EQ(h.M_i, Mp);
  EXPECT_DOUBLE_EQ(h.M_j, Mp);
}

// Largest eigenvalue of the symmetric PSD matrix D^{-1/2} K D^{-1/2} (power iteration; the
// matrices here are 6×6 with well separated top eigenvalues).
template <int n>
Real scaled_lambda_max(const Real (&K)[n][n], const Real (&D)[n]) {
  Real x[n], y[n];
  for (int i = 0; i < n; ++i) x[i] = 1.0 + 0.1 * i;
  Real lam = 0;
  for (int it = 0; it < 20000; ++it) {
    Real nrm = 0;
    for (int i = 0; i < n; ++i) {
      y[i] = 0;
      for (int j = 0; j < n; ++j) y[i] += K[i][j] / std::sqrt(D[i] * D[j]) * x[j];
    }
    Real xy = 0, xx = 0;
    for (int i = 0; i < n; ++i) xy += x[i] * y[i], xx += x[i] * x[i], nrm += y[i] * y[i];
    lam = xy / xx;
    nrm = std::sqrt(nrm);
    for (int i = 0; i < n; ++i) x[i] = y[i] / nrm;
  }
  return lam;
}

// Element stiffness bounds of §4.5 against the tangent stiffness K, obtained by central
// differences of frame_element_forces about the stress-free state. For an element along
// x the bound is exactly the absolute row sum (axial + transverse rows). For an inclined
// element the GLOBAL-frame row sums exceed the bound (up to √2: rotating rows and columns
// mixes axial and transverse entries), but the bound still holds in the sense that matters
// for the explicit step: per node D = diag(k_t, k_t, k_r) is rotation invariant and
// dominates the chord-frame rows, so K ≤ D (PSD), i.e. λ_max(D⁻¹K) ≤ 1 for any orientation.
TEST(FrameElement, StiffnessBoundsCoverRowSums) {
  const FrameSection sec = steel();
  const Real L0 = kL / 20;
  const FrameElementBounds b = frame_element_bounds(sec, L0);
  for (const Real beta0 : {0.0, 0.4, 1.3}) {
    const Real c = std::cos(beta0), sn = std::sin(beta0);
    const V2 xi{0, 0}, xj = L0 * V2{c, sn};
    Real K[6][6];
    for (int col = 0; col < 6; ++col) {
      const Real hstep = 1e-9;
      Real fp[6], fm[6];
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        Real q[6] = {0, 0, 0, 0, 0, 0};
        q[col] = sgn * hstep;
        FrameElementHistory h;
        const FrameNodeForces f = frame_element_forces(
            sec, L0, beta0, xi + V2{q[0], q[1]}, q[2], xj + V2{q[3], q[4]}, q[5], h);
        Real* out = sgn > 0 ? fp : fm;
        out[0] = f.f_i.x, out[1] = f.f_i.y, out[2] = f.m_i;
        out[3] = f.f_j.x, out[4] = f.f_j.y, out[5] = f.m_j;
      }
      for (int r = 0; r < 6; ++r) K[r][col] = -(fp[r] - fm[r]) / (2 * hstep);
    }
    // Chord frame: K_loc = T K Tᵀ with T rotating (x, y) of each node to (t, n).
    Real T[6][6] = {};
    for (int nd = 0; nd < 2; ++nd) {
      T[3 * nd][3 * nd] = c, T[3 * nd][3 * nd + 1] = sn;
      T[3 * nd + 1][3 * nd] = -sn, T[3 * nd + 1][3 * nd + 1] = c;
      T[3 * nd + 2][3 * nd + 2] = 1;
    }
    Real Kl[6][6];
    for (int r = 0; r < 6; ++r)
      for (int q = 0; q < 6; ++q) {
        Kl[r][q] = 0;
        for (int a = 0; a < 6; ++a)
          for (int bb = 0; bb < 6; ++bb) Kl[r][q] += T[r][a] * K[a][bb] * T[q][bb];
      }
    for (int node = 0; node < 2; ++node) {
      Real row_t = 0, row_r = 0, g_t = 0;
      for (int q = 0; q < 6; ++q) {
        row_t += std::fabs(Kl[3 * node][q]) + std::fabs(Kl[3 * node + 1][q]);
        row_r += std::fabs(Kl[3 * node + 2][q]);
        g_t = std::fmax(g_t, std::fabs(K[3 * node][q]));
      }
      // Chord frame: the bound is the row sum (equal up to the finite-difference error).
      EXPECT_NEAR(row_t, b.k_t, 1e-5 * b.k_t) << beta0;
      EXPECT_NEAR(row_r, b.k_r, 1e-5 * b.k_r) << beta0;
    }
    const Real D[6] = {b.k_t, b.k_t, b.k_r, b.k_t, b.k_t, b.k_r};
    const Real lam = scaled_lambda_max(K, D);
    std::printf("element bounds, beta0 %.2f: lambda_max(D^-1 K) = %.4f\n", beta0, lam);
    EXPECT_LE(lam, 1 + 1e-6) << beta0;
  }
}

// Axial bar fixed at x = 0, tip force N = N_y/2: δ = N L / EA. Then displacement control
// beyond yield: every element's N sits on the plateau N_y = σ_y A, the tip reaction is N_y,
// and unloading by Δ is elastic: N = N_y − EA Δ / L.
TEST(Frame, AxialBarElasticAndYieldPlateau) {
  Cantilever c;
  const FrameSection sec = steel();
  const Real EA = sec.E * sec.A, Ny = sec.N_y;
  const Real N = 0.5 * Ny;
  long steps = relax(
      c, [&](FrameStore& s, long) { s.nodes.fx[c.tip] += N; }, 1e-10 * N, 1e-10 * N * kL,
      2000000);
  ASSERT_GE(steps, 0);
  const Real delta = c.s.nodes.x[c.tip] - kL;
  const Real e_ax = std::fabs(delta / (N * kL / EA) - 1);
  std::printf("axial: %ld steps, delta %.9e ref %.9e rel err %.2e\n", steps, delta,
              N * kL / EA, e_ax);
  EXPECT_LT(e_ax, 1e-6);

  // Displacement control: the tip u is prescribed, moving at a constant rate to 3 δ_y.
  const Real dy = Ny * kL / EA;
  c.s.nodes.fix[c.tip] |= kFixU;
  const long ramp = 20000;
  c.s.nodes.vx[c.tip] = (3 * dy - delta) / ramp;
  Real max_N = 0;
  for (long k = 0; k < ramp; ++k) {
    c.forces();
    for (const auto& h : c.s.elements.hist) max_N = std::fmax(max_N, h.N);
    c.integrate();
  }
  c.s.nodes.vx[c.tip] = 0;
  steps = relax(c, [](FrameStore&, long) {}, 1e-10 * Ny, 1e-10 * Ny * kL, 2000000);
  ASSERT_GE(steps, 0);
  EXPECT_LE(max_N, Ny * (1 + 1e-14));
  Real ep_sum = 0;
  for (const auto& h : c.s.elements.hist) {
    EXPECT_NEAR(h.N, Ny, 1e-9 * Ny);
    ep_sum += h.e_p;
  }
  // Reaction at the prescribed tip: the element pulls it back with N_y.
  EXPECT_NEAR(-c.s.nodes.fx[c.tip], Ny, 1e-9 * Ny);
  // Plastic elongation is the imposed elongation minus the elastic one (compatibility).
  const Real elong = c.s.nodes.x[c.tip] - kL;
  EXPECT_NEAR(ep_sum, elong - dy, 1e-6 * dy);

  // Elastic unloading by δ_y/2.
  // Every node is shifted back in proportion to its position, so that no single element
  // is compressed into yield by the jump.
  const Real x_tip = c.s.nodes.x[c.tip];
  for (Index k = 1; k <= c.tip; ++k) c.s.nodes.x[k] -= 0.5 * dy * c.s.nodes.x[k] / x_tip;
  steps = relax(c, [](FrameStore&, long) {}, 1e-10 * Ny, 1e-10 * Ny * kL, 2000000);
  ASSERT_GE(steps, 0);
  for (const auto& h : c.s.elements.hist) EXPECT_NEAR(h.N, 0.5 * Ny, 1e-8 * Ny);
}

// Plastic hinge (docs/model.md §4.1, M_p = σ_y n d³/6). Tip load ramped to P = 1.02 M_p/L > the
// small-deflection plastic limit M_p/L. The fixed-end moment rises elastically and then
// sits on M_p (never above); a hinge forms in element 0 at the support only (the moment
// one element further is ≈ (1 − L_e/L) P L < M_p) and the bar turns about it until, by
// global moment equilibrium of the (vertical) load, the tip's horizontal lever arm is
// M_p / P: this large-rotation equilibrium exists only because the element is
// corotational.
TEST(Frame, PlasticHingeUnderTipLoadAboveLimit) {
  Cantilever c;
  const FrameSection sec = steel();
  const Real Mp = sec.M_p;
  const Real P = 1.02 * Mp / kL;
  const long ramp = 400000;
  Real max_M = 0, M_at_half = 0;
  const long steps = relax(
      c,
      [&](FrameStore& s, long step) {
        const Real f = step < ramp ? static_cast<Real>(step) / ramp : 1.0;
        s.nodes.fy[c.tip] -= f * P;
        max_M = std::fmax(max_M, std::fabs(s.elements.hist[0].M_i));
        if (step == ramp / 2) M_at_half = s.elements.hist[0].M_i;
      },
      1e-6 * P, 1e-6 * P * kL, 20000000, ramp);
  ASSERT_GE(steps, ramp) << "did not converge";
  const auto& h0 = c.s.elements.hist[0];
  const Real arm = c.s.nodes.x[c.tip] - c.s.nodes.x[0];
  std::printf("hinge: %ld steps, M_fixed/Mp %.12f, max %.15f, arm %.9f ref %.9f (rel %.2e), "
              "tip rotation %.4f rad, thp %.4e, M(half ramp)/(PL/2) %.6f\n",
              steps, h0.M_i / Mp, max_M / Mp, arm, Mp / P, std::fabs(arm * P / Mp - 1),
              c.s.nodes.th[c.tip], h0.thp_i, M_at_half / (0.5 * P * kL));
  EXPECT_LE(max_M, Mp * (1 + 1e-14));
  EXPECT_NEAR(h0.M_i, Mp, 1e-12 * Mp);
  EXPECT_GT(h0.thp_i, 0.0);  // the chord turned clockwise, so θ̄_i = −α > 0
  // Global equilibrium: the support moment M_p equals P times the tip's lever arm, up to
  // the moment of the remaining unbalanced nodal forces about the support (a-posteriori
  // bound from the actual residuals; the low post-yield stiffness makes a fixed length
  // tolerance meaningless).
  Real bound = 0;
  for (Index k = 1; k < c.s.nodes.size(); ++k) {
    // fx, fy, mz still hold this step's sums including the load: the residuals.
    bound += std::fabs(c.s.nodes.x[k] - c.s.nodes.x[0]) * std::fabs(c.s.nodes.fy[k]) +
             std::fabs(c.s.nodes.y[k] - c.s.nodes.y[0]) * std::fabs(c.s.nodes.fx[k]) +
             std::fabs(c.s.nodes.mz[k]);
  }
  std::printf("hinge: |arm - Mp/P| = %.3e, residual bound %.3e\n", std::fabs(arm - Mp / P),
              bound / P);
  EXPECT_NEAR(arm, Mp / P, bound / P + 1e-12);
  EXPECT_LT(bound / P, 1e-4 * kL);
  // Only the support end has yielded.
  for (Index e = 1; e < c.s.elements.size(); ++e) {
    EXPECT_EQ(c.s.elements.hist[e].thp_i, 0.0) << e;
    EXPECT_EQ(c.s.elements.hist[e].thp_j, 0.0) << e;
  }
  // At half ramp the beam was still elastic with small deflection: M = (P/2) L.
  EXPECT_NEAR(M_at_half, 0.5 * P * kL, 2e-2 * P * kL);
}

// The two batches cover every element once and no batch has two elements on one node.
TEST(FrameStore, EvenOddBatchesAreConflictFree) {
  FrameStore s;
  const Index sec = s.add_section(steel());
  frame_build_straight_bar(s, 0.0, kL, 0.1, sec);
  frame_build_straight_bar(s, 0.0, kL, 0.5, sec, 7);
  const FrameBatches b = frame_element_batches(s);
  EXPECT_EQ(static_cast<Index>(b.even.size() + b.odd.size()), s.elements.size());
  std::vector<int> seen(s.elements.size(), 0);
  for (const auto* batch : {&b.even, &b.odd}) {
    std::vector<int> touched(s.nodes.size(), 0);
    for (const Index e : *batch) {
      ++seen[e];
      EXPECT_EQ(touched[s.elements.ni[e]]++, 0);
      EXPECT_EQ(touched[s.elements.nj[e]]++, 0);
    }
  }
  for (const int v : seen) EXPECT_EQ(v, 1);
  // Node masses follow the density-scaling rule m = k_t (Δt/2s)² = k_t for Δt = 1, s = 0.5
  // (the bars module's set_masses, as in a run).
  World w;
  FrameModule m = FrameModule::standalone(s);
  m.add_stiffness_bounds(w);
  m.set_masses(w, kDt, kSafety, MassMode::DensityScaling);
  const FrameElementBounds eb = frame_element_bounds(steel(), kL / 20);
  EXPECT_NEAR(1 / m.frame.nodes.inv_m[0], eb.k_t, 1e-12 * eb.k_t);       // end node: 1 element
  EXPECT_NEAR(1 / m.frame.nodes.inv_m[5], 2 * eb.k_t, 1e-12 * eb.k_t);   // inner node: 2
  EXPECT_NEAR(1 / m.frame.nodes.inv_I[5], 2 * eb.k_r, 1e-12 * eb.k_r);
  EXPECT_EQ(m.node_tally.m[5], m.frame.nodes.k_t[5]) << "m = k_t exactly for Δt = 2s";
}

}  // namespace
}  // namespace pm2d
