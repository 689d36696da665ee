// State hash (docs/architecture.md lesson 3): FNV-1a over the raw bytes of every column flagged kHash,
// in field-table order. Bitwise-identical states give identical hashes; it is the golden
// value of the determinism tests.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace pm2d {

struct Hasher {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) { h ^= c[i]; h *= 1099511628211ull; }
  }
  template <class T, class A>
  void column(const std::vector<T, A>& v) { bytes(v.data(), v.size() * sizeof(T)); }
  template <class T>
  void value(const T& v) { bytes(&v, sizeof(T)); }
  std::string hex() const { return fmt::format("{:016x}", h); }
};

}  // namespace pm2d
