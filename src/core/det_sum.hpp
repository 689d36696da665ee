// Thread-count-independent parallel sums: the items are cut into fixed blocks (not one
// chunk per thread), each block is summed serially, and the block sums are added in block
// order. The result is bitwise the same at any thread count, so quantities that steer the
// run (the adaptive loading rate) keep the run deterministic.
#pragma once
#include <cstddef>
#include <vector>

namespace pm2d {

constexpr std::size_t kSumBlock = 4096;

/// Sum of f(i) for i in [0, n), called by every thread of an enclosing parallel region (or
/// serially). `scratch` must be shared by the threads; the result is returned to every one.
template <class F>
double det_sum_omp(std::size_t n, std::vector<double>& scratch, F&& f) {
  const std::size_t nb = (n + kSumBlock - 1) / kSumBlock;
#pragma omp single
  scratch.assign(nb, 0.0);
#pragma omp for schedule(static)
  for (std::size_t b = 0; b < nb; ++b) {
    double s = 0;
    const std::size_t e = b * kSumBlock + kSumBlock < n ? b * kSumBlock + kSumBlock : n;
    for (std::size_t i = b * kSumBlock; i < e; ++i) s += f(i);
    scratch[b] = s;
  }
  double total = 0;
  for (std::size_t b = 0; b < nb; ++b) total += scratch[b];
  return total;
}

}  // namespace pm2d
