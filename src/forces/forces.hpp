// Force accumulation: the coloured batch loops (OpenMP) and the serial reference loop.
//
//   ┌ pair batches  (colour 0 … c−1, grouped by contact type) ── omp for + implicit barrier
//   ├ pair overflow (serial)                                   ── omp single
//   ├ wall-contact batches (platens, plates)                   ── omp for / single
//   └ wall reactions: Σ of stored wall-contact forces, fixed order ── omp single
//
// Every function whose name ends in `_omp` must be called from inside an OpenMP parallel
// region by every thread (orphaned work-sharing); it works unchanged outside one (1 thread).
// The law variant is chosen per batch (one switch per batch), the loop body is a template
// instance with no branch on the variant (docs/architecture.md lesson 5). On a CPU with AVX-512
// (AVX2) a colour's pair batch runs eight (four) contacts per instruction (src/forces/pair_wide.hpp),
// bitwise the scalar kernel; the serial overflow batch and the wall contacts stay scalar.
#pragma once
#include "forces/pair_kernel.hpp"
#include "scene/world.hpp"

namespace pm2d {

/// Law parameters and variant per contact type, derived once from the case.
struct LawTable {
  law::Params params[kContactTypes];
  law::Variant variant[kContactTypes];
};
LawTable make_law_table(const Case& cs);

void wall_kinematics(const World& w, std::vector<WallKin>& out);

/// Zeroes the particles' force sums fx, fy, mz.
void zero_forces_omp(World& w);
/// Sets fx, fy, mz to the pair contacts' forces (the first force pass of a step; the wall
/// and module passes add to them).
void pair_forces_omp(World& w, const LawTable& lt, bool energy);
void wall_forces_omp(World& w, const LawTable& lt, const std::vector<WallKin>& wk, bool energy);
/// Serial: sums the stored wall-contact forces into Wall::F, Wall::M (fixed order).
void wall_reactions(World& w);

/// The reference: one serial loop over all pair contacts then all wall contacts, in storage
/// order, with a per-contact switch on the variant. Must give bitwise the same forces and
/// history as the coloured loops (tests/system/test_determinism.cpp, ColouredLoopEqualsReferenceLoop).
void reference_forces(World& w, const LawTable& lt, const std::vector<WallKin>& wk, bool energy);

}  // namespace pm2d
