// The wide pair batches (AVX2, four lanes, and AVX-512, eight) are bitwise the scalar kernel
// (src/forces/pair_wide.hpp), each lane count that the CPU has:
//  - contact by contact, on states drawn to reach every branch of the law (intact, softening,
//    just cracking, cracked, brittle, on the cap, open, ±0 forces), for every variant, with
//    and without the energy tally, on a batch whose size is not a multiple of four or eight;
//  - whole runs: the quick wall unreinforced and with L3 connectors (cracking, bars, plates)
//    and the tiny specimen with new contacts, at 1 and 2 threads, against the scalar path.
// On a CPU without AVX2 there is no wide path to compare and the tests are skipped; without
// AVX-512 only the four-lane path is compared.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <tuple>

#include "forces/forces.hpp"
#include "forces/pair_wide.hpp"
#include "solver/solver.hpp"
#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;

namespace {

/// Restores the path the process started with.
struct ModeGuard {
  wide::Mode old = wide::mode();
  ~ModeGuard() { wide::set_mode(old); }
};

/// The wide paths this CPU has, narrowest first.
std::vector<wide::Mode> wide_modes() {
  ModeGuard g;
  std::vector<wide::Mode> out;
  for (wide::Mode m : {wide::Mode::Avx2, wide::Mode::Avx512}) {
    wide::set_mode(m);
    if (wide::mode() == m) out.push_back(m);
  }
  return out;
}

/// n contacts between particles 2k and 2k+1 (one colour), states spread over the law's branches.
World random_scene(int n, std::uint64_t seed, bool brittle) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  World w;
  const double E = 1.2e9, sigma_t = 1.5e5, tau_c = 2.5e5;
  for (int k = 0; k < n; ++k) {
    const double d = 0.002 + 0.003 * U(rng), th = 6.283185307179586 * U(rng);
    const double strain = (U(rng) - 0.5) * 4e-4;
    const double xa = U(rng), ya = U(rng);
    const Index a = w.P.add(xa, ya, 0.5 * d, Material::Mortar, kNone);
    const Index b = w.P.add(xa + d * (1 + strain) * std::cos(th), ya + d * (1 + strain) * std::sin(th), 0.5 * d,
                            Material::Mortar, kNone);
    for (Index p : {a, b}) {
      w.P.vx[p] = (U(rng) - 0.5) * 2e-6;
      w.P.vy[p] = (U(rng) - 0.5) * 2e-6;
      w.P.w[p] = (U(rng) - 0.5) * 2e-3;
    }
    ContactStore& C = w.C;
    C.for_each_field([](const char*, auto& col, unsigned) { col.emplace_back(); });
    const std::size_t i = C.size() - 1;
    C.a[i] = a;
    C.b[i] = b;
    C.d0[i] = d;
    C.A[i] = d * 0.8 * (0.5 + U(rng));
    C.fa[i] = 0.3 + 0.4 * U(rng);
    const double kn = E * C.A[i] / d, u_pn = sigma_t / E * d, u_ps = tau_c / (0.3 * E) * d;
    // history around the peaks: below, between peak and ultimate, beyond; some exact zeros
    C.un[i] = (U(rng) - 0.4) * 4 * u_pn;
    C.us[i] = (U(rng) - 0.5) * 6 * u_ps;
    // ultimate opening / slip 2G/σ of table(): a third of the contacts near them, so some
    // crack on this step, others soften
    const double u_un = brittle ? u_pn : 2 * 12.0 / sigma_t, u_us = brittle ? u_ps : 2 * 60.0 / tau_c;
    const bool near = U(rng) < 0.35;
    C.un_max[i] = std::max(C.un[i], near ? (0.5 + 0.6 * U(rng)) * u_un : U(rng) * 8 * u_pn);
    C.us_max[i] = std::max(std::abs(C.us[i]), near ? (0.5 + 0.6 * U(rng)) * u_us : U(rng) * 8 * u_ps);
    if (near && U(rng) < 0.5) C.un[i] = C.un_max[i] * (0.999 + 0.002 * U(rng));
    const double r = U(rng);
    C.crack[i] = r < 0.7 ? law::kIntact : r < 0.85 ? law::kCrackTensile : law::kCrackShear;
    C.Fn[i] = r < 0.05 ? 0.0 : r < 0.08 ? -0.0 : kn * (U(rng) - 0.7) * 3 * u_pn;
    C.Fs[i] = r < 0.1 ? -0.0 : 0.3 * kn * (U(rng) - 0.5) * 3 * u_ps;
    if (U(rng) < 0.1) C.Fn[i] = -0.8e6 * C.A[i] * (1 + 0.1 * U(rng));  // at or beyond the cap
    C.dissipated[i] = U(rng) < 0.5 ? 0.0 : U(rng) * 1e-3;
    C.type.back() = ContactType::MM;
  }
  w.C.batches = {Batch{0, static_cast<Index>(n), 0, 0}};
  return w;
}

LawTable table(law::Variant v, bool brittle) {
  LawTable lt;
  for (int k = 0; k < kContactTypes; ++k) {
    lt.params[k] = law::make_params(1.2e9, 0.3, 1.5e5, 2.5e5, 0.6, brittle ? 1e-3 : 12.0, brittle ? 1e-3 : 60.0, 8e5);
    lt.variant[k] = v;
  }
  return lt;
}

template <class V>
bool same_bytes(const V& x, const V& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
}

/// Every column the pair batch writes, bitwise; names the first that differs.
/// Forces at a value no pair pass gives (the pass must set them, not add to them).
void poison_forces(World& w) {
  for (std::size_t i = 0; i < w.P.size(); ++i) { w.P.fx[i] = 1e300; w.P.fy[i] = -1e300; w.P.mz[i] = 7.0; }
}

std::string first_difference(const World& s, const World& v) {
  const ContactStore &a = s.C, &b = v.C;
  if (!same_bytes(a.Fn, b.Fn)) return "Fn";
  if (!same_bytes(a.Fs, b.Fs)) return "Fs";
  if (!same_bytes(a.un, b.un)) return "un";
  if (!same_bytes(a.us, b.us)) return "us";
  if (!same_bytes(a.un_max, b.un_max)) return "un_max";
  if (!same_bytes(a.us_max, b.us_max)) return "us_max";
  if (!same_bytes(a.crack, b.crack)) return "crack";
  if (!same_bytes(a.dissipated, b.dissipated)) return "dissipated";
  if (!same_bytes(s.P.fx, v.P.fx)) return "fx";
  if (!same_bytes(s.P.fy, v.P.fy)) return "fy";
  if (!same_bytes(s.P.mz, v.P.mz)) return "mz";
  return "";
}

std::string run_hash(const std::string& variant, const std::vector<std::string>& sets, int threads, int steps,
                     wide::Mode m) {
  ModeGuard g;
  wide::set_mode(m);
  Threads t(threads);
  World w = assemble(load_case(case_path(variant), sets));
  Solver s(w);
  s.set_parallel(true);
  for (int i = 0; i < steps; ++i) s.step();
  return state_hash(w);
}

const std::vector<std::string> kQuickWall = {
    "specimen.stone_radius_min=9e-3", "specimen.stone_radius_max=15e-3", "specimen.mortar_radius_min=2.2e-3",
    "specimen.mortar_radius_max=3.6e-3", "specimen.stone_area_fraction=0.60", "loading.rate=1e-6"};

}  // namespace

// The particle integrator's SIMD lanes against the scalar loop it replaced, written out here
// with the old sign function and compiled without vectorization: every result bitwise.
static __attribute__((optimize("no-tree-vectorize"))) void integrate_scalar_reference(ParticleStore& P, Real a, Real dt, bool grav) {
  auto sign = [](Real v) -> Real { return (v > 0) - (v < 0); };
  auto dof = [&](Real& q, Real& v, Real F, Real inv_m) {
    const Real Fd = -a * std::fabs(F) * sign(v);
    const Real v_old = v;
    v += dt * (F + Fd) * inv_m;
    q += dt * v;
    return Fd * 0.5 * (v_old + v);
  };
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Real fy = grav ? P.fy[i] - 9.81 * P.m[i] : P.fy[i];
    Real pw = dof(P.x[i], P.vx[i], P.fx[i], P.inv_m[i]);
    pw += dof(P.y[i], P.vy[i], fy, P.inv_m[i]);
    pw += dof(P.th[i], P.w[i], P.mz[i], P.inv_I[i]);
    P.e_damp[i] -= pw * dt;
  }
}

TEST(Wide, IntegratorLanesBitwiseTheScalarLoop) {
  World w = random_scene(501, 3, false);  // 1002 particles: a remainder for every lane count
  ParticleStore& P = w.P;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (std::size_t i = 0; i < P.size(); ++i) {
    // exact zeros of velocity and force of either sign (sign(±0) = 0), tiny and large values
    auto pick = [&](double scale) {
      const int k = static_cast<int>(rng() % 8);
      return k == 0 ? 0.0 : k == 1 ? -0.0 : k == 2 ? 1e-310 * U(rng) : scale * U(rng);
    };
    P.vx[i] = pick(1e-6); P.vy[i] = pick(1e-6); P.w[i] = pick(1e-3);
    P.fx[i] = pick(1e2); P.fy[i] = pick(1e2); P.mz[i] = pick(1e-1);
    P.m[i] = 1e-3 * (1.5 + U(rng)); P.inv_m[i] = 1.0 / P.m[i]; P.inv_I[i] = 1e4 * (1.5 + U(rng));
    P.e_damp[i] = 1e-9 * U(rng);
  }
  for (bool grav : {false, true}) {
    ParticleStore lanes = P, ref = P;
    integrate_particles_omp(lanes, 0.7, 1.0, grav);
    integrate_scalar_reference(ref, 0.7, 1.0, grav);
    for (auto [name, a, b] : {std::tuple{"x", &lanes.x, &ref.x}, {"y", &lanes.y, &ref.y}, {"theta", &lanes.th, &ref.th},
                              {"vx", &lanes.vx, &ref.vx}, {"vy", &lanes.vy, &ref.vy}, {"omega", &lanes.w, &ref.w},
                              {"e_damp", &lanes.e_damp, &ref.e_damp}})
      EXPECT_TRUE(same_bytes(*a, *b)) << name << ", gravity " << grav;
    // the damping acted (else the sign function was not exercised)
    std::size_t damped = 0;
    for (std::size_t i = 0; i < P.size(); ++i) damped += lanes.e_damp[i] != P.e_damp[i];
    EXPECT_GT(damped, P.size() / 2);
  }
}

TEST(Wide, EveryVariantAndBranchBitwiseTheScalarKernel) {
  const std::vector<wide::Mode> modes = wide_modes();
  if (modes.empty()) GTEST_SKIP() << "no AVX2 on this CPU: only the scalar path exists";
  for (wide::Mode m : modes) std::printf("comparing %s (%d lanes) with the scalar kernel\n", wide::mode_name(m), wide::lanes(m));
  ModeGuard g;
  for (wide::Mode mode : modes)
  for (bool brittle : {false, true})
    for (law::Variant v : {law::Variant::Elastic, law::Variant::Softening, law::Variant::SofteningCap,
                           law::Variant::Frictional})
      for (bool energy : {false, true}) {
        const World w0 = random_scene(1003, 7 + static_cast<int>(v) + 10 * brittle, brittle);
        const LawTable lt = table(v, brittle);
        World ws = w0, wv = w0;
        for (World* w : {&ws, &wv}) w->dt = 1.0;
        // 3 steps: the history evolves. The pass sets the forces (it is a step's first force
        // pass), so each starts on forces left at a value no pass could give.
        wide::set_mode(wide::Mode::Scalar);
        for (int rep = 0; rep < 3; ++rep) { poison_forces(ws); pair_forces_omp(ws, lt, energy); }
        wide::set_mode(mode);
        for (int rep = 0; rep < 3; ++rep) { poison_forces(wv); pair_forces_omp(wv, lt, energy); }
        EXPECT_EQ(first_difference(ws, wv), "") << wide::mode_name(mode) << ", variant " << static_cast<int>(v)
                                                 << ", brittle " << brittle << ", energy " << energy;
        // the wide pass leaves its records cleared for the next one
        std::size_t nonzero = 0;
        for (const ForceSums& r : wv.P.pair_sums) nonzero += r.x != 0 || r.y != 0 || r.z != 0 || r.spare != 0;
        EXPECT_EQ(nonzero, 0u) << wide::mode_name(mode);
        // the scene reaches the branches it is meant to (else the comparison proves little)
        if (v == law::Variant::Softening && !energy) {
          std::size_t cracked_now = 0, clipped = 0;
          for (std::size_t i = 0; i < w0.C.size(); ++i) {
            cracked_now += w0.C.crack[i] == law::kIntact && ws.C.crack[i] != law::kIntact;
            clipped += ws.C.Fn[i] == 0.0;
          }
          EXPECT_GT(cracked_now, 10u);
          EXPECT_GT(clipped, 10u);
        }
        if (v == law::Variant::SofteningCap && energy) {
          std::size_t on_cap = 0;
          for (std::size_t i = 0; i < ws.C.size(); ++i) on_cap += ws.C.Fn[i] == -8e5 * ws.C.A[i];
          EXPECT_GT(on_cap, 10u);
        }
      }
}

TEST(Wide, WholeRunsBitwiseTheScalarPath) {
  const std::vector<wide::Mode> modes = wide_modes();
  if (modes.empty()) GTEST_SKIP() << "no AVX2 on this CPU: only the scalar path exists";
  struct Scene {
    std::string variant;
    std::vector<std::string> sets;
    int steps;
  };
  std::vector<std::string> nc = {"materials.new_contacts=true", "loading.rate=1e-6"};
  const std::vector<Scene> scenes = {{"walls/urm.toml", kQuickWall, 1500},
                                     {"walls/l3-sb.toml", kQuickWall, 1500},
                                     {"quick/tiny.toml", nc, 1500}};
  for (const Scene& sc : scenes) {
    const std::string ref = run_hash(sc.variant, sc.sets, 1, sc.steps, wide::Mode::Scalar);
    for (wide::Mode m : modes) {
      EXPECT_EQ(run_hash(sc.variant, sc.sets, 1, sc.steps, m), ref) << sc.variant << ", " << wide::mode_name(m) << ", 1 thread";
      EXPECT_EQ(run_hash(sc.variant, sc.sets, 2, sc.steps, m), ref) << sc.variant << ", " << wide::mode_name(m) << ", 2 threads";
    }
    EXPECT_NE(run_hash(sc.variant, sc.sets, 1, 0, wide::Mode::Scalar), ref) << sc.variant << ": the run changed nothing";
  }
}
