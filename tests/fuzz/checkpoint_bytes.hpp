// Byte access to a checkpoint file held in a string (format: src/io/checkpoint.hpp), for the
// tests that take checkpoints apart and corrupt them: tests/system/test_robustness.cpp and
// the checkpoint fuzz target (tests/fuzz/fuzz_checkpoint.cpp).
#pragma once
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>

namespace pm2d::ckpt_bytes {

/// The CRC-32 of N bytes of S from AT (the checksum the checkpoint format uses).
inline std::uint32_t crc(const std::string& s, std::size_t at, std::size_t n) {
  return static_cast<std::uint32_t>(
      crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(s.data() + at), static_cast<uInt>(n)));
}
/// A T read from / written to S at byte AT (unaligned, native byte order, as the file is).
template <class T>
T load(const std::string& s, std::size_t at) {
  T v;
  std::memcpy(&v, s.data() + at, sizeof(T));
  return v;
}
template <class T>
void store(std::string& s, std::size_t at, T v) {
  std::memcpy(s.data() + at, &v, sizeof(T));
}

}  // namespace pm2d::ckpt_bytes
