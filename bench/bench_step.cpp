// Whole-step and kernel benchmarks (issue: coloured-batch OpenMP force loop).
//
//   BM_Step/<threads>             the full step (contacts + platens + integration), sorted
//   BM_StepUnsorted/<threads>     the same with particles in random memory order
//   BM_StepNewContacts/<threads>  the full step with materials.new_contacts = true (the list's
//                                 displacement check every step, its loops, its rebuilds): the
//                                 option's cost on an intact assembly, against BM_Step
//   BM_StepScalar/<threads>       BM_Step with the pair batches on the scalar kernel (the wide
//                                 batches' gain, src/forces/pair_wide.hpp; PM2D_SIMD=avx2
//                                 in the environment gives the four-lane path instead of eight)
//   BM_Kernel/<variant>           the zero pass and the pair loop, 1 thread, one law variant for all contacts
//   BM_KernelScalar/<variant>     the same on the scalar kernel
//   BM_Atomics/<threads>          alternative: uncoloured loop with `omp atomic` accumulation
//   BM_ThreadBuffers/<threads>    alternative: uncoloured loop into per-thread force buffers,
//                                 then a reduction over threads
//   BM_Barrier/<threads>          one OpenMP barrier
//   BM_TeamBarrier/<threads>      one barrier of the step's phases (core/spin_barrier.hpp: the
//                                 cost of a colour beyond its contacts)
//   BM_Triad/<threads>/<MiB>      the STREAM triad over arrays of MiB in all (the roofline's
//                                 bandwidths: 12 MiB in the L3, 768 MiB from DRAM)
//   BM_Colouring                  colouring time of the whole contact set
// Counter `updates/s` = (pair + wall contacts) per second; the first is the headline figure.
// Assembly: cases/bench/rect50k.toml (override with PM2D_BENCH_CASE=path), or a run's state
// from one of its checkpoints (PM2D_BENCH_CHECKPOINT=path: loaded and partly damaged, as a
// real run steps it; the whole-step and kernel benchmarks start from it).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cstdlib>
#include <memory>
#include <numeric>
#include <random>
#include <vector>

#include "core/spin_barrier.hpp"
#include "forces/forces.hpp"
#include "forces/pair_wide.hpp"
#include "io/case_file.hpp"
#include "io/checkpoint.hpp"
#include "modules/new_contacts/new_contacts.hpp"
#include "scene/assemble.hpp"
#include "solver/solver.hpp"

using namespace pm2d;

namespace {

std::string bench_case() {
  const char* env = std::getenv("PM2D_BENCH_CASE");
  return env ? env : std::string(PM2D_CASES_DIR) + "/bench/rect50k.toml";
}

const World& base_world() {
  static std::unique_ptr<World> w;
  if (!w) {
    if (const char* ck = std::getenv("PM2D_BENCH_CHECKPOINT")) {
      w = std::make_unique<World>();
      RunState st;
      load_checkpoint(ck, *w, st);
    } else {
      w = std::make_unique<World>(assemble(load_case(bench_case())));
    }
  }
  return *w;
}

/// A copy with particles in random memory order (contacts remapped and recoloured).
World unsorted(const World& src) {
  World w = src;
  const std::size_t n = w.P.size();
  std::vector<Index> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937_64 rng(5);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<Index> inv(n);
  for (std::size_t i = 0; i < n; ++i) inv[perm[i]] = static_cast<Index>(i);
  permute_store(w.P, perm);
  for (auto& a : w.C.a) a = inv[a];
  for (auto& b : w.C.b) b = inv[b];
  for (auto& p : w.WC.p) p = inv[p];
  // Keep each contact's (a, b) orientation; restore contact order by the new particle index.
  std::vector<Index> cp(w.C.size());
  std::iota(cp.begin(), cp.end(), 0);
  std::sort(cp.begin(), cp.end(), [&](Index x, Index y) { return w.C.a[x] < w.C.a[y]; });
  permute_store(w.C, cp);
  colour_contacts(w);
  return w;
}

void set_counters(benchmark::State& st, const World& w) {
  const double per_iter = static_cast<double>(w.C.size() + w.WC.size());
  st.counters["updates/s"] = benchmark::Counter(per_iter, benchmark::Counter::kIsIterationInvariantRate);
  st.counters["particles"] = static_cast<double>(w.P.size());
  st.counters["contacts"] = static_cast<double>(w.C.size());
  st.counters["batches"] = static_cast<double>(w.C.batches.size());
  st.counters["colours"] = w.stats.colours;
  st.counters["overflow"] = static_cast<double>(w.stats.overflow);
  st.counters["threads"] = omp_get_max_threads();
}

void run_steps(benchmark::State& st, World& w) {
  omp_set_num_threads(static_cast<int>(st.range(0)));
  Solver s(w);
  for (int i = 0; i < 20; ++i) s.step();  // warm-up: contacts loaded, caches warm
  for (auto _ : st) s.step();
  set_counters(st, w);
}

void BM_Step(benchmark::State& st) {
  World w = base_world();
  run_steps(st, w);
  st.SetLabel(wide::mode_name(wide::mode()));
}
BENCHMARK(BM_Step)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The same step with the pair batches forced onto the scalar kernel (PM2D_SIMD=off):
/// BM_Step / BM_StepScalar is what the wide batches give, measured in one run.
void BM_StepScalar(benchmark::State& st) {
  const wide::Mode old = wide::mode();
  wide::set_mode(wide::Mode::Scalar);
  World w = base_world();
  run_steps(st, w);
  wide::set_mode(old);
}
BENCHMARK(BM_StepScalar)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StepNewContacts(benchmark::State& st) {
  static std::unique_ptr<World> base;
  if (!base) {
    Case cs = load_case(bench_case());
    cs.materials.new_contacts = true;
    base = std::make_unique<World>(assemble(cs));
  }
  World w = *base;
  run_steps(st, w);
  st.counters["new_candidates"] = static_cast<double>(w.modules.find<NewContacts>()->pairs.size() + w.modules.find<NewContacts>()->walls.size());
  st.counters["rebuilds"] = static_cast<double>(w.modules.find<NewContacts>()->rebuilds());
}
BENCHMARK(BM_StepNewContacts)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StepUnsorted(benchmark::State& st) {
  World w = unsorted(base_world());
  run_steps(st, w);
}
BENCHMARK(BM_StepUnsorted)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void kernel(benchmark::State& st, wide::Mode m) {
  const wide::Mode old = wide::mode();
  wide::set_mode(m);
  omp_set_num_threads(1);
  World w = base_world();
  Solver s(w);
  for (int i = 0; i < 20; ++i) s.step();
  LawTable lt = s.laws();
  const auto v = static_cast<law::Variant>(st.range(0));
  for (auto& x : lt.variant) x = v;
  for (auto _ : st) {
    pair_forces_omp(w, lt, true);
  }
  st.counters["ns/contact"] = benchmark::Counter(static_cast<double>(w.C.size()),
                                                 benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  st.SetLabel(v == law::Variant::Elastic ? "elastic" : v == law::Variant::Softening ? "softening"
              : v == law::Variant::SofteningCap ? "softening+cap" : "frictional");
  wide::set_mode(old);
}
void BM_Kernel(benchmark::State& st) { kernel(st, wide::mode()); }
void BM_KernelScalar(benchmark::State& st) { kernel(st, wide::Mode::Scalar); }
BENCHMARK(BM_Kernel)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KernelScalar)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// Alternatives to colouring, for comparison: same kernel, different accumulation.
template <bool Atomic>
void alt_pair_forces(World& w, const LawTable& lt, std::vector<std::vector<Real>>& buf) {
  ParticleStore& P = w.P;
  ContactStore& C = w.C;
  const Index nc = static_cast<Index>(C.size()), np = static_cast<Index>(P.size());
#pragma omp parallel
  {
    const int t = omp_get_thread_num();
    Real* fx = nullptr; Real* fy = nullptr; Real* mz = nullptr;
    if constexpr (!Atomic) {
      fx = buf[3 * t].data(); fy = buf[3 * t + 1].data(); mz = buf[3 * t + 2].data();
      std::fill(fx, fx + np, 0.0); std::fill(fy, fy + np, 0.0); std::fill(mz, mz + np, 0.0);
    }
#pragma omp for schedule(static)
    for (Index i = 0; i < nc; ++i) {
      const int k = static_cast<int>(C.type[i]);
      PairOut o;
      with_variant(lt.variant[k], true, [&](auto vt, auto et) {
        o = pair_eval<decltype(vt)::value, decltype(et)::value>(P, C, lt.params[k], i, w.dt);
      });
      const Index a = C.a[i], b = C.b[i];
      if constexpr (Atomic) {
#pragma omp atomic
        P.fx[a] += o.F.x;
#pragma omp atomic
        P.fy[a] += o.F.y;
#pragma omp atomic
        P.mz[a] += o.mA;
#pragma omp atomic
        P.fx[b] -= o.F.x;
#pragma omp atomic
        P.fy[b] -= o.F.y;
#pragma omp atomic
        P.mz[b] += o.mB;
      } else {
        fx[a] += o.F.x; fy[a] += o.F.y; mz[a] += o.mA;
        fx[b] -= o.F.x; fy[b] -= o.F.y; mz[b] += o.mB;
      }
    }
    if constexpr (!Atomic) {
      const int nt = omp_get_num_threads();
#pragma omp for schedule(static)
      for (Index p = 0; p < np; ++p) {
        Real sx = 0, sy = 0, sm = 0;
        for (int q = 0; q < nt; ++q) { sx += buf[3 * q][p]; sy += buf[3 * q + 1][p]; sm += buf[3 * q + 2][p]; }
        P.fx[p] += sx; P.fy[p] += sy; P.mz[p] += sm;
      }
    }
  }
}

template <bool Atomic>
void BM_Alt(benchmark::State& st) {
  const int nt = static_cast<int>(st.range(0));
  omp_set_num_threads(nt);
  World w = base_world();
  Solver s(w);
  for (int i = 0; i < 20; ++i) s.step();
  std::vector<std::vector<Real>> buf(3 * static_cast<std::size_t>(nt), std::vector<Real>(w.P.size()));
  for (auto _ : st) alt_pair_forces<Atomic>(w, s.laws(), buf);
  st.counters["updates/s"] = benchmark::Counter(static_cast<double>(w.C.size()), benchmark::Counter::kIsIterationInvariantRate);
}
void BM_Atomics(benchmark::State& st) { BM_Alt<true>(st); }
void BM_ThreadBuffers(benchmark::State& st) { BM_Alt<false>(st); }
BENCHMARK(BM_Atomics)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ThreadBuffers)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The coloured pair loop alone, for a like-for-like comparison with the alternatives.
void BM_ColouredPairs(benchmark::State& st) {
  omp_set_num_threads(static_cast<int>(st.range(0)));
  World w = base_world();
  Solver s(w);
  for (int i = 0; i < 20; ++i) s.step();
  for (auto _ : st) {
#pragma omp parallel
    {
      pair_forces_omp(w, s.laws(), true);
    }
  }
  st.counters["updates/s"] = benchmark::Counter(static_cast<double>(w.C.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ColouredPairs)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// What a colour costs beyond its contacts: one OpenMP barrier per colour and step. 1,000
// barriers per iteration inside one parallel region (the step's colour passes run inside
// one region, src/solver/step.cpp); `s/barrier` is the time of one, against which a
// colouring with fewer colours saves (colours − fewer colours) barriers per step.
void BM_Barrier(benchmark::State& st) {
  omp_set_num_threads(static_cast<int>(st.range(0)));
  constexpr int kBarriers = 1000;
  for (auto _ : st) {
#pragma omp parallel
    for (int k = 0; k < kBarriers; ++k) {
#pragma omp barrier
    }
  }
  st.counters["s/barrier"] = benchmark::Counter(kBarriers, benchmark::Counter::kIsIterationInvariantRate |
                                                              benchmark::Counter::kInvert);
}
BENCHMARK(BM_Barrier)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The step phases' barrier (core/spin_barrier.hpp), the same way.
void BM_TeamBarrier(benchmark::State& st) {
  omp_set_num_threads(static_cast<int>(st.range(0)));
  constexpr int kBarriers = 1000;
  for (auto _ : st) {
#pragma omp parallel
    for (int k = 0; k < kBarriers; ++k) team_barrier();
  }
  st.counters["s/barrier"] = benchmark::Counter(kBarriers, benchmark::Counter::kIsIterationInvariantRate |
                                                              benchmark::Counter::kInvert);
}
BENCHMARK(BM_TeamBarrier)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The machine's bandwidth for the roofline (docs/results/performance.md): the STREAM triad
// a = b + 3 c over three arrays of MiB/3 each, counted as STREAM counts it (two arrays read,
// one written, 24 B per element; the write-allocate read is not counted). 12 MiB fits the L3
// of the development machines, 768 MiB does not (DRAM).
void BM_Triad(benchmark::State& st) {
  omp_set_num_threads(static_cast<int>(st.range(0)));
  const std::size_t n = (static_cast<std::size_t>(st.range(1)) << 20) / (3 * sizeof(double));
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  const auto len = static_cast<std::ptrdiff_t>(n);
  for (auto _ : st) {
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < len; ++i) a[i] = b[i] + 3.0 * c[i];
    benchmark::ClobberMemory();
  }
  st.counters["bytes/s"] = benchmark::Counter(static_cast<double>(3 * n * sizeof(double)),
                                              benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Triad)->Args({1, 12})->Args({2, 12})->Args({1, 768})->Args({2, 768})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Colouring(benchmark::State& st) {
  const World& w0 = base_world();
  for (auto _ : st) {
    World w = w0;
    colour_contacts(w);
    benchmark::DoNotOptimize(w.C.batches.data());
  }
  st.counters["contacts"] = static_cast<double>(w0.C.size());
}
BENCHMARK(BM_Colouring)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
