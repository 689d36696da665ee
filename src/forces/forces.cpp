#include "forces/forces.hpp"

#include <omp.h>

#include "core/spin_barrier.hpp"

#include "forces/pair_kernel.hpp"
#include "forces/pair_wide.hpp"

namespace pm2d {

LawTable make_law_table(const Case& cs) {
  LawTable lt;
  for (int k = 0; k < kContactTypes; ++k) {
    const auto t = static_cast<ContactType>(k);
    const ContactMaterial& m = cs.material(t);
    lt.params[k] = law::make_params(m.E_bar, m.alpha, m.sigma_t, m.tau_c, m.mu, m.G_n, m.G_s, m.sigma_c);
    law::Variant v;
    if (t == ContactType::Plate) v = law::Variant::Frictional;  // docs/model.md §4.4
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

/// The columns the wide kernel reads and writes, as raw pointers (taken once per pair pass).
wide::PairColumns pair_columns(World& w) {
  ParticleStore& P = w.P;
  ContactStore& C = w.C;
  return {reinterpret_cast<const Real*>(P.pair_state.data()), reinterpret_cast<Real*>(P.pair_sums.data()),
          C.a.data(), C.b.data(), C.fa.data(), C.A.data(), C.d0.data(), C.Fn.data(), C.Fs.data(), C.un.data(),
          C.us.data(), C.un_max.data(), C.us_max.data(), C.dissipated.data(), C.crack.data()};
}

/// A contact of the wide path's remainder or of a serial batch: the scalar kernel, its forces
/// added to the force-sum records as the wide blocks add theirs (pair_apply's operations).
template <law::Variant V, bool E>
void pair_one_sums(World& w, const law::Params& prm, Index i) {
  const PairOut o = pair_eval<V, E>(w.P, w.C, prm, i, w.dt);
  ForceSums& A = w.P.pair_sums[w.C.a[i]];
  ForceSums& B = w.P.pair_sums[w.C.b[i]];
  A.x += o.F.x; A.y += o.F.y; A.z += o.mA;
  B.x -= o.F.x; B.y -= o.F.y; B.z += o.mB;
}

// The wide path: each thread takes the share of whole blocks (of lanes(mode()) contacts) that
// schedule(static) would give it, the last thread also the remainder through the scalar
// kernel. The same barrier rule as the scalar loop.
template <law::Variant V, bool E>
void pair_batch_wide(World& w, const wide::PairColumns& cols, const law::Params& prm, const Batch& bt, bool barrier) {
  const int t = omp_get_thread_num(), nt = omp_get_num_threads();
  const Index W = wide::lanes(wide::mode());
  const Index blocks = bt.size() / W;
  const Index lo = bt.begin + W * static_cast<Index>(static_cast<std::int64_t>(blocks) * t / nt);
  const Index hi = bt.begin + W * static_cast<Index>(static_cast<std::int64_t>(blocks) * (t + 1) / nt);
  wide::pair_range_wide<V, E>(cols, prm, lo, hi, w.dt);
  if (t == nt - 1)
    for (Index i = bt.begin + W * blocks; i < bt.end; ++i) pair_one_sums<V, E>(w, prm, i);
  if (barrier) team_barrier();
}

// `barrier` is false for a batch followed by another batch of the same colour: batches of one
// colour never share a particle whatever their type, so only the colour's last batch needs
// the barrier (one per colour instead of one per batch).
template <law::Variant V, bool E>
void pair_batch(World& w, const wide::PairColumns& cols, const law::Params& prm, const Batch& bt, bool barrier) {
  if (wide::mode() != wide::Mode::Scalar) {
    if (!bt.serial()) {
      pair_batch_wide<V, E>(w, cols, prm, bt, barrier);
    } else {
#pragma omp single
      for (Index i = bt.begin; i < bt.end; ++i) pair_one_sums<V, E>(w, prm, i);
    }
  } else if (bt.serial()) {
#pragma omp single
    for (Index i = bt.begin; i < bt.end; ++i) pair_one<V, E>(w.P, w.C, prm, i, w.dt);
  } else if (barrier) {
#pragma omp for schedule(static)
    for (Index i = bt.begin; i < bt.end; ++i) pair_one<V, E>(w.P, w.C, prm, i, w.dt);
  } else {
#pragma omp for schedule(static) nowait
    for (Index i = bt.begin; i < bt.end; ++i) pair_one<V, E>(w.P, w.C, prm, i, w.dt);
  }
}

/// Batch K is the last of its colour (the batches of one colour share no particle, so only
/// the colour's last batch needs a barrier after it; a serial batch always has one).
bool ends_colour(const std::vector<Batch>& B, std::size_t k) { return k + 1 == B.size() || B[k + 1].colour != B[k].colour; }

template <law::Variant V, bool E>
void wall_batch(World& w, const law::Params& prm, const WallKin* wk, const Batch& bt, bool barrier) {
  if (bt.serial()) {
#pragma omp single nowait
    for (Index i = bt.begin; i < bt.end; ++i) wall_one<V, E>(w.P, w.WC, prm, wk, i, w.dt);
  } else {
#pragma omp for schedule(static) nowait
    for (Index i = bt.begin; i < bt.end; ++i) wall_one<V, E>(w.P, w.WC, prm, wk, i, w.dt);
  }
  if (barrier || bt.serial()) team_barrier();
}

}  // namespace

void zero_forces_omp(World& w) {
  ParticleStore& P = w.P;
  const Index n = static_cast<Index>(P.size());
#pragma omp for schedule(static)
  for (Index i = 0; i < n; ++i) { P.fx[i] = 0; P.fy[i] = 0; P.mz[i] = 0; }
}

// On the wide path the pass first copies each particle's x, y, vx, vy, ω into its 64-byte
// record of P.pair_state, which the blocks load whole (per block, one load per particle and a
// transpose instead of five gathers per side of the contacts). It sums each particle's
// forces in its 32-byte record of P.pair_sums (one 256-bit add per particle and contact
// instead of three scalar ones), then sets fx, fy, mz to the records and clears them for the
// next pass (records are zero between passes: they start zero when allocated, and are not
// state, so neither a checkpoint nor a reordering has other values). Bitwise the scalar path, which zeroes fx, fy, mz and adds the contacts to
// them: a record starts at +0 and takes the particle's contacts in the scalar loop's order,
// and a sum that starts from +0 is never −0 (x + (−x) = +0 when rounding to nearest), so
// (+0) + r = r. (No zeroing pass: the last loop sets the forces.)
void pair_forces_omp(World& w, const LawTable& lt, bool energy) {
  const std::vector<Batch>& B = w.C.batches;
  ParticleStore& P = w.P;
  const Index n = static_cast<Index>(P.size());
  const bool sums = wide::mode() != wide::Mode::Scalar;
  if (sums) {
    // the state records the blocks load (a copy: the blocks compute with the same values)
#pragma omp for schedule(static) nowait
    for (Index i = 0; i < n; ++i) {
      PairState& q = P.pair_state[i];
      q.x = P.x[i]; q.y = P.y[i]; q.vx = P.vx[i]; q.vy = P.vy[i]; q.w = P.w[i];
    }
    team_barrier();
  } else {
    zero_forces_omp(w);
  }
  const wide::PairColumns cols = pair_columns(w);
  for (std::size_t k = 0; k < B.size(); ++k) {
    const Batch& bt = B[k];
    const bool barrier = ends_colour(B, k) || bt.serial();
    with_variant(lt.variant[bt.key], energy, [&](auto vtag, auto etag) {
      pair_batch<decltype(vtag)::value, decltype(etag)::value>(w, cols, lt.params[bt.key], bt, barrier);
    });
  }
  if (sums) {
#pragma omp for schedule(static) nowait
    for (Index i = 0; i < n; ++i) {
      ForceSums& r = P.pair_sums[i];
      P.fx[i] = r.x; P.fy[i] = r.y; P.mz[i] = r.z;
      r = ForceSums{};
    }
    team_barrier();
  }
}

void wall_forces_omp(World& w, const LawTable& lt, const std::vector<WallKin>& wk, bool energy) {
  const std::vector<Batch>& B = w.WC.batches;
  for (std::size_t k = 0; k < B.size(); ++k) {
    const Batch& bt = B[k];
    const bool barrier = ends_colour(B, k);
    with_variant(lt.variant[bt.key], energy, [&](auto vtag, auto etag) {
      wall_batch<decltype(vtag)::value, decltype(etag)::value>(w, lt.params[bt.key], wk.data(), bt, barrier);
    });
  }
}

void wall_reactions(World& w) {
  for (Wall& W : w.walls) { W.F = {}; W.M = 0; }
  const WallContactStore& C = w.WC;
  for (std::size_t i = 0; i < C.size(); ++i) {
    Wall& W = w.walls[C.wall[i]];
    const V2 n = W.normal();
    add_reaction(W, {C.xc[i], C.yc[i]}, -(C.Fn[i] * n + C.Fs[i] * perp(n)));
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
