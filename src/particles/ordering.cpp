#include "particles/ordering.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>

namespace pm2d {

namespace {
std::uint64_t spread_bits(std::uint32_t v) {
  std::uint64_t x = v;
  x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
  x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
  x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
  x = (x | (x << 2)) & 0x3333333333333333ull;
  x = (x | (x << 1)) & 0x5555555555555555ull;
  return x;
}
}  // namespace

std::vector<Index> morton_order(std::span<const double> x, std::span<const double> y) {
  const std::size_t n = x.size();
  std::vector<Index> perm(n);
  std::iota(perm.begin(), perm.end(), Index{0});
  if (n == 0) return perm;
  const auto [xmin, xmax] = std::minmax_element(x.begin(), x.end());
  const auto [ymin, ymax] = std::minmax_element(y.begin(), y.end());
  const double span = std::max(*xmax - *xmin, *ymax - *ymin);
  const double scale = span > 0 ? 4294967295.0 / span : 0.0;
  std::vector<std::uint64_t> code(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto qx = static_cast<std::uint32_t>((x[i] - *xmin) * scale);
    const auto qy = static_cast<std::uint32_t>((y[i] - *ymin) * scale);
    code[i] = spread_bits(qx) | (spread_bits(qy) << 1);
  }
  std::sort(perm.begin(), perm.end(), [&](Index a, Index b) {
    return code[a] != code[b] ? code[a] < code[b] : a < b;
  });
  return perm;
}

}  // namespace pm2d
