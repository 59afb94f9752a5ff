#pragma once
// src/core: little-endian fields and samples, as the native format and the interchange volumes
// store them (docs/format.md), independent of the machine's byte order.

#include <bit>
#include <cstddef>
#include <cstdint>

namespace cedar::detail {

/// The unsigned integer of `bytes` (1..8) little-endian bytes at `at`.
inline std::uint64_t load_le(const std::byte* at, int bytes) noexcept {
  std::uint64_t x = 0;
  for (int k = bytes - 1; k >= 0; --k) x = (x << 8) | std::to_integer<std::uint64_t>(at[k]);
  return x;
}

/// The low `bytes` (1..8) bytes of x, little-endian, at `at`.
inline void store_le(std::byte* at, std::uint64_t x, int bytes) noexcept {
  for (int k = 0; k < bytes; ++k) at[k] = static_cast<std::byte>((x >> (8 * k)) & 0xFF);
}

inline double load_f64(const std::byte* at) noexcept {
  return std::bit_cast<double>(load_le(at, 8));
}
inline void store_f64(std::byte* at, double x) noexcept {
  store_le(at, std::bit_cast<std::uint64_t>(x), 8);
}

}  // namespace cedar::detail
