// Unbonded contacts that form during a run (docs/model.md §2.1, option materials.new_contacts):
// particle pairs that were not Laguerre neighbours, and particles against a platen they did
// not touch at the start. Header-only, stateless: one function per kind serves the step's
// loop and the tests.
//
// Law [choice, docs/model.md §2.1 says "unbonded, frictional, compression-only, detected by disc
// overlap"]:
//   normal  F_n = −k_n δ from the current overlap δ = R_A + R_B − |x_B − x_A| − δ_0 (or
//           R − h − δ_0 against a wall, h the centre-to-surface distance), compression only;
//           δ_0 is the overlap the pair already had at set-up (packing tolerance), so such a
//           pair starts unloaded. A total (not incremental) normal force: it is zero exactly
//           when the discs separate, whatever the path, and never pulls.
//   shear   incremental in the contact's tangent frame, F_s += k_s Δu_s, |F_s| ≤ μ|F_n|;
//           reset to 0 when the discs separate (its stored energy counted as dissipated).
//   point   the middle of the overlap on the line of centres (R_A − δ/2 from A); against a
//           wall, the centre's projection on the surface (as the platen contacts).
// Dissipation (friction) is the trapezoidal work minus the change of stored energy, as
// law::update: ½(F_s,old + F_s)(F_s,trial − F_s)/k_s on a slipping step, exactly 0 otherwise.
#pragma once
#include <algorithm>
#include <cmath>

#include "kernels/contact_kinematics.hpp"

namespace pm2d::newc {

struct Spring {
  Real kn, ks, mu;
};

struct Out {
  V2 F;        ///< force on A (B gets −F)
  Real mA, mB; ///< moments on A and B
  V2 xc;       ///< contact point
  Real diss;   ///< friction work of this step, J
};

namespace detail {
/// Shear update and dissipation shared by both kinds; Fn is the new normal force.
inline Real shear(const Spring& k, Real Fn, Real dus, Real& Fs) {
  const Real Fs_old = Fs, Fs_tr = Fs_old + k.ks * dus;
  const Real cap = k.mu * -Fn;
  const Real Fs_new = std::min(std::max(Fs_tr, -cap), cap);
  Fs = Fs_new;
  return Fs_new != Fs_tr ? 0.5 * (Fs_old + Fs_new) * (Fs_tr - Fs_new) / k.ks : 0.0;
}
/// The contact opened: no force, and the shear's stored energy is released (dissipated).
inline Out open(V2 xA, const Spring& k, Real& Fn, Real& Fs) {
  const Real e = Fs != 0 ? 0.5 * Fs * Fs / k.ks : 0.0;
  Fn = 0;
  Fs = 0;
  return {{0, 0}, 0, 0, xA, e};
}
}  // namespace detail

/// Particle A against particle B. Fn, Fs: the candidate's state (updated).
inline Out pair(V2 xA, V2 xB, V2 vA, V2 vB, Real wA, Real wB, Real rA, Real rB, Real delta0,
                const Spring& k, Real dt, Real& Fn, Real& Fs) {
  const V2 dx = xB - xA;
  const Real dist = norm(dx);
  const Real delta = rA + rB - delta0 - dist;
  if (!(delta > 0) || !(dist > 0)) return detail::open(xA, k, Fn, Fs);
  const kin::Frame f = kin::pair_frame(xA, xB, vA, vB, wA, wB, (rA - 0.5 * delta) / dist, dt);
  Fn = -k.kn * delta;
  const Real diss = detail::shear(k, Fn, f.dus, Fs);
  const V2 F = kin::force_on_A(f, Fn, Fs);
  return {F, cross(f.rA, F), -cross(f.rB, F), xA + f.rA, diss};
}

/// Particle A against a rigid wall (surface through s0, unit normal nw from the particle into
/// the wall, moving with vW and spinning at wW about XW). Only A is written (mB unused).
inline Out wall(V2 xA, V2 vA, Real wA, Real rA, Real delta0, V2 s0, V2 nw, V2 XW, V2 vW, Real wW,
                const Spring& k, Real dt, Real& Fn, Real& Fs) {
  const kin::Frame f = kin::wall_frame(xA, vA, wA, s0, nw, XW, vW, wW, dt);
  const Real h = dot(s0 - xA, nw);
  const Real delta = rA - delta0 - h;
  if (!(delta > 0)) return detail::open(xA, k, Fn, Fs);
  Fn = -k.kn * delta;
  const Real diss = detail::shear(k, Fn, f.dus, Fs);
  const V2 F = kin::force_on_A(f, Fn, Fs);
  return {F, cross(f.rA, F), 0, xA + f.rA, diss};
}

}  // namespace pm2d::newc
