// SPEC §7, seed appendix A: the Kuhn (Freudenthal) decomposition of the n-cube into n! simplices,
// one per permutation π: {x : x_{π(0)} ≥ … ≥ x_{π(n−1)}}, and the triangulation it induces on a
// facet.

#include <algorithm>
#include <numeric>
#include <utility>

#include "cedar/kuhn.hpp"

namespace cedar {
namespace {

// det of an n×n integer matrix (n ≤ 4), by cofactor expansion.
long long determinant(std::vector<std::vector<long long>> a) {
  const std::size_t n = a.size();
  if (n == 1) return a[0][0];
  long long d = 0;
  for (std::size_t c = 0; c < n; ++c) {
    std::vector<std::vector<long long>> minor;
    for (std::size_t r = 1; r < n; ++r) {
      std::vector<long long> row;
      for (std::size_t k = 0; k < n; ++k)
        if (k != c) row.push_back(a[r][k]);
      minor.push_back(row);
    }
    d += (c % 2 ? -1 : 1) * a[0][c] * determinant(minor);
  }
  return d;
}

template <int n>
std::vector<long long> corner(std::uint8_t mask) {
  std::vector<long long> v(n);
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = (mask >> i) & 1;
  return v;
}

}  // namespace

template <int n>
std::vector<std::array<std::uint8_t, n + 1>> kuhn_simplices() {
  std::array<int, n> pi;
  std::iota(pi.begin(), pi.end(), 0);
  std::vector<std::array<std::uint8_t, n + 1>> out;
  do {
    std::array<std::uint8_t, n + 1> s{};
    for (int j = 0; j < n; ++j)
      s[static_cast<std::size_t>(j + 1)] = static_cast<std::uint8_t>(
          s[static_cast<std::size_t>(j)] | (1u << pi[static_cast<std::size_t>(j)]));
    // det[v₁ − v₀, …, v_n − v₀] is the sign of π; make it positive.
    std::vector<std::vector<long long>> m(n, std::vector<long long>(n));
    for (int j = 0; j < n; ++j) {
      const auto v = corner<n>(s[static_cast<std::size_t>(j + 1)]);
      for (int i = 0; i < n; ++i)
        m[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
            v[static_cast<std::size_t>(i)];
    }
    if (determinant(m) < 0) std::swap(s[0], s[1]);
    out.push_back(s);
  } while (std::next_permutation(pi.begin(), pi.end()));
  return out;
}

template <int n>
std::vector<std::array<std::uint8_t, n>> kuhn_facet(int axis, int side) {
  std::vector<std::array<std::uint8_t, n>> out;
  for (const auto& s : kuhn_simplices<n>()) {
    // The corners of the simplex on the facet; a simplex has a facet there iff n of its n + 1
    // corners lie on it.
    std::array<std::uint8_t, n> f{};
    int k = 0;
    for (const std::uint8_t c : s) {
      if (((c >> axis) & 1) == side) {
        if (k == n) {
          k = n + 1;
          break;
        }
        f[static_cast<std::size_t>(k++)] = c;
      }
    }
    if (k != n) continue;
    // Orient it: det[N, w₁ − w₀, …, w_{n−1} − w₀] > 0 for the outward normal N.
    std::vector<std::vector<long long>> m(n, std::vector<long long>(n, 0));
    m[static_cast<std::size_t>(axis)][0] = side ? 1 : -1;
    const auto w0 = corner<n>(f[0]);
    for (int j = 1; j < n; ++j) {
      const auto w = corner<n>(f[static_cast<std::size_t>(j)]);
      for (int i = 0; i < n; ++i)
        m[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
            w[static_cast<std::size_t>(i)] - w0[static_cast<std::size_t>(i)];
    }
    if (determinant(m) < 0) std::swap(f[0], f[1]);
    out.push_back(f);
  }
  return out;
}

template std::vector<std::array<std::uint8_t, 2>> kuhn_simplices<1>();
template std::vector<std::array<std::uint8_t, 3>> kuhn_simplices<2>();
template std::vector<std::array<std::uint8_t, 4>> kuhn_simplices<3>();
template std::vector<std::array<std::uint8_t, 5>> kuhn_simplices<4>();
template std::vector<std::array<std::uint8_t, 2>> kuhn_facet<2>(int, int);
template std::vector<std::array<std::uint8_t, 3>> kuhn_facet<3>(int, int);
template std::vector<std::array<std::uint8_t, 4>> kuhn_facet<4>(int, int);

}  // namespace cedar
