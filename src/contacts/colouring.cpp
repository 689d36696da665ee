#include "contacts/colouring.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace pm2d {

Colouring colour_items(std::span<const Index> a, std::span<const Index> b,
                       std::span<const std::uint8_t> key, Index n_bodies, int max_colours) {
  if (max_colours < 1 || max_colours > 64) throw std::invalid_argument("colour_items: max_colours must be in [1, 64]");
  const std::size_t n = a.size();
  std::vector<std::uint64_t> used(static_cast<std::size_t>(n_bodies), 0);
  std::vector<std::int16_t> colour(n, -1);
  const std::uint64_t budget = max_colours == 64 ? ~0ull : ((1ull << max_colours) - 1);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t busy = 0;
    if (a[i] != kNone) busy |= used[static_cast<std::size_t>(a[i])];
    if (b[i] != kNone) busy |= used[static_cast<std::size_t>(b[i])];
    const std::uint64_t free = ~busy & budget;
    if (free == 0) continue;  // overflow: serial batch
    const int c = __builtin_ctzll(free);
    colour[i] = static_cast<std::int16_t>(c);
    if (a[i] != kNone) used[static_cast<std::size_t>(a[i])] |= 1ull << c;
    if (b[i] != kNone) used[static_cast<std::size_t>(b[i])] |= 1ull << c;
  }
  Colouring out;
  out.perm.resize(n);
  std::iota(out.perm.begin(), out.perm.end(), Index{0});
  // Overflow last; stable so that the input (spatial) order is kept inside a batch.
  auto rank = [&](Index i) { return colour[i] < 0 ? 1000 : colour[i]; };
  std::stable_sort(out.perm.begin(), out.perm.end(), [&](Index p, Index q) {
    const int rp = rank(p), rq = rank(q);
    if (rp != rq) return rp < rq;
    return key[p] < key[q];
  });
  for (std::size_t i = 0; i < n;) {
    const Index it = out.perm[i];
    Batch bt;
    bt.begin = static_cast<Index>(i);
    bt.key = key[it];
    bt.colour = colour[it];
    std::size_t j = i;
    while (j < n && colour[out.perm[j]] == bt.colour && key[out.perm[j]] == bt.key) ++j;
    bt.end = static_cast<Index>(j);
    out.batches.push_back(bt);
    if (bt.colour < 0) out.overflow += bt.size();
    else out.colours_used = std::max(out.colours_used, bt.colour + 1);
    i = j;
  }
  return out;
}

int find_batch_conflict(std::span<const Index> a, std::span<const Index> b,
                        std::span<const Batch> batches, Index n_bodies) {
  std::vector<int> last(static_cast<std::size_t>(n_bodies), -1);
  for (std::size_t k = 0; k < batches.size(); ++k) {
    if (batches[k].serial()) continue;
    for (Index i = batches[k].begin; i < batches[k].end; ++i) {
      for (Index body : {a[i], b[i]}) {
        if (body == kNone) continue;
        if (last[body] == static_cast<int>(k)) return static_cast<int>(k);
        last[body] = static_cast<int>(k);
      }
    }
  }
  return -1;
}

}  // namespace pm2d
