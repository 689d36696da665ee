// Structure-of-arrays particle store (docs/model.md §1).
//
// Hot columns (read/written by the step): x, y, th, vx, vy, w, fx, fy, mz, inv_m, inv_I
//   = 11 doubles = 88 B/particle.
// Cold columns: r, x0, y0 (initial centre, for displacement output), m, I, k_t, k_th
//   (stiffness bounds, docs/model.md §2.6), e_damp (cumulative damping dissipation, written once
//   per step by the integrator and summed in fixed order at output so that the energy
//   balance is thread-count independent), material (1 B), stone id (4 B), stable id (4 B)
//   = 8 doubles + 9 B = 73 B/particle.
// Total ≈ 161 B/particle.
// Scratch: pair_state and pair_sums, the wide pair pass's copy of the particle state it reads
//   and its force sums (64 + 32 B/particle; src/forces/forces.cpp), not state: neither
//   checkpointed nor hashed.
//
// Particle indices are the storage order; `id` is the stable id given at generation, kept
// through the spatial reordering (src/particles/ordering.*) so outputs can refer to it.
#pragma once
#include <vector>

#include "core/column.hpp"
#include "core/field_table.hpp"
#include "core/types.hpp"

namespace pm2d {

/// One particle's force sums as a 32-byte record (x, y, the moment, a spare lane): the wide
/// pair pass adds a contact's three sums to it with one 256-bit add (forces.cpp).
struct alignas(32) ForceSums {
  Real x = 0, y = 0, z = 0, spare = 0;
};
static_assert(sizeof(ForceSums) == 4 * sizeof(Real), "the wide kernel addresses the records as 4 doubles each");

/// One particle's x, y, vx, vy, ω as a cache line, copied from the columns before each wide
/// pair pass (forces.cpp): a block of contacts loads each particle's state with one load and
/// transposes the lanes, instead of five gathers per particle.
struct alignas(64) PairState {
  Real x = 0, y = 0, vx = 0, vy = 0, w = 0, spare[3] = {0, 0, 0};
};
static_assert(sizeof(PairState) == 8 * sizeof(Real), "the wide kernel addresses the records as 8 doubles each");

struct ParticleStore {
  // hot
  Column<Real> x, y, th, vx, vy, w, fx, fy, mz, inv_m, inv_I;
  // cold
  Column<Real> r, x0, y0, m, I, k_t, k_th, e_damp;
  Column<Material> material;
  Column<Index> stone;  ///< stone id, −1 for mortar
  Column<Index> id;     ///< stable id
  // scratch
  Column<PairState> pair_state;  ///< the wide pair pass's copy of x, y, vx, vy, ω (written at its start)
  Column<ForceSums> pair_sums;  ///< the wide pair pass's sums: zero between passes; the pass sets fx, fy, mz to them

  std::size_t size() const { return x.size(); }

  template <class F>
  void for_each_field(F&& f) {
    f("x", x, kHot | kCheckpoint | kHash);
    f("y", y, kHot | kCheckpoint | kHash);
    f("theta", th, kHot | kCheckpoint | kHash | kVtk);
    f("vx", vx, kHot | kCheckpoint | kHash);
    f("vy", vy, kHot | kCheckpoint | kHash);
    f("omega", w, kHot | kCheckpoint | kHash);
    f("fx", fx, kHot | kHash);
    f("fy", fy, kHot | kHash);
    f("mz", mz, kHot | kHash);
    f("inv_m", inv_m, kHot | kCheckpoint);
    f("inv_I", inv_I, kHot | kCheckpoint);
    f("radius", r, kCheckpoint | kVtk);
    f("x0", x0, kCheckpoint);
    f("y0", y0, kCheckpoint);
    f("mass", m, kCheckpoint);
    f("inertia", I, kCheckpoint);
    f("k_t", k_t, kCheckpoint);
    f("k_theta", k_th, kCheckpoint);
    f("e_damp", e_damp, kCheckpoint);
    f("material", material, kCheckpoint | kVtk);
    f("stone_id", stone, kCheckpoint | kVtk);
    f("id", id, kCheckpoint | kVtk);
    f("pair_state", pair_state, kHot);
    f("pair_sums", pair_sums, kHot);
  }

  /// Append a particle at rest (forces zero, masses set later by the solver).
  Index add(Real px, Real py, Real radius, Material mat, Index stone_id) {
    const Index i = static_cast<Index>(size());
    for_each_field([](const char*, auto& col, unsigned) { col.emplace_back(); });
    x[i] = x0[i] = px;
    y[i] = y0[i] = py;
    r[i] = radius;
    material[i] = mat;
    stone[i] = stone_id;
    id[i] = i;
    return i;
  }
};

}  // namespace pm2d
