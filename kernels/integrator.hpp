// Explicit central differences with local non-viscous damping (docs/model.md §1):
//   F_d = −α_d |F| sign(v),  v ← v + Δt (F + F_d)/m,  x ← x + Δt v.
// v is the half-step velocity v(t − Δt/2) when F is the force at t, as in the leap-frog scheme.
#pragma once
#include <cmath>

#include "kernels/vec2.hpp"

namespace pm2d::integ {

/// −1, 0 or 1 (0 for ±0 and NaN), written with floating selects so that the integrator's
/// loop vectorizes (the values are those of (v > 0) − (v < 0) converted to Real).
inline Real sign(Real v) { return (v > 0 ? 1.0 : 0.0) - (v < 0 ? 1.0 : 0.0); }

/// One damped degree of freedom. Returns the power dissipated by damping (F_d · v_new),
/// ≤ 0 up to the sign change within the step, for the energy balance.
inline Real damped_dof(Real& q, Real& v, Real F, Real inv_m, Real alpha, Real dt) {
  const Real Fd = -alpha * std::fabs(F) * sign(v);
  const Real v_old = v;
  v += dt * (F + Fd) * inv_m;
  q += dt * v;
  return Fd * 0.5 * (v_old + v);
}

/// Density scaling (docs/model.md §1): m = k (Δt / (2 s))².
inline Real scaled_mass(Real k, Real dt, Real safety) {
  const Real c = dt / (2.0 * safety);
  return k * c * c;
}

/// Critical-step bound for one degree of freedom, 2 √(m / k) (docs/model.md §1, real masses).
inline Real critical_dt(Real m, Real k) { return k > 0 ? 2.0 * std::sqrt(m / k) : INFINITY; }

}  // namespace pm2d::integ
