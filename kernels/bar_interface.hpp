// Bar–particle interface (docs/model.md §4.3) and its stiffness bounds (§4.5). Header-only,
// std only; a stateless kernel: parameters, the current state of the two element nodes
// and of the particle, and the spring history by reference in, forces out.
//
// The particle centre x_B is projected on the element chord: x_CL = x_i + ξ L t,
// ξ = clamp(t·(x_B − x_i)/L, 0, 1). The clamp keeps x_CL on the element so that the force
// distribution below stays in exact balance; a particle that slides past an end should be
// relinked to the neighbouring element by the link module (not done here).
//
// Consistency (checked algebraically and by tests/unit/test_bar_interface.cpp): with the
// exact Hermite functions, N1+N4 = 1, N2+N5 = 1, N2'+N5' = 0, and about x_CL
//   s N2 − (L−s) N5 − N3 − N6 = 0   and   s N2' − (L−s) N5' − N3' − N6' = −1,
// so the node loads −F (distributed as §4.3 says) are statically equivalent to −F at
// x_CL plus the couple −M: they balance the particle's +F at x_CL plus +M exactly, in
// force and in moment about any point. This is the virtual-work transpose of the
// velocity interpolation, which reproduces rigid motion, so no correction is needed.
#pragma once
#include <algorithm>
#include <cmath>

#include "kernels/vec2.hpp"

namespace pm2d {

/// Hermite shape functions of a 2-node frame element at ξ = s/L (docs/model.md §4.3) and their
/// derivatives along s (d/ds = (1/L) d/dξ). N3, N6 carry the length L (they multiply
/// rotations); N3', N6' are dimensionless, N2', N5' are 1/length.
struct HermiteShape {
  Real N1, N2, N3, N4, N5, N6;
  Real dN1, dN2, dN3, dN4, dN5, dN6;
};

inline HermiteShape hermite_shape(Real xi, Real L) {
  const Real x2 = xi * xi, x3 = x2 * xi;
  HermiteShape h;
  h.N1 = 1 - xi;
  h.N4 = xi;
  h.N2 = 1 - 3 * x2 + 2 * x3;
  h.N3 = L * (xi - 2 * x2 + x3);
  h.N5 = 3 * x2 - 2 * x3;
  h.N6 = L * (x3 - x2);
  h.dN1 = -1 / L;
  h.dN4 = 1 / L;
  h.dN2 = (-6 * xi + 6 * x2) / L;
  h.dN3 = 1 - 4 * xi + 3 * x2;
  h.dN5 = (6 * xi - 6 * x2) / L;
  h.dN6 = 3 * x2 - 2 * xi;
  return h;
}

/// Spring constants of one link (docs/model.md §4.3): K × the element's own stiffness.
struct BarInterfaceParams {
  Real k_a = 0;     ///< axial,      K EA/L_e
  Real k_t = 0;     ///< transverse, K 12EI/L_e³
  Real k_r = 0;     ///< rotation,   K 4EI/L_e
  Real Fa_max = 0;  ///< axial bond plateau τ_b π d n L_trib, L_trib = 2R [choice]
};

/// EA, EI: of the bar section; L_e: element length; K: bond factor (SB 1000, WB 0.001);
/// tau_b: bond strength (2.0 MPa default); d, n_bars: bar diameter and count (bond
/// perimeter π d n); R: particle radius (L_trib = 2R).
inline BarInterfaceParams make_bar_interface_params(Real EA, Real EI, Real L_e, Real K,
                                                    Real tau_b, Real d, Real n_bars, Real R) {
  const Real pi = 3.14159265358979323846;
  BarInterfaceParams p;
  p.k_a = K * EA / L_e;
  p.k_t = K * 12 * EI / (L_e * L_e * L_e);
  p.k_r = K * 4 * EI / L_e;
  p.Fa_max = tau_b * pi * d * n_bars * (2 * R);
  return p;
}

/// Bond stiffness per unit bar length of the per-length links, k_bond = G_g π d n / a
/// (N/m per m), see make_bar_interface_params_per_length below.
inline Real bar_bond_stiffness_per_length(Real E_g, Real nu_g, Real d, Real n_bars, Real D_hole) {
  const Real pi = 3.14159265358979323846;
  return E_g / (2 * (1 + nu_g)) * pi * d * n_bars / (0.5 * (D_hole - d));
}

/// Per-length link springs (bars.link_stiffness = "per-length"): the grouted annulus
/// between the n bars (diameter d) and their hole (D_hole) is a continuous bond along the
/// bar, and a link carries the part of it over its tributary length L_trib (its share of
/// the bar, FrameModule::build), so the bar's total bond stiffness is fixed by the bar and
/// the grout, not by how many particles the bar happens to cross. With the annulus
/// thickness a = (D_hole − d)/2 (thin-annulus approximation, the shear strain uniform
/// across a):
///  - axial: a slip δ of the bar shears the annulus, γ = δ/a, τ = G_g δ/a on the bar
///    surface π d per bar, so the bond stiffness per unit length is
///        k_bond = G_g π d n / a,   k_a = k_bond L_trib;
///    (the exact thick-cylinder shear solution, 2π G_g/ln(D_hole/d) per bar, is 16 %
///    stiffer for 12 mm bars in 16 mm holes; the thin form is kept for its transparency)
///  - transverse: a lateral offset δ compresses the grout over the projected width d per
///    bar, ε ≈ δ/a, σ = E_g δ/a, so k_t = E_g d n L_trib / a;
///  - rotation: a relative rotation θ of the bar segment about the link point offsets the
///    transverse foundation (k_t/L_trib per unit length) by θ s for s ∈ [−L_trib/2,
///    L_trib/2]; its moment ∫ (k_t/L_trib) s² θ ds = k_t L_trib²/12 · θ, so
///        k_r = k_t L_trib² / 12.
/// The bond plateau keeps the model's definition, Fa_max = τ_b π d n (2R).
/// E_g, nu_g: grout modulus and Poisson ratio (G_g = E_g/(2(1 + ν_g))); requires D_hole > d.
inline BarInterfaceParams make_bar_interface_params_per_length(Real E_g, Real nu_g, Real d,
                                                               Real n_bars, Real D_hole,
                                                               Real L_trib, Real tau_b, Real R) {
  const Real pi = 3.14159265358979323846;
  const Real a = 0.5 * (D_hole - d);
  BarInterfaceParams p;
  p.k_a = bar_bond_stiffness_per_length(E_g, nu_g, d, n_bars, D_hole) * L_trib;
  p.k_t = E_g * d * n_bars / a * L_trib;
  p.k_r = p.k_t * L_trib * L_trib / 12;
  p.Fa_max = tau_b * pi * d * n_bars * (2 * R);
  return p;
}

/// Spring history of one link (24 bytes): forces in the current chord frame (axial along
/// t, transverse along n = perp(t)), so that they turn with the bar (objective under rigid
/// rotation).
struct BarInterfaceHistory {
  Real F_a = 0;  ///< N
  Real F_t = 0;  ///< N
  Real M = 0;    ///< N·m
};

/// Kinematic state of one body (node or particle): position, rotation is not needed.
struct BodyState {
  V2 x{};
  V2 v{};
  Real w = 0;
};

/// Loads on the particle and the two nodes, and where the link acts.
struct BarInterfaceForces {
  V2 f_p{};     ///< on the particle
  Real m_p = 0;
  V2 f_i{}, f_j{};  ///< on the nodes
  Real m_i = 0, m_j = 0;
  Real xi = 0;  ///< projection parameter used (after clamping)
  V2 x_cl{};    ///< interface point
  Real Fa_trial = 0;  ///< axial force before the bond cap (slip work of the plateau)
};

/// One increment of the interface springs (docs/model.md §4.3). ni, nj: element nodes
/// (positions at step n, velocities at n−½ as the leap-frog supplies them); p: particle;
/// dt: time step. Updates h and returns the loads.
inline BarInterfaceForces bar_interface_step(const BarInterfaceParams& prm, const BodyState& ni,
                                             const BodyState& nj, const BodyState& p, Real dt,
                                             BarInterfaceHistory& h) {
  const V2 d = nj.x - ni.x;
  const Real L = norm(d);
  const V2 t = (1 / L) * d;
  const V2 n = perp(t);
  const Real xi = std::clamp(dot(p.x - ni.x, t) / L, Real(0), Real(1));
  const V2 x_cl = ni.x + (xi * L) * t;
  const HermiteShape s = hermite_shape(xi, L);

  // Bar velocity at x_CL in the chord frame: full Hermite interpolation with total nodal
  // rotation rates (reproduces rigid motion).
  const Real va_i = dot(ni.v, t), va_j = dot(nj.v, t);
  const Real vt_i = dot(ni.v, n), vt_j = dot(nj.v, n);
  const Real bar_a = s.N1 * va_i + s.N4 * va_j;
  const Real bar_t = s.N2 * vt_i + s.N5 * vt_j + s.N3 * ni.w + s.N6 * nj.w;
  const Real bar_w = s.dN2 * vt_i + s.dN5 * vt_j + s.dN3 * ni.w + s.dN6 * nj.w;
  // Particle velocity at the material point x_CL of the rigid disc.
  const V2 vp = p.v + cross(p.w, x_cl - p.x);
  const Real dxa = (bar_a - dot(vp, t)) * dt;
  const Real dxt = (bar_t - dot(vp, n)) * dt;
  const Real dth = (bar_w - p.w) * dt;

  h.F_t += prm.k_t * dxt;
  const Real Fa_trial = h.F_a + prm.k_a * dxa;
  h.F_a = std::clamp(Fa_trial, -prm.Fa_max, prm.Fa_max);
  h.M += prm.k_r * dth;

  BarInterfaceForces f;
  f.xi = xi;
  f.x_cl = x_cl;
  f.Fa_trial = Fa_trial;
  const V2 F = h.F_a * t + h.F_t * n;
  f.f_p = F;
  f.m_p = cross(x_cl - p.x, F) + h.M;
  f.f_i = (-h.F_a * s.N1) * t + (-(h.F_t * s.N2 + h.M * s.dN2)) * n;
  f.f_j = (-h.F_a * s.N4) * t + (-(h.F_t * s.N5 + h.M * s.dN5)) * n;
  f.m_i = -(h.F_t * s.N3 + h.M * s.dN3);
  f.m_j = -(h.F_t * s.N6 + h.M * s.dN6);
  return f;
}

/// Stiffness bounds of one link (docs/model.md §4.5) for density scaling.
struct BarInterfaceBounds {
  Real kt_p = 0, kr_p = 0;  ///< particle: translation, rotation
  Real kt_i = 0, kr_i = 0;  ///< node i
  Real kt_j = 0, kr_j = 0;  ///< node j
};

/// xi: projection parameter; L: element length; d_B = |x_B − x_CL|.
///
/// The link stiffness in the chord frame is K = k_a b_a b_aᵀ + k_t b_t b_tᵀ + k_r b_θ b_θᵀ
/// over (u_a, u_t, θ) of particle, node i, node j, with
///   b_a = (−1, 0, −h | N1, 0, 0 | N4, 0, 0),   h = n·(x_B − x_CL), |h| = d_B
///   b_t = (0, −1, 0 | 0, N2, N3 | 0, N5, N6)
///   b_θ = (0, 0, −1 | 0, N2', N3' | 0, N5', N6').
/// Particle side (as §4.5 states): translation 2(k_a + k_t) is the absolute row sum of the
/// axial plus transverse rows over the translational columns only; the coupling to the
/// rotations, k_a d_B + k_t(|N3| + |N6|), is left to the safety factor s (as §2.6 does).
/// Rotation 2 k_a d_B + k_a d_B² + k_r (1 + |N2'| + |N3'| + |N5'| + |N6'|) is the complete
/// row sum of the θ_B row in the chord frame. Node side: complete absolute row sums (all
/// columns) in the chord frame, translation = axial row + transverse row, which also
/// bounds the global-frame rows for any bar orientation.
inline BarInterfaceBounds bar_interface_bounds(const BarInterfaceParams& prm, Real xi, Real L,
                                               Real d_B) {
  const HermiteShape s = hermite_shape(xi, L);
  const Real sa = 1 + d_B + s.N1 + s.N4;  // |b_a|_1
  const Real st = 1 + std::fabs(s.N2) + std::fabs(s.N3) + std::fabs(s.N5) + std::fabs(s.N6);
  const Real sd = std::fabs(s.dN2) + std::fabs(s.dN3) + std::fabs(s.dN5) + std::fabs(s.dN6);
  const Real sr = 1 + sd;  // |b_θ|_1
  BarInterfaceBounds b;
  b.kt_p = 2 * (prm.k_a + prm.k_t);
  b.kr_p = 2 * prm.k_a * d_B + prm.k_a * d_B * d_B + prm.k_r * sr;
  b.kt_i = prm.k_a * s.N1 * sa + prm.k_t * std::fabs(s.N2) * st + prm.k_r * std::fabs(s.dN2) * sr;
  b.kr_i = prm.k_t * std::fabs(s.N3) * st + prm.k_r * std::fabs(s.dN3) * sr;
  b.kt_j = prm.k_a * s.N4 * sa + prm.k_t * std::fabs(s.N5) * st + prm.k_r * std::fabs(s.dN5) * sr;
  b.kr_j = prm.k_t * std::fabs(s.N6) * st + prm.k_r * std::fabs(s.dN6) * sr;
  return b;
}

}  // namespace pm2d
