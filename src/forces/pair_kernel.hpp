// Per-contact evaluation shared by every force loop (coloured batches, serial reference,
// and the benchmark's alternatives): kinematics → law → the force and moments to apply.
// Evaluation and accumulation are separate so that each loop only chooses how to add.
#pragma once
#include <type_traits>

#include "contacts/contact_store.hpp"
#include "kernels/contact_kinematics.hpp"
#include "kernels/contact_law.hpp"
#include "particles/particle_store.hpp"

namespace pm2d {

struct PairOut {
  V2 F;          ///< force on A (B gets −F)
  Real mA, mB;   ///< moments on A and B
};

/// One particle–particle contact (docs/model.md §2.2): updates its history, returns the action.
template <law::Variant V, bool E>
inline PairOut pair_eval(const ParticleStore& P, ContactStore& C, const law::Params& prm, Index i, Real dt) {
  const Index a = C.a[i], b = C.b[i];
  const kin::Frame f = kin::pair_frame({P.x[a], P.y[a]}, {P.x[b], P.y[b]}, {P.vx[a], P.vy[a]},
                                       {P.vx[b], P.vy[b]}, P.w[a], P.w[b], C.fa[i], dt);
  law::State s{C.Fn[i], C.Fs[i], C.un[i], C.us[i], C.un_max[i], C.us_max[i], C.crack[i]};
  const Real diss = law::update<V, E>(prm, C.A[i], C.d0[i], f.dun, f.dus, s);
  C.Fn[i] = s.Fn; C.Fs[i] = s.Fs; C.un[i] = s.un; C.us[i] = s.us;
  C.un_max[i] = s.un_max; C.us_max[i] = s.us_max; C.crack[i] = s.crack;
  if constexpr (E) C.dissipated[i] += diss;
  const V2 F = kin::force_on_A(f, s.Fn, s.Fs);
  return {F, cross(f.rA, F), -cross(f.rB, F)};
}

/// Plain accumulation: valid when no other thread writes a or b (a coloured batch).
inline void pair_apply(ParticleStore& P, Index a, Index b, const PairOut& o) {
  P.fx[a] += o.F.x; P.fy[a] += o.F.y; P.mz[a] += o.mA;
  P.fx[b] -= o.F.x; P.fy[b] -= o.F.y; P.mz[b] += o.mB;
}

template <law::Variant V, bool E>
inline void pair_one(ParticleStore& P, ContactStore& C, const law::Params& prm, Index i, Real dt) {
  pair_apply(P, C.a[i], C.b[i], pair_eval<V, E>(P, C, prm, i, dt));
}

/// Per-step kinematic state of each wall (surface point, normal, velocity), small.
struct WallKin {
  V2 s0, n, X, v;
  Real w;
};

/// One particle–wall contact: the wall is body B; only the particle is written.
template <law::Variant V, bool E>
inline void wall_one(ParticleStore& P, WallContactStore& C, const law::Params& prm,
                     const WallKin* wk, Index i, Real dt) {
  const Index a = C.p[i];
  const WallKin& W = wk[C.wall[i]];
  const V2 xa{P.x[a], P.y[a]};
  const kin::Frame f = kin::wall_frame(xa, {P.vx[a], P.vy[a]}, P.w[a], W.s0, W.n, W.X, W.v, W.w, dt);
  law::State s{C.Fn[i], C.Fs[i], C.un[i], C.us[i], C.un_max[i], C.us_max[i], C.crack[i]};
  const Real diss = law::update<V, E>(prm, C.A[i], C.h0[i], f.dun, f.dus, s);
  C.Fn[i] = s.Fn; C.Fs[i] = s.Fs; C.un[i] = s.un; C.us[i] = s.us;
  C.un_max[i] = s.un_max; C.us_max[i] = s.us_max; C.crack[i] = s.crack;
  if constexpr (E) C.dissipated[i] += diss;
  const V2 F = kin::force_on_A(f, s.Fn, s.Fs);
  const V2 xc = xa + f.rA;
  C.xc[i] = xc.x; C.yc[i] = xc.y;
  P.fx[a] += F.x; P.fy[a] += F.y; P.mz[a] += cross(f.rA, F);
}

/// The one place a runtime variant becomes a template argument (one switch per batch).
template <class Fn>
inline void with_variant(law::Variant v, bool energy, Fn&& fn) {
  using law::Variant;
  auto go = [&](auto vtag) {
    if (energy) fn(vtag, std::true_type{});
    else fn(vtag, std::false_type{});
  };
  switch (v) {
    case Variant::Elastic: go(std::integral_constant<Variant, Variant::Elastic>{}); break;
    case Variant::Softening: go(std::integral_constant<Variant, Variant::Softening>{}); break;
    case Variant::SofteningCap: go(std::integral_constant<Variant, Variant::SofteningCap>{}); break;
    case Variant::Frictional: go(std::integral_constant<Variant, Variant::Frictional>{}); break;
  }
}

}  // namespace pm2d
