// Spatial ordering of particles (docs/architecture.md lesson 11): sorting by the Morton (Z-order) code of
// the centre makes neighbours close in memory, so a contact batch — kept in particle order
// by the colouring — streams through the particle columns.
#pragma once
#include <span>
#include <vector>

#include "core/types.hpp"

namespace pm2d {

/// Permutation p such that (x[p[0]], y[p[0]]), (x[p[1]], …) is in Morton order; ties broken by
/// index, so it is deterministic.
std::vector<Index> morton_order(std::span<const double> x, std::span<const double> y);

}  // namespace pm2d
