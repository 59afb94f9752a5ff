#pragma once
// Small fixed-size value types: points, interval points (= interval boxes) and closed boxes.

#include <array>
#include <cstddef>

#include "cedar/interval.hpp"

namespace cedar {

/// A point or vector of n coordinates of type T (double or Interval).
template <int n, class T = double>
struct Vec {
  static_assert(n >= 1 && n <= 4, "cedar instantiates dimensions 1 to 4");
  std::array<T, n> c{};

  constexpr T& operator[](int i) noexcept { return c[static_cast<std::size_t>(i)]; }
  constexpr const T& operator[](int i) const noexcept { return c[static_cast<std::size_t>(i)]; }
  static constexpr int size() noexcept { return n; }
  constexpr bool operator==(const Vec&) const = default;
};

/// An interval point: the box ∏ [lo_i, hi_i]. The argument type of interval shape evaluation.
template <int n>
using IBox = Vec<n, Interval>;

/// A closed axis-aligned box with double corners; lo_i > hi_i on some axis means empty.
template <int n>
struct Box {
  Vec<n> lo;
  Vec<n> hi;
  constexpr bool operator==(const Box&) const = default;
};

/// The interval point of a box.
template <int n>
constexpr IBox<n> to_ibox(const Box<n>& b) noexcept {
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = Interval(b.lo[i], b.hi[i]);
  return r;
}

/// The degenerate interval point of a point.
template <int n>
constexpr IBox<n> to_ibox(const Vec<n>& p) noexcept {
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = Interval(p[i]);
  return r;
}

}  // namespace cedar
