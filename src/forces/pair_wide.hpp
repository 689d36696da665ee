// Wide pair-contact batches: four contacts of one colour in the lanes of AVX2 registers.
//
// Contacts of one colour touch disjoint particles (src/contacts/colouring.*), so four of
// them can be evaluated side by side and their forces added to eight distinct particles
// with no conflict (the idea of Box2D v3's wide contact constraints). Each lane performs the
// scalar kernel's IEEE operations in the scalar kernel's order (src/forces/pair_kernel.hpp,
// kernels/contact_law.hpp): additions, products, quotients and square roots are correctly
// rounded in both, min/max keep the operand order of std::min/std::max (which matters only
// for ±0), the law's branches become lane masks that select the value the scalar branch
// would have produced, and nothing is contracted into FMA (the build uses -ffp-contract=off
// and the AVX2 code is compiled without the FMA extension). So the wide path is bitwise the
// scalar path, at any thread count (tests/system/test_wide.cpp).
//
// The instruction set is chosen at run time: the AVX2 functions carry a target attribute and
// run only when the CPU reports AVX2, so one binary runs on any x86-64. PM2D_SIMD=off in the
// environment (or set_mode) forces the scalar path, e.g. to compare the two.
#pragma once
#include <cstdint>

#include "core/types.hpp"
#include "kernels/contact_law.hpp"

namespace pm2d::wide {

enum class Mode { Scalar, Avx2 };

/// The path the pair batches take: Avx2 when the CPU has it and neither PM2D_SIMD=off nor
/// set_mode(Scalar) asked otherwise.
Mode mode();
/// Force a path (tests, benchmarks); Avx2 on a CPU without it stays Scalar. Not thread-safe:
/// call between steps.
void set_mode(Mode m);
const char* mode_name(Mode m);
/// Contacts per wide block (4 for AVX2; 1 for the scalar path).
int lanes(Mode m);

/// The columns one pair batch reads and writes (raw pointers into the stores).
struct PairColumns {
  const Real *x, *y, *vx, *vy, *w;
  Real *fx, *fy, *mz;
  const Index *a, *b;
  const Real *fa, *A, *d0;
  Real *Fn, *Fs, *un, *us, *un_max, *us_max, *dissipated;
  std::uint8_t* crack;
};

/// Contacts [begin, end) of one colour (no particle twice) in blocks of four; a remainder of
/// fewer than four goes through the scalar kernel. Requires mode() == Avx2.
template <law::Variant V, bool E>
void pair_range_avx2(const PairColumns& c, const law::Params& p, Index begin, Index end, Real dt);

}  // namespace pm2d::wide
