// Contact kinematics (docs/model.md §2.1–2.2): from the current centres and half-step velocities
// of two bodies, the contact frame, the lever arms and the relative displacement increments.
// Stateless and storage-free: the same function serves the batch loop, the reference loop,
// the wall contacts and the tests.
#pragma once
#include "kernels/vec2.hpp"

namespace pm2d::kin {

struct Frame {
  V2 n;       ///< unit normal, A → B
  V2 t;       ///< tangent (−n_y, n_x)
  V2 rA, rB;  ///< contact point minus centre of A / B
  Real dun;   ///< opening increment (> 0 opens)
  Real dus;   ///< slip increment (B relative to A, along t)
};

/// Particle–particle: the contact point lies on the line of centres at fraction fa = d_A/d of
/// the current distance from A (docs/model.md §2.1). Velocities are the half-step velocities, so
/// the increment over the step is v Δt (leap-frog, §1).
inline Frame pair_frame(V2 xA, V2 xB, V2 vA, V2 vB, Real wA, Real wB, Real fa, Real dt) {
  Frame f;
  const V2 dx = xB - xA;
  const Real dist = norm(dx);
  f.n = (1.0 / dist) * dx;
  f.t = perp(f.n);
  f.rA = fa * dx;
  f.rB = f.rA - dx;
  const V2 vrel = (vB + cross(wB, f.rB)) - (vA + cross(wA, f.rA));
  f.dun = dot(vrel, f.n) * dt;
  f.dus = dot(vrel, f.t) * dt;
  return f;
}

/// Particle (A) against a rigid wall (B) whose surface is the line through `s0` with unit
/// normal `nw` pointing from the particle side into the wall. The contact point is the
/// centre's projection on the surface; the wall moves with velocity vW and spins at wW
/// about its reference point XW.
inline Frame wall_frame(V2 xA, V2 vA, Real wA, V2 s0, V2 nw, V2 XW, V2 vW, Real wW, Real dt) {
  Frame f;
  f.n = nw;
  f.t = perp(nw);
  const Real h = dot(s0 - xA, nw);  // centre-to-surface distance along n
  f.rA = h * nw;
  const V2 xc = xA + f.rA;
  f.rB = xc - XW;
  const V2 vrel = (vW + cross(wW, f.rB)) - (vA + cross(wA, f.rA));
  f.dun = dot(vrel, f.n) * dt;
  f.dus = dot(vrel, f.t) * dt;
  return f;
}

/// Force on A from the contact forces (docs/model.md §2.2): +(F_n n + F_s t); B gets the opposite.
inline V2 force_on_A(const Frame& f, Real Fn, Real Fs) { return Fn * f.n + Fs * f.t; }

}  // namespace pm2d::kin
