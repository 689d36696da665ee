// The step's team barrier (core/spin_barrier.hpp): no thread leaves a barrier before every
// thread of its team has arrived, everything written before it is seen after it, and a team
// of more threads than cores still advances (the waiters yield). The phases of the step rely
// on exactly this (src/solver/step.cpp).
#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <vector>

#include "core/spin_barrier.hpp"

using namespace pm2d;

namespace {

/// ROUNDS rounds in a team of NT threads: each thread writes the round into its slot, waits,
/// reads every slot (all must hold this round), waits again (no slot is overwritten before
/// every thread has read it). Returns the number of stale slots seen.
int stale_reads(int nt, int rounds) {
  std::vector<std::atomic<int>> slot(static_cast<std::size_t>(nt));
  for (auto& s : slot) s.store(-1, std::memory_order_relaxed);
  std::atomic<int> stale{0}, team{0};
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    team.store(omp_get_num_threads());
    for (int k = 0; k < rounds; ++k) {
      slot[static_cast<std::size_t>(t)].store(k, std::memory_order_relaxed);
      team_barrier();
      for (const auto& s : slot)
        if (s.load(std::memory_order_relaxed) != k) stale.fetch_add(1, std::memory_order_relaxed);
      team_barrier();
    }
  }
  EXPECT_EQ(team.load(), nt) << "the runtime gave a smaller team";
  return stale.load();
}

}  // namespace

TEST(SpinBarrier, NoThreadLeavesBeforeTheTeamArrived) {
  EXPECT_EQ(stale_reads(2, 20000), 0);
}

TEST(SpinBarrier, MoreThreadsThanCoresStillAdvance) {
  // 3 and 4 threads on a 2-core machine: waiters spin, then yield to the threads they wait for.
  EXPECT_EQ(stale_reads(3, 300), 0);
  EXPECT_EQ(stale_reads(4, 300), 0);
}

TEST(SpinBarrier, PlainWritesBeforeAreSeenAfter) {
  // The pattern of the step: each thread fills its share of a column, waits, then every
  // thread reads all of it.
  constexpr int kN = 1 << 16;
  std::vector<double> col(kN, 0.0);
  std::atomic<int> wrong{0};
#pragma omp parallel num_threads(2)
  for (int round = 1; round <= 50; ++round) {
#pragma omp for schedule(static) nowait
    for (int i = 0; i < kN; ++i) col[static_cast<std::size_t>(i)] = round + i;
    team_barrier();
    int bad = 0;
    for (int i = 0; i < kN; ++i) bad += col[static_cast<std::size_t>(i)] != round + i;
    if (bad) wrong.fetch_add(bad);
    team_barrier();
  }
  EXPECT_EQ(wrong.load(), 0);
}

TEST(SpinBarrier, ATeamOfOneAndNoTeamReturnAtOnce) {
  // None of these waits for a second thread (a wrong count would hang until ctest's timeout);
  // the passes counted are the ones that returned.
  int passed = 0;
  team_barrier();  // outside a parallel region
  ++passed;
#pragma omp parallel num_threads(1)
  for (int k = 0; k < 1000; ++k) {
    team_barrier();
    ++passed;
  }
  SpinBarrier b;
  b.wait(1);
  b.wait(0);
  passed += 2;
  EXPECT_EQ(passed, 1003);
}
