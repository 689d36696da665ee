// Colouring of the items that write forces to bodies (pair contacts, wall contacts) into
// conflict-free batches (docs/architecture.md lesson 2, after Box2D v3's constraint graph).
// Bar links and frame elements need no colouring: a particle has at most one link, and the
// elements run in even/odd batches (src/modules/bars/bars_module.hpp).
//
//   items (a_i, b_i, key_i) ──greedy──▶ colour c_i ∈ [0, max_colours) or overflow
//        │                                  (lowest colour free at both bodies; a 64-bit
//        │                                   mask of used colours per body)
//        └──stable sort by (overflow, colour, key)──▶ permutation + batches
//
// No two items of a non-serial batch share a body, so a batch runs as an OpenMP loop with
// plain `+=` on the bodies, race-free; batches run one after another, so each body receives
// its contributions in a fixed order whatever the thread count. Fixed bodies (index kNone)
// take no colour. Items keep their input order inside a batch (input sorted by body →
// a batch streams through memory). The overflow (items that found no free colour) forms
// serial batches at the end.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

struct Batch {
  Index begin = 0, end = 0;  ///< item range [begin, end) after permutation
  std::uint8_t key = 0;      ///< grouping key (law variant / material), constant in the batch
  std::int16_t colour = 0;   ///< −1 for the serial overflow batch
  bool serial() const { return colour < 0; }
  Index size() const { return end - begin; }
};

struct Colouring {
  std::vector<Index> perm;     ///< new position i holds old item perm[i]
  std::vector<Batch> batches;  ///< in execution order
  int colours_used = 0;
  Index overflow = 0;          ///< number of items in serial batches
};

/// a[i], b[i]: the bodies item i writes to (kNone: none / fixed body). key[i]: batch key.
/// n_bodies: body indices are in [0, n_bodies). max_colours ≤ 64.
Colouring colour_items(std::span<const Index> a, std::span<const Index> b,
                       std::span<const std::uint8_t> key, Index n_bodies, int max_colours = 24);

/// Debug check: no two items of a non-serial batch share a body. Returns the first batch
/// index that violates it, or −1.
int find_batch_conflict(std::span<const Index> a_permuted, std::span<const Index> b_permuted,
                        std::span<const Batch> batches, Index n_bodies);

}  // namespace pm2d
