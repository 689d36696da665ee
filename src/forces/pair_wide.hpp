// Wide pair-contact batches: eight contacts of one colour in the lanes of AVX-512 registers,
// or four in AVX2 registers.
//
// Contacts of one colour touch disjoint particles (src/contacts/colouring.*), so eight (four)
// of them can be evaluated side by side and their forces added to sixteen (eight) distinct particles
// with no conflict (the idea of Box2D v3's wide contact constraints). Each lane performs the
// scalar kernel's IEEE operations in the scalar kernel's order (src/forces/pair_kernel.hpp,
// kernels/contact_law.hpp): additions, products, quotients and square roots are correctly
// rounded in both, min/max keep the operand order of std::min/std::max (which matters only
// for ±0), the law's branches become lane masks that select the value the scalar branch
// would have produced, and nothing is contracted into FMA (the build uses -ffp-contract=off
// and the wide code is compiled without the FMA extension). So the wide path is bitwise the
// scalar path, at any thread count and either lane count (tests/system/test_wide.cpp).
//
// The instruction set is chosen at run time: the wide functions are compiled for AVX2 and for
// AVX-512F under target pragmas and run only when the CPU reports the extension, so one
// binary runs on any x86-64 and takes the widest path it has. PM2D_SIMD=off in the
// environment (or set_mode) forces the scalar path, PM2D_SIMD=avx2 the four-lane one, e.g.
// to compare them.
#pragma once
#include <cstdint>

#include "core/types.hpp"
#include "kernels/contact_law.hpp"

namespace pm2d::wide {

enum class Mode { Scalar, Avx2, Avx512 };  ///< in order of width

/// The path the pair batches take: the widest the CPU has, unless PM2D_SIMD (off, avx2) or
/// set_mode asked for a narrower one.
Mode mode();
/// Force a path (tests, benchmarks); one the CPU lacks becomes the widest narrower one it
/// has (Avx512 → Avx2 → Scalar). Not thread-safe: call between steps.
void set_mode(Mode m);
const char* mode_name(Mode m);
/// Contacts per wide block (8 for AVX-512, 4 for AVX2; 1 for the scalar path).
int lanes(Mode m);

/// The columns one pair batch reads and writes (raw pointers into the stores). The particles'
/// x, y, vx, vy, ω come from `state`, one 64-byte record (PairState) per particle written
/// before the pass; the forces go to `sums`, one 32-byte record (x, y, moment, spare) per
/// particle, zero before the pass.
struct PairColumns {
  const Real* state;
  Real* sums;
  const Index *a, *b;
  const Real *fa, *A, *d0;
  Real *Fn, *Fs, *un, *us, *un_max, *us_max, *dissipated;
  std::uint8_t* crack;
};

/// Contacts [begin, end) of one colour (no particle twice) in blocks of lanes(mode()); the
/// caller sends a remainder of fewer through the scalar kernel. Requires a wide mode().
template <law::Variant V, bool E>
void pair_range_wide(const PairColumns& c, const law::Params& p, Index begin, Index end, Real dt);

}  // namespace pm2d::wide
