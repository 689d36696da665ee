// Stateless particle–particle contact law (docs/model.md §2.2–2.4, §2.6). Header-only, std only.
//
// One function, `law::update<V, Energy>`, serves the coloured batch loop, the serial
// reference loop, the unit tests and the microbenchmarks (docs/architecture.md lesson 4). The variant V
// and the energy flag are template parameters, so the batch loop picks them once per batch
// and the inner loop has no switch on the variant (lesson 5).
//
//   Elastic       §2.2 only: no strength limits at all.
//   Softening     §2.3–2.4: tension cut-off, Mohr–Coulomb shear, bilinear softening by damage.
//   SofteningCap  as Softening plus the compressive cap F_c = σ_c A_c (perfectly plastic).
//   Frictional    plate, platen-if-frictional and unbonded contacts: compression only,
//                 no cohesion, |F_s| ≤ μ|F_n|.
//
// Order of operations inside one step (chosen so that the force after each step lies
// exactly on the bilinear envelope at the *current* displacement; then the trapezoidal
// work of a full tensile softening is G_n A_c up to the two kinks, an O(k Δu²) error,
// instead of the O(F_t0 Δu) error of a damage that lags one step behind):
//   1. elastic trial   F_n += k_n Δu_n, F_s += k_s Δu_s                      (§2.2)
//   2. history         u_n += Δu_n, u_s += Δu_s, u_n,max, |u_s|_max          (§2.4)
//   3. damage          D_n, D_s from the maxima just updated, D = min(1, D_n + D_s);
//                      crack type recorded the step D first reaches 1        (§2.4)
//   4. return mapping  normal: F_n ≤ F_t = (1−D)F_t0, cap F_n ≥ −F_c; then shear with the
//                      mapped F_n: |F_s| ≤ C + μ max(0, −F_n), C = (1−D)C_0  (§2.4)
// A cracked contact (D = 1) is the same mapping with F_t = C = 0, i.e. F_n = min(0, F_n),
// |F_s| ≤ μ|F_n|; no separate branch is needed.
//
// Decisions (the [choice]s of docs/model.md §2.4):
//  - Brittle fallback (u_u ≤ u_p, §2.4): D jumps from 0 to 1 as soon as u_max > u_p
//    (strictly), which avoids the 0/0 of the damage formula. Checked per contact, because
//    u_p = σ_t d/Ē depends on d while Params are batch constants.
//  - σ_t ≤ 0 (or G ≤ 0) gives u_u = 0, i.e. brittle: any opening beyond 0 cracks.
//  - The compressive cap is not degraded by damage and stays on after cracking.
//  - SofteningCap with σ_c ≤ 0 behaves as Softening (`Params::cap_stress` is +inf).
//  - u_n, u_s and their maxima are accumulated by every variant (cheap, keeps the history
//    columns meaningful); only the softening variants read them. Frictional and Elastic
//    never set `crack`.
//  - A cracked contact is incremental like an intact one (literal §2.4): after opening it
//    carries compression as soon as it starts to close again, i.e. it recloses at the
//    current position, not where its faces separated. Gap tracking would need one more
//    history column (the closing point); not done here.
//  - Damage is driven by the accumulated (total) opening, literally as §2.4 says, not by
//    the opening beyond a plastic offset. So after crushing on the cap (u_n < 0 permanently)
//    the contact reaches F_t0 in tension while u_n is still negative and then holds a
//    tensile plateau without damage until u_n passes u_pn: extra dissipation after crushing.
//  - Dissipation (Energy = true) is defined as the trapezoidal work ½(F_old + F_new)Δu
//    minus the change of the stored energy ½F²/k, normal plus shear. Writing the trial as
//    F_tr = F_old + kΔu and the return-mapping correction as δ = F_tr − F_new, that
//    difference is, exactly in algebra,  ½(F_old + F_new) δ / k.  This form is used: it is
//    exactly 0.0 in floating point on every step the mapping does not clip, and it sums
//    with the stored energy to the trapezoidal work, so the energy balance telescopes.
//    Like any trapezoidal estimate it can be slightly negative on a step that crosses a
//    kink (e.g. a cracked contact going from compression to open in one large step).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace pm2d::law {

enum class Variant { Elastic, Softening, SofteningCap, Frictional };

/// Batch-constant parameters of one material (no dependence on contact geometry).
/// 88 bytes; one instance per material and batch, not per contact.
struct Params {
  double E_bar = 0;    ///< Pa, k_n = Ē A_c / d                              (§2.2)
  double alpha = 0;    ///< k_s / k_n
  double sigma_t = 0;  ///< Pa, F_t0 = σ_t A_c                                (§2.3)
  double tau_c = 0;    ///< Pa, C_0 = τ_c A_c
  double mu = 0;       ///< friction coefficient
  double sigma_c = 0;  ///< Pa, cap F_c = σ_c A_c; ≤ 0: no cap
  double u_un = 0;     ///< m, ultimate opening 2G_n/σ_t                      (§2.4)
  double u_us = 0;     ///< m, ultimate slip 2G_s/τ_c
  double eps_pn = 0;   ///< σ_t/Ē: peak opening u_pn = F_t0/k_n = eps_pn d
  double eps_ps = 0;   ///< τ_c/(αĒ): peak slip u_ps = C_0/k_s = eps_ps d
  double cap_stress = std::numeric_limits<double>::infinity();  ///< σ_c if > 0, else +inf
};

inline Params make_params(double E_bar, double alpha, double sigma_t, double tau_c, double mu,
                          double G_n, double G_s, double sigma_c) {
  Params p;
  p.E_bar = E_bar;
  p.alpha = alpha;
  p.sigma_t = sigma_t;
  p.tau_c = tau_c;
  p.mu = mu;
  p.sigma_c = sigma_c;
  // §2.4: area of the force–displacement triangle ½ F_0 u_u = G A_c  ⇒  u_u = 2G/σ.
  p.u_un = (sigma_t > 0 && G_n > 0) ? 2.0 * G_n / sigma_t : 0.0;
  p.u_us = (tau_c > 0 && G_s > 0) ? 2.0 * G_s / tau_c : 0.0;
  p.eps_pn = sigma_t / E_bar;
  p.eps_ps = tau_c / (alpha * E_bar);
  p.cap_stress = sigma_c > 0 ? sigma_c : std::numeric_limits<double>::infinity();
  return p;
}

/// The softening variant a material needs: with a cap if σ_c > 0.
inline constexpr Variant softening_variant(const Params& p) {
  return p.sigma_c > 0 ? Variant::SofteningCap : Variant::Softening;
}

/// Per-contact history. In the contact store these are SoA columns; the caller loads them
/// into this struct and stores them back: 6 doubles + 1 byte = 49 bytes per contact in SoA
/// (56 as this padded struct, which lives only in registers / on the stack).
struct State {
  double Fn = 0, Fs = 0;          ///< N, F_n > 0 tension; F_s in the contact's tangent frame
  double un = 0, us = 0;          ///< m, accumulated relative opening / slip at the contact
  double un_max = 0, us_max = 0;  ///< m, largest opening, largest |slip| ever reached
  std::uint8_t crack = 0;         ///< 0 intact, 1 cracked tensile, 2 cracked shear
};

inline constexpr std::uint8_t kIntact = 0, kCrackTensile = 1, kCrackShear = 2;

struct Stiffness {
  double kn, ks;
};
/// §2.2: k_n = Ē A_c / d, k_s = α k_n.
inline Stiffness stiffness(const Params& p, double A, double d) {
  const double kn = p.E_bar * A / d;
  return {kn, p.alpha * kn};
}

/// Characteristic displacements of one contact (§2.4), brittle fallback applied.
struct Envelope {
  double u_pn, u_un, u_ps, u_us;
  bool brittle_n, brittle_s;
};
inline Envelope envelope(const Params& p, double d) {
  Envelope e;
  e.u_pn = p.eps_pn * d;
  e.u_ps = p.eps_ps * d;
  e.brittle_n = p.u_un <= e.u_pn;
  e.brittle_s = p.u_us <= e.u_ps;
  e.u_un = e.brittle_n ? e.u_pn : p.u_un;
  e.u_us = e.brittle_s ? e.u_ps : p.u_us;
  return e;
}

namespace detail {
/// One damage component of §2.4: clamp((u_max − u_p)/(u_u − u_p), 0, 1); brittle (u_u ≤ u_p):
/// 0 up to u_p, then 1. The common intact case costs one compare and no division.
inline double damage_1d(double u_max, double u_p, double u_u) {
  if (u_max <= u_p) return 0.0;
  if (u_u <= u_p) return 1.0;
  return std::min(1.0, (u_max - u_p) / (u_u - u_p));
}
}  // namespace detail

struct Damage {
  double Dn, Ds, D;
};
/// §2.4 damage from the history maxima. A cancels out of u_p (u_pn = σ_t d/Ē); it is kept
/// in the signature so that every helper takes the same geometry (A, d). A cracked contact
/// reports D = 1 whatever its maxima.
inline Damage damage(const Params& p, [[maybe_unused]] double A, double d, const State& s) {
  const double Dn = detail::damage_1d(s.un_max, p.eps_pn * d, p.u_un);
  const double Ds = detail::damage_1d(s.us_max, p.eps_ps * d, p.u_us);
  const double D = s.crack != kIntact ? 1.0 : std::min(1.0, Dn + Ds);
  return {Dn, Ds, D};
}

/// Stored elastic energy ½F_n²/k_n + ½F_s²/k_s (J).
inline double elastic_energy(const Params& p, double A, double d, const State& s) {
  const Stiffness k = stiffness(p, A, d);
  // k_s = 0 (α = 0): no shear spring, no shear energy (not 0/0).
  return 0.5 * s.Fn * s.Fn / k.kn + (k.ks > 0 ? 0.5 * s.Fs * s.Fs / k.ks : 0.0);
}

/// One step of the contact law. dun, dus: relative displacement increments at the contact
/// point (dun > 0 opens); A = A_c, d = initial centre distance (or centre-to-plate distance).
/// Returns the energy dissipated in this step when Energy = true (see the header), else 0.
template <Variant V, bool Energy = false>
inline double update(const Params& p, double A, double d, double dun, double dus, State& s) {
  const double kn = p.E_bar * A / d;
  const double ks = p.alpha * kn;

  // 1. Elastic trial (§2.2).
  const double Fn_old = s.Fn, Fs_old = s.Fs;
  const double Fn_tr = Fn_old + kn * dun;
  const double Fs_tr = Fs_old + ks * dus;

  // 2. History (§2.4): accumulated displacements and their maxima, before the damage.
  s.un += dun;
  s.us += dus;
  s.un_max = std::max(s.un_max, s.un);
  s.us_max = std::max(s.us_max, std::abs(s.us));

  double Fn = Fn_tr, Fs = Fs_tr;
  if constexpr (V == Variant::Elastic) {
    // No limits at all.
  } else if constexpr (V == Variant::Frictional) {
    // Compression only, no cohesion.
    Fn = std::min(Fn, 0.0);
    const double Fs_max = p.mu * std::max(0.0, -Fn);  // +0.0 when open (no −0.0 in the state)
    Fs = std::min(std::max(Fs, -Fs_max), Fs_max);
  } else {
    // 3. Damage from the maxima just updated (§2.4).
    double D = 1.0;
    if (s.crack == kIntact) {
      const double Dn = detail::damage_1d(s.un_max, p.eps_pn * d, p.u_un);
      const double Ds = detail::damage_1d(s.us_max, p.eps_ps * d, p.u_us);
      D = std::min(1.0, Dn + Ds);
      if (D >= 1.0) s.crack = Dn >= Ds ? kCrackTensile : kCrackShear;
    }
    // 4. Return mapping (§2.4). With D = 1 this is the cracked law.
    const double keep = 1.0 - D;
    Fn = std::min(Fn, keep * p.sigma_t * A);  // tension cut-off F_t = (1−D)F_t0
    if constexpr (V == Variant::SofteningCap) {
      Fn = std::max(Fn, -p.cap_stress * A);  // plateau at −F_c; +inf cap: no-op
    }
    const double Fs_max = keep * p.tau_c * A + p.mu * std::max(0.0, -Fn);  // Mohr–Coulomb
    Fs = std::min(std::max(Fs, -Fs_max), Fs_max);
  }
  s.Fn = Fn;
  s.Fs = Fs;

  if constexpr (Energy && V != Variant::Elastic) {
    // ½(F_old+F_new)Δu − Δ(½F²/k) = ½(F_old+F_new)(F_tr−F_new)/k, per direction. A direction
    // the mapping did not clip contributes exactly 0, so its division is skipped (most
    // contacts on most steps): the same sum up to the sign of a zero term, and the
    // accumulators start at +0, so the tallies are bitwise those of the unbranched form.
    double e = 0.0;
    if (Fn != Fn_tr) e += 0.5 * (Fn_old + Fn) * (Fn_tr - Fn) / kn;
    if (Fs != Fs_tr) e += 0.5 * (Fs_old + Fs) * (Fs_tr - Fs) / ks;
    return e;
  } else {
    return 0.0;
  }
}

/// Gerschgorin stiffness bounds of one contact for density scaling / critical timestep
/// (§2.6): translation of each particle, rotation of A and of B.
struct StiffnessBounds {
  double kt;       ///< 2 (k_n + k_s), for each of the two particles
  double ktheta_A; ///< k_s d_A (d_A + d_B)
  double ktheta_B; ///< k_s d_B (d_A + d_B)
};
inline constexpr StiffnessBounds contact_stiffness_bounds(double kn, double ks, double dA,
                                                          double dB) {
  const double dd = dA + dB;
  return {2.0 * (kn + ks), ks * dA * dd, ks * dB * dd};
}

}  // namespace pm2d::law
