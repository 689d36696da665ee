// The wide pair kernel, written once for any lane count: included by pair_wide.cpp inside
// each instruction set's `#pragma GCC target` region and namespace, after that namespace's
// lane type `L` (L::W lanes of doubles, their masks, loads, gathers; see pair_wide.cpp).
// Lane by lane it performs the operations of pair_eval + law::update in their order.

using vd = typename L::vd;
using vmask = typename L::mask;

/// detail::damage_1d lane by lane: 0 up to u_p, 1 when brittle, else min(1, (u−u_p)/(u_u−u_p)).
/// The caller uses the result only in the `intact` lanes, so the division is done only when
/// an intact lane needs it (neither u ≤ u_p nor u_u ≤ u_p, NaN included): in the common
/// block of contacts below their peak opening or cracked, none does, and the lanes the
/// caller uses get the same bits either way.
inline vd damage_1d(vd u, vd up, vd uu, vmask intact) {
  const vd one = L::set1(1.0), zero = L::zero();
  const vmask below = L::le(u, up), brittle = L::le(uu, up);
  vd r = one;
  if (L::bits(L::andnot(L::or_(below, brittle), intact))) r = L::min(one, L::div(L::sub(u, up), L::sub(uu, up)));
  r = L::sel(brittle, one, r);
  return L::sel(below, zero, r);
}

template <law::Variant V, bool E>
[[gnu::always_inline]] inline void block(const PairColumns& c, const law::Params& p, Index i, vd dt) {
  using law::Variant;
  constexpr int W = L::W;
  const typename L::index ia = L::load_index(c.a + i), ib = L::load_index(c.b + i);
  // kin::pair_frame
  // the two particles' x, y, vx, vy, ω from their state records (one cache line each)
  vd xA, yA, vxA, vyA, wA, xB, yB, vxB, vyB, wB;
  L::load_states(c.state, c.a + i, ia, xA, yA, vxA, vyA, wA);
  L::load_states(c.state, c.b + i, ib, xB, yB, vxB, vyB, wB);
  const vd dxx = L::sub(xB, xA), dxy = L::sub(yB, yA);
  const vd dist = L::sqrt(L::add(L::mul(dxx, dxx), L::mul(dxy, dxy)));
  const vd inv = L::div(L::set1(1.0), dist);
  const vd nx = L::mul(inv, dxx), ny = L::mul(inv, dxy);
  const vd tx = L::neg(ny), ty = nx;
  const vd fa = L::load(c.fa + i);
  const vd rAx = L::mul(fa, dxx), rAy = L::mul(fa, dxy);
  const vd rBx = L::sub(rAx, dxx), rBy = L::sub(rAy, dxy);
  // (vB + ω_B × r_B) − (vA + ω_A × r_A), ω × r = (−ω r_y, ω r_x)
  const vd vBx = L::add(vxB, L::mul(L::neg(wB), rBy));
  const vd vBy = L::add(vyB, L::mul(wB, rBx));
  const vd vAx = L::add(vxA, L::mul(L::neg(wA), rAy));
  const vd vAy = L::add(vyA, L::mul(wA, rAx));
  const vd vrx = L::sub(vBx, vAx), vry = L::sub(vBy, vAy);
  const vd dun = L::mul(L::add(L::mul(vrx, nx), L::mul(vry, ny)), dt);
  const vd dus = L::mul(L::add(L::mul(vrx, tx), L::mul(vry, ty)), dt);

  // law::update
  const vd A = L::load(c.A + i), d = L::load(c.d0 + i);
  const vd kn = L::div(L::mul(L::set1(p.E_bar), A), d);
  const vd ks = L::mul(L::set1(p.alpha), kn);
  const vd Fn_old = L::load(c.Fn + i), Fs_old = L::load(c.Fs + i);
  const vd Fn_tr = L::add(Fn_old, L::mul(kn, dun));
  const vd Fs_tr = L::add(Fs_old, L::mul(ks, dus));
  const vd un = L::add(L::load(c.un + i), dun);
  const vd us = L::add(L::load(c.us + i), dus);
  const vd un_max = L::max(L::load(c.un_max + i), un);
  const vd us_max = L::max(L::load(c.us_max + i), L::abs(us));
  L::store(c.un + i, un);
  L::store(c.us + i, us);
  L::store(c.un_max + i, un_max);
  L::store(c.us_max + i, us_max);

  const vd zero = L::zero(), one = L::set1(1.0);
  vd Fn = Fn_tr, Fs = Fs_tr;
  if constexpr (V == Variant::Frictional) {
    Fn = L::min(Fn, zero);
    const vd Fs_max = L::mul(L::set1(p.mu), L::max(zero, L::neg(Fn)));
    Fs = L::min(L::max(Fs, L::neg(Fs_max)), Fs_max);
  } else if constexpr (V != Variant::Elastic) {
    // intact lanes take the damage, the others D = 1
    const vmask intact = L::intact(c.crack + i);
    const vd Dn = damage_1d(un_max, L::mul(L::set1(p.eps_pn), d), L::set1(p.u_un), intact);
    const vd Ds = damage_1d(us_max, L::mul(L::set1(p.eps_ps), d), L::set1(p.u_us), intact);
    const vd Dsum = L::min(one, L::add(Dn, Ds));
    const vd D = L::sel(intact, Dsum, one);
    const int now_bits = L::bits(L::and_(intact, L::ge(Dsum, one)));
    if (now_bits) {
      const int tens_bits = L::bits(L::ge(Dn, Ds));
      for (int l = 0; l < W; ++l)
        if (now_bits >> l & 1) c.crack[i + l] = (tens_bits >> l & 1) ? law::kCrackTensile : law::kCrackShear;
    }
    const vd keep = L::sub(one, D);
    Fn = L::min(Fn, L::mul(L::mul(keep, L::set1(p.sigma_t)), A));
    if constexpr (V == Variant::SofteningCap) Fn = L::max(Fn, L::mul(L::set1(-p.cap_stress), A));
    const vd Fs_max = L::add(L::mul(L::mul(keep, L::set1(p.tau_c)), A), L::mul(L::set1(p.mu), L::max(zero, L::neg(Fn))));
    Fs = L::min(L::max(Fs, L::neg(Fs_max)), Fs_max);
  }
  L::store(c.Fn + i, Fn);
  L::store(c.Fs + i, Fs);
  if constexpr (E) {
    vd e = zero;
    if constexpr (V != Variant::Elastic) {
      // The return mapping's dissipation, only in the lanes it clipped; its divisions only
      // when a lane of the block clipped (the lanes' bits are the same either way).
      const vd half = L::set1(0.5);
      const vmask clip_n = L::neq(Fn, Fn_tr), clip_s = L::neq(Fs, Fs_tr);
      if (L::bits(clip_n)) {
        const vd en = L::div(L::mul(L::mul(half, L::add(Fn_old, Fn)), L::sub(Fn_tr, Fn)), kn);
        e = L::sel(clip_n, L::add(e, en), e);
      }
      if (L::bits(clip_s)) {
        const vd es = L::div(L::mul(L::mul(half, L::add(Fs_old, Fs)), L::sub(Fs_tr, Fs)), ks);
        e = L::sel(clip_s, L::add(e, es), e);
      }
    }
    L::store(c.dissipated + i, L::add(L::load(c.dissipated + i), e));
  }

  // kin::force_on_A, the moments, and pair_apply (2W distinct particles)
  const vd Fx = L::add(L::mul(Fn, nx), L::mul(Fs, tx));
  const vd Fy = L::add(L::mul(Fn, ny), L::mul(Fs, ty));
  const vd mA = L::sub(L::mul(rAx, Fy), L::mul(rAy, Fx));
  const vd mB = L::neg(L::sub(L::mul(rBx, Fy), L::mul(rBy, Fx)));
  // pair_apply: fx[a] += Fx, fy[a] += Fy, mz[a] += mA, fx[b] −= Fx, fy[b] −= Fy, mz[b] += mB,
  // as x + (−y), which IEEE 754 defines x − y to be; one record add per particle
  L::add_sums(c.sums, c.a + i, Fx, Fy, mA);
  L::add_sums(c.sums, c.b + i, L::neg(Fx), L::neg(Fy), mB);
}

template <law::Variant V, bool E>
void range(const PairColumns& c, const law::Params& p, Index begin, Index end, Real dt) {
  const vd vdt = L::set1(dt);
  for (Index i = begin; i + L::W <= end; i += L::W) block<V, E>(c, p, i, vdt);
}
