// A barrier for the threads of one OpenMP team, cheaper than the OpenMP barrier where a
// phase is short: one shared counter and a generation word, each on its own cache line. The
// last thread to arrive resets the counter and advances the generation (release); the others
// spin on the generation (acquire), so every write made before the barrier by any thread is
// visible after it to all. A waiter spins with the CPU's pause hint for kSpins rounds, then
// yields its core on each further round, so that a team with more threads than free cores
// still advances.
#pragma once
#include <atomic>
#include <cstdint>
#include <thread>

#include <omp.h>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace pm2d {

class SpinBarrier {
 public:
  /// Called by every thread of a team of NT threads (NT ≤ 1: returns at once).
  void wait(int nt) {
    if (nt <= 1) return;
    const std::uint32_t g = gen_.load(std::memory_order_acquire);
    if (count_.fetch_add(1, std::memory_order_acq_rel) == static_cast<std::uint32_t>(nt - 1)) {
      count_.store(0, std::memory_order_relaxed);
      gen_.store(g + 1, std::memory_order_release);
      return;
    }
    for (int spins = 0; gen_.load(std::memory_order_acquire) == g;) {
      if (spins < kSpins) {
        ++spins;
        relax();
      } else {
        std::this_thread::yield();
      }
    }
  }

 private:
  static constexpr int kSpins = 1 << 14;
  static void relax() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
  }
  alignas(64) std::atomic<std::uint32_t> count_{0};
  alignas(64) std::atomic<std::uint32_t> gen_{0};
};

/// The barrier of the current OpenMP team, for the step's phases (src/solver/step.cpp): one
/// process-wide SpinBarrier, which is enough because one team at a time runs a step (pm2d
/// nests no parallel regions and starts no other threads). Outside a parallel region, or in
/// a team of one thread, it returns at once.
inline void team_barrier() {
  static SpinBarrier b;
  b.wait(omp_get_num_threads());
}

}  // namespace pm2d
