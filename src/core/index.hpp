#pragma once
// src/core: index arithmetic on the cell lattice, shared by every module that walks images —
// linear ↔ n-dimensional indices (axis 0 fastest, the order of tiles, chunks and files), loops
// over boxes of indices, floor division, and the printed form of an index.

#include <cstdint>
#include <string>
#include <type_traits>

#include "cedar/frame.hpp"

namespace cedar::detail {

/// The index of item k of a box of `extent` items per axis (axis 0 fastest).
template <int n>
Index<n> unlinear(std::int64_t k, const Index<n>& extent) noexcept {
  Index<n> p;
  for (int i = 0; i < n; ++i) {
    p[i] = k % extent[i];
    k /= extent[i];
  }
  return p;
}

/// The linear position of p in a box of `extent` items per axis (axis 0 fastest); the inverse
/// of unlinear.
template <int n>
std::int64_t linear(const Index<n>& p, const Index<n>& extent) noexcept {
  std::int64_t k = 0;
  for (int i = n - 1; i >= 0; --i) k = k * extent[i] + p[i];
  return k;
}

/// Calls f(p) for every p with lo ≤ p < hi (axis 0 fastest). Nothing when the box is empty.
/// When f returns bool, false stops the loop (and for_each_index returns false).
template <int n, class F>
bool for_each_index(const Index<n>& lo, const Index<n>& hi, F&& f) {
  for (int i = 0; i < n; ++i) {
    if (lo[i] >= hi[i]) return true;
  }
  Index<n> p = lo;
  while (true) {
    if constexpr (std::is_same_v<decltype(f(p)), bool>) {
      if (!f(p)) return false;
    } else {
      f(p);
    }
    int i = 0;
    for (; i < n; ++i) {
      if (++p[i] < hi[i]) break;
      p[i] = lo[i];
    }
    if (i == n) return true;
  }
}

/// ⌊a / b⌋ for b > 0.
inline std::int64_t floor_div(std::int64_t a, std::int64_t b) noexcept {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// The cell index of entry `cell` of tile t (tiles of 8ⁿ cells, 3 bits per axis, axis 0 in the
/// low bits: Grid's order).
template <int n>
Index<n> tile_cell(const Index<n>& t, int cell) noexcept {
  Index<n> p;
  for (int i = 0; i < n; ++i) p[i] = t[i] * 8 + ((cell >> (3 * i)) & 7);
  return p;
}

/// The tile index of entry `tile` of chunk c (chunks of 8ⁿ tiles, the same bit layout).
template <int n>
Index<n> chunk_tile(const Index<n>& c, int tile) noexcept {
  return tile_cell<n>(c, tile);
}

/// The entry of cell p in its tile (the inverse of tile_cell for p's own tile).
template <int n>
int cell_in_tile(const Index<n>& p) noexcept {
  int k = 0;
  for (int i = n - 1; i >= 0; --i) k = (k << 3) | static_cast<int>(p[i] & 7);
  return k;
}

/// "(i, j, k)".
template <int n>
std::string index_text(const Index<n>& p) {
  std::string s = "(";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(p[i]);
  return s + ")";
}

}  // namespace cedar::detail
