// Corotational 2-node Euler–Bernoulli plane-frame element for the steel connectors
// (docs/model.md §4.1), its stiffness bounds (§4.5) and the per-DOF damped leap-frog update
// of the frame nodes (§1). Header-only, std only; stateless functions: parameters,
// geometry and history by reference in, nodal forces out (docs/architecture.md lesson 4).
//
// Kinematics (small strain, large rotation). Each element keeps its reference length L0
// and reference chord angle β0. At the current configuration the chord is
// d = x_j − x_i, L = |d|, unit tangent t, normal n = perp(t), and the chord has turned by
// α = β − β0. The nodal rotations relative to the chord are θ̄_k = θ_k − α, where θ_k is
// the node's total rotation measured from the reference configuration (nodes are built
// with θ = 0). Everything in the local frame is then small-strain and linear.
//
// Plastic history [choice, docs/model.md §4.1: the model asks for "incremental with the cap"
// and leaves the moment history open]: we store plastic deformations, not forces:
//   axial:   N  = EA (L − L0 − e_p)/L0,                 |N| ≤ N_y = σ_y A
//   bending: [M_i, M_j] = (2EI/L0) [[2,1],[1,2]] (θ̄ − θ_p), |M_i|, |M_j| ≤ M_p
// with e_p the plastic elongation and θ_p = (θ_p,i, θ_p,j) plastic hinge rotations
// concentrated at the element ends. For an elastic–perfectly plastic law, the return map
// N_{n+1} = clamp(N_n + EA ΔL/L0) (the incremental form of docs/model.md) and the plastic
// elongation form give the same N exactly; the total form does not accumulate round-off
// from summing increments and needs no stored previous length. For the two end moments
// the box |M_i|, |M_j| ≤ M_p is coupled through the elastic matrix, so clamping each end
// separately is not consistent (a hinge at i must make end j see the condensed stiffness
// 3EI/L0). We use the closest-point projection in the compliance norm (associative flow,
// backward Euler), which is exact for this box in one step and solved by enumerating the
// active sets (see return_map_moments below). No N–M interaction (docs/model.md caps each
// separately).
//
// Sign convention: the returned forces are those the element EXERTS ON the nodes (add them
// to the node force sums directly; at rest under a load P they cancel P).
//
// Reference state: nodal rotations are measured from the configuration in which the
// element was created (the builder creates nodes with θ = 0). An element added later to a
// node that has already turned would need its own reference rotations (not supported).
#pragma once
#include <cmath>

#include "kernels/vec2.hpp"

namespace pm2d {

/// Section and material of one bar level (docs/model.md §4.1): n bars of diameter d.
struct FrameSection {
  Real E = 0;       ///< Young's modulus, Pa
  Real A = 0;       ///< n π d²/4, m²
  Real I = 0;       ///< n π d⁴/64, m⁴
  Real N_y = 0;     ///< σ_y A, N
  Real M_p = 0;     ///< σ_y n d³/6 (plastic modulus of a disc d³/6), N·m
  Real d = 0;       ///< bar diameter, m (for the bond perimeter, §4.3)
  Real n_bars = 0;  ///< number of bars lumped in the section
};

inline FrameSection make_bar_section(Real E, Real sigma_y, Real n_bars, Real d) {
  const Real pi = 3.14159265358979323846;
  FrameSection s;
  s.E = E;
  s.A = n_bars * pi * d * d / 4;
  s.I = n_bars * pi * d * d * d * d / 64;
  s.N_y = sigma_y * s.A;
  s.M_p = sigma_y * n_bars * d * d * d / 6;
  s.d = d;
  s.n_bars = n_bars;
  return s;
}

/// History of one element (plastic deformations) and its last internal forces (output
/// only: recomputed every call, kept for monitors, docs/model.md §4.1 "reported").
struct FrameElementHistory {
  Real e_p = 0;    ///< plastic elongation, m
  Real thp_i = 0;  ///< plastic hinge rotation at end i, rad
  Real thp_j = 0;  ///< plastic hinge rotation at end j, rad
  Real N = 0;      ///< axial force (tension > 0), N
  Real M_i = 0;    ///< local end moments (counter-clockwise on the element), N·m
  Real M_j = 0;
};

/// Forces and moments exerted by the element on its two nodes.
struct FrameNodeForces {
  V2 f_i{}, f_j{};
  Real m_i = 0, m_j = 0;
};

/// Wrap an angle to (−π, π]: the relative rotations are small (small strain), but the
/// total nodal rotation may have turned by several 2π in a long run.
inline Real wrap_angle(Real a) {
  const Real two_pi = 6.28318530717958647692;
  return std::remainder(a, two_pi);
}

/// Elastic–perfectly plastic return map of the two end moments (see header comment).
/// Trial moments Me = K (θ̄ − θ_p,old), K = k [[2,1],[1,2]], k = 2EI/L0. Finds M in the box
/// |M_i|,|M_j| ≤ M_p minimising (Me − M)ᵀ K⁻¹ (Me − M); KKT: Δθ_p = K⁻¹(Me − M) points
/// outward at active ends and is zero at free ends. Updates θ_p and returns M.
inline void return_map_moments(Real k, Real M_p, Real Me_i, Real Me_j, Real& thp_i,
                               Real& thp_j, Real& M_i, Real& M_j) {
  if (std::fabs(Me_i) <= M_p && std::fabs(Me_j) <= M_p) {
    M_i = Me_i;
    M_j = Me_j;
    return;
  }
  // Hinge at i only: M_i = ±M_p, Δθ_p,i = (Me_i − M_i)/(2k), M_j = Me_j − k Δθ_p,i.
  for (int end = 0; end < 2; ++end) {
    const Real a = end == 0 ? Me_i : Me_j;  // active end
    const Real b = end == 0 ? Me_j : Me_i;  // free end
    if (std::fabs(a) > M_p) {
      const Real Ma = a > 0 ? M_p : -M_p;
      const Real dthp = (a - Ma) / (2 * k);
      const Real Mb = b - k * dthp;
      if (std::fabs(Mb) <= M_p) {
        if (end == 0) {
          M_i = Ma;
          M_j = Mb;
          thp_i += dthp;
        } else {
          M_j = Ma;
          M_i = Mb;
          thp_j += dthp;
        }
        return;
      }
    }
  }
  // Hinges at both ends: M = (±M_p, ±M_p), Δθ_p = K⁻¹(Me − M), K⁻¹ = [[2,−1],[−1,2]]/(3k).
  // Pick the sign pair whose flow is outward at both ends (unique for a strictly convex
  // problem; the fallback, trial signs, is only reached by round-off at a corner).
  Real best_i = Me_i > 0 ? M_p : -M_p, best_j = Me_j > 0 ? M_p : -M_p;
  for (int si = -1; si <= 1; si += 2) {
    for (int sj = -1; sj <= 1; sj += 2) {
      const Real ri = Me_i - si * M_p, rj = Me_j - sj * M_p;
      const Real di = (2 * ri - rj) / (3 * k), dj = (2 * rj - ri) / (3 * k);
      if (si * di >= 0 && sj * dj >= 0) {
        best_i = si * M_p;
        best_j = sj * M_p;
      }
    }
  }
  const Real ri = Me_i - best_i, rj = Me_j - best_j;
  thp_i += (2 * ri - rj) / (3 * k);
  thp_j += (2 * rj - ri) / (3 * k);
  M_i = best_i;
  M_j = best_j;
}

/// Internal forces of one corotational element (docs/model.md §4.1) from the current node
/// positions x_i, x_j and total rotations th_i, th_j; L0, beta0: reference length and
/// chord angle. Updates the plastic history h (and its output fields N, M_i, M_j).
///
/// Local forces N, M_i, M_j are mapped to the nodes with the corotational B matrix
/// (variation of L and of the chord angle β with the nodal displacements):
///   δL = t·(δx_j − δx_i),  δβ = n·(δx_j − δx_i)/L,  δθ̄_k = δθ_k − δβ
/// so the internal force vector is f = N ∂L + M_i ∂θ̄_i + M_j ∂θ̄_j, i.e. with the shear
/// V = (M_i + M_j)/L (current L): on node i  −f_i = −N t + V n, on node j  −f_j = N t − V n
/// and moments −M_i, −M_j. Sum of forces and of moments about any point vanish exactly.
inline FrameNodeForces frame_element_forces(const FrameSection& sec, Real L0, Real beta0,
                                            V2 x_i, Real th_i, V2 x_j, Real th_j,
                                            FrameElementHistory& h) {
  const V2 d = x_j - x_i;
  const Real L = norm(d);
  const V2 t = (1 / L) * d;
  const V2 n = perp(t);
  // Rigid chord rotation α = β − β0 via atan2 of (cross, dot) with the reference tangent:
  // exact for any rotation in (−π, π], no branch cut at β = ±π.
  const V2 t0{std::cos(beta0), std::sin(beta0)};
  const Real alpha = std::atan2(cross(t0, t), dot(t0, t));
  const Real tb_i = wrap_angle(th_i - alpha);
  const Real tb_j = wrap_angle(th_j - alpha);

  // Axial: elastic–perfectly plastic on the plastic elongation.
  const Real EA_L0 = sec.E * sec.A / L0;
  Real N = EA_L0 * (L - L0 - h.e_p);
  if (N > sec.N_y || N < -sec.N_y) {
    N = N > 0 ? sec.N_y : -sec.N_y;
    h.e_p = L - L0 - N / EA_L0;
  }
  // Bending: trial from the elastic part, then the coupled return map.
  const Real k = 2 * sec.E * sec.I / L0;
  const Real ei = tb_i - h.thp_i, ej = tb_j - h.thp_j;
  const Real Me_i = k * (2 * ei + ej), Me_j = k * (ei + 2 * ej);
  Real M_i = 0, M_j = 0;
  return_map_moments(k, sec.M_p, Me_i, Me_j, h.thp_i, h.thp_j, M_i, M_j);
  h.N = N;
  h.M_i = M_i;
  h.M_j = M_j;

  const Real V = (M_i + M_j) / L;
  FrameNodeForces f;
  f.f_i = N * t - V * n;
  f.f_j = -f.f_i;
  f.m_i = -M_i;
  f.m_j = -M_j;
  return f;
}

/// Gerschgorin bounds of one element's stiffness, per node (docs/model.md §4.5): absolute row
/// sums of the local 6×6 frame stiffness, orientation-free (axial and transverse rows
/// added). Geometric stiffness (|N|/L ≪ EA/L for steel below yield) is left to the
/// safety factor s of §1.
struct FrameElementBounds {
  Real k_t = 0;  ///< translation: 2EA/L + 24EI/L³ + 12EI/L²
  Real k_r = 0;  ///< rotation:    6EI/L + 12EI/L²
};

inline FrameElementBounds frame_element_bounds(const FrameSection& sec, Real L0) {
  const Real EA = sec.E * sec.A, EI = sec.E * sec.I;
  const Real L2 = L0 * L0, L3 = L2 * L0;
  return {2 * EA / L0 + 24 * EI / L3 + 12 * EI / L2, 6 * EI / L0 + 12 * EI / L2};
}

}  // namespace pm2d
