#include "forces/forces.hpp"

#include "kernels/contact_kinematics.hpp"

namespace pm2d {

LawTable make_law_table(const Case& cs) {
  LawTable lt;
  for (int k = 0; k < kContactTypes; ++k) {
    const auto t = static_cast<ContactType>(k);
    const ContactMaterial& m = cs.material(t);
    lt.params[k] = law::make_params(m.E_bar, m.alpha, m.sigma_t, m.tau_c, m.mu, m.G_n, m.G_s, m.sigma_c);
    law::Variant v;
    if (t == ContactType::Plate) v = law::Variant::Frictional;  // MODEL.md §4.4
    else if (t == ContactType::Platen && cs.materials.platen_law == PlatenLaw::Frictional) v = law::Variant::Frictional;
    else if (cs.materials.law == LawKind::Elastic) v = law::Variant::Elastic;
    else v = m.sigma_c > 0 ? law::Variant::SofteningCap : law::Variant::Softening;
    lt.variant[k] = v;
  }
  return lt;
}

void wall_kinematics(const World& w, std::vector<WallKin>& out) {
  out.resize(w.walls.size());
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    const Wall& W = w.walls[k];
    out[k] = {W.X, W.normal(), W.X, W.v, W.w};
  }
}

namespace {

// One pair contact: kinematics → law → forces on both particles (MODEL.md §2.2).
template <law::Variant V, bool E>
inline void pair_one(ParticleStore& P, ContactStore& C, const law::Params& prm, Index i, Real dt) {
  const Index a = C.a[i], b = C.b[i];
  const kin::Frame f = kin::pair_frame({P.x[a], P.y[a]}, {P.x[b], P.y[b]}, {P.vx[a], P.vy[a]},
                                       {P.vx[b], P.vy[b]}, P.w[a], P.w[b], C.fa[i], dt);
  law::State s{C.Fn[i], C.Fs[i], C.un[i], C.us[i], C.un_max[i], C.us_max[i], C.crack[i]};
  const Real diss = law::update<V, E>(prm, C.A[i], C.d0[i], f.dun, f.dus, s);
  C.Fn[i] = s.Fn; C.Fs[i] = s.Fs; C.un[i] = s.un; C.us[i] = s.us;
  C.un_max[i] = s.un_max; C.us_max[i] = s.us_max; C.crack[i] = s.crack;
  if constexpr (E) C.dissipated[i] += diss;
  const V2 F = kin::force_on_A(f, s.Fn, s.Fs);
  P.fx[a] += F.x; P.fy[a] += F.y; P.mz[a] += cross(f.rA, F);
  P.fx[b] -= F.x; P.fy[b] -= F.y; P.mz[b] -= cross(f.rB, F);
}

// One particle–wall contact: the wall is body B; only the particle is written here.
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

template <law::Variant V, bool E>
void pair_batch(World& w, const law::Params& prm, const Batch& bt) {
  if (bt.serial()) {
#pragma omp single
    for (Index i = bt.begin; i < bt.end; ++i) pair_one<V, E>(w.P, w.C, prm, i, w.dt);
  } else {
#pragma omp for schedule(static)
    for (Index i = bt.begin; i < bt.end; ++i) pair_one<V, E>(w.P, w.C, prm, i, w.dt);
  }
}

template <law::Variant V, bool E>
void wall_batch(World& w, const law::Params& prm, const WallKin* wk, const Batch& bt) {
  if (bt.serial()) {
#pragma omp single
    for (Index i = bt.begin; i < bt.end; ++i) wall_one<V, E>(w.P, w.WC, prm, wk, i, w.dt);
  } else {
#pragma omp for schedule(static)
    for (Index i = bt.begin; i < bt.end; ++i) wall_one<V, E>(w.P, w.WC, prm, wk, i, w.dt);
  }
}

// The one place a runtime variant becomes a template argument.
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

}  // namespace

void zero_forces_omp(World& w) {
  ParticleStore& P = w.P;
  const Index n = static_cast<Index>(P.size());
#pragma omp for schedule(static)
  for (Index i = 0; i < n; ++i) { P.fx[i] = 0; P.fy[i] = 0; P.mz[i] = 0; }
}

void pair_forces_omp(World& w, const LawTable& lt, bool energy) {
  for (const Batch& bt : w.C.batches) {
    with_variant(lt.variant[bt.key], energy, [&](auto vtag, auto etag) {
      pair_batch<decltype(vtag)::value, decltype(etag)::value>(w, lt.params[bt.key], bt);
    });
  }
}

void wall_forces_omp(World& w, const LawTable& lt, const std::vector<WallKin>& wk, bool energy) {
  for (const Batch& bt : w.WC.batches) {
    with_variant(lt.variant[bt.key], energy, [&](auto vtag, auto etag) {
      wall_batch<decltype(vtag)::value, decltype(etag)::value>(w, lt.params[bt.key], wk.data(), bt);
    });
  }
}

void wall_reactions(World& w) {
  for (Wall& W : w.walls) { W.F = {}; W.M = 0; }
  const WallContactStore& C = w.WC;
  for (std::size_t i = 0; i < C.size(); ++i) {
    Wall& W = w.walls[C.wall[i]];
    const V2 n = W.normal();
    const V2 F = -(C.Fn[i] * n + C.Fs[i] * perp(n));  // on the wall
    W.F = W.F + F;
    W.M += cross(V2{C.xc[i], C.yc[i]} - W.X, F);
  }
}

void reference_forces(World& w, const LawTable& lt, const std::vector<WallKin>& wk, bool energy) {
  ParticleStore& P = w.P;
  for (std::size_t i = 0; i < P.size(); ++i) { P.fx[i] = 0; P.fy[i] = 0; P.mz[i] = 0; }
  for (Index i = 0; i < static_cast<Index>(w.C.size()); ++i) {
    const int k = static_cast<int>(w.C.type[i]);
    with_variant(lt.variant[k], energy, [&](auto vtag, auto etag) {
      pair_one<decltype(vtag)::value, decltype(etag)::value>(w.P, w.C, lt.params[k], i, w.dt);
    });
  }
  for (Index i = 0; i < static_cast<Index>(w.WC.size()); ++i) {
    const int k = static_cast<int>(w.WC.type[i]);
    with_variant(lt.variant[k], energy, [&](auto vtag, auto etag) {
      wall_one<decltype(vtag)::value, decltype(etag)::value>(w.P, w.WC, lt.params[k], wk.data(), i, w.dt);
    });
  }
  wall_reactions(w);
}

}  // namespace pm2d
