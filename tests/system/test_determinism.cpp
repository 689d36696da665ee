// Determinism is a feature (docs/architecture.md lesson 3): the state after N steps is bitwise the same
// at 1 and 2 threads, and the coloured batch loop equals the serial reference loop.
#include <gtest/gtest.h>

#include "support.hpp"

using namespace pm2d;
using namespace pm2d::testing;

namespace {
std::string run_hash(const Case& cs, int threads, int steps, bool reference) {
  Threads t(threads);
  World w = assemble(cs);
  Solver s(w);
  s.set_parallel(true);  // the tiny scene would otherwise run its step on one thread
  for (int i = 0; i < steps; ++i) reference ? s.step_reference() : s.step();
  return state_hash(w);
}

Case loaded_tiny() {
  Case cs = load_case(case_path("quick/tiny.toml"));
  cs.loading.rate = 1e-6;  // fast enough to crack contacts within the test's steps
  return cs;
}
}  // namespace

TEST(Determinism, SameHashAtOneAndTwoThreads) {
  const Case cs = loaded_tiny();
  const std::string h1 = run_hash(cs, 1, 600, false);
  const std::string h2 = run_hash(cs, 2, 600, false);
  EXPECT_EQ(h1, h2);
}

TEST(Determinism, ColouredLoopEqualsReferenceLoop) {
  const Case cs = loaded_tiny();
  const std::string ref = run_hash(cs, 1, 600, true);
  EXPECT_EQ(run_hash(cs, 1, 600, false), ref);
  EXPECT_EQ(run_hash(cs, 2, 600, false), ref);
}

TEST(Determinism, TheRunActuallyChangesTheState) {
  // Guards the tests above against comparing two untouched states.
  const Case cs = loaded_tiny();
  EXPECT_NE(run_hash(cs, 1, 0, false), run_hash(cs, 1, 50, false));
  Threads t(1);
  World w = assemble(cs);
  Solver s(w);
  for (int i = 0; i < 600; ++i) s.step();
  const Monitor m = s.measure();
  EXPECT_GT(m.stress_MPa, 0.0);
  EXPECT_GT(m.cracks_tensile + m.cracks_shear, 0u) << "the hash tests should exercise damage too";
}

TEST(Determinism, OtherSeedGivesOtherAssembly) {
  Case a = loaded_tiny(), b = loaded_tiny();
  b.run.seed = a.run.seed + 1;
  EXPECT_NE(run_hash(a, 1, 0, false), run_hash(b, 1, 0, false));
  EXPECT_EQ(run_hash(a, 1, 0, false), run_hash(a, 2, 0, false));
}
