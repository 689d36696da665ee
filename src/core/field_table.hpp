// One field table per store (docs/architecture.md lesson 7): every column is listed once, by name and
// flags, and resize / reorder / checkpoint / VTK iterate over that list, so a new column
// cannot be forgotten by one of them.
#pragma once
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

enum FieldFlags : unsigned {
  kHot = 1u << 0,        ///< read/written in the step
  kCheckpoint = 1u << 1, ///< part of the restart state
  kHash = 1u << 2,       ///< part of the state hash
  kVtk = 1u << 3,        ///< written to ParaView
};

/// Apply a permutation to a column: out[i] = in[perm[i]].
template <class T, class A>
void permute_column(std::vector<T, A>& col, std::span<const Index> perm) {
  std::vector<T, A> tmp(perm.size());
  for (std::size_t i = 0; i < perm.size(); ++i) tmp[i] = col[static_cast<std::size_t>(perm[i])];
  col.swap(tmp);
}

/// Resize / reorder every column of a store that exposes
///   template <class F> void for_each_field(F&& f)  calling f(name, column, flags).
template <class Store>
void resize_store(Store& s, std::size_t n) {
  s.for_each_field([n](const char*, auto& col, unsigned) { col.resize(n); });
}
template <class Store>
void permute_store(Store& s, std::span<const Index> perm) {
  s.for_each_field([perm](const char*, auto& col, unsigned) { permute_column(col, perm); });
}

}  // namespace pm2d
