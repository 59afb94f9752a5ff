// SPEC §7, seed appendix A: the Kuhn (Freudenthal) decomposition of [0,1]ⁿ, n = 1..4. Checked with
// exact integer arithmetic and an independent point-location oracle: n! positively oriented
// simplices of volume 1/n! each (summing to 1), covering the cube without overlap; the facets
// they induce are oriented outward, tile each facet, and are the same from both cubes that share
// it (a conforming triangulation of the grid; facets for n ≥ 2: a 0-simplex has no orientation
// to carry in its vertex order).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using Matrix = std::vector<std::vector<long long>>;

/// Integer determinant by Bareiss elimination (exact; independent of kuhn.cpp's cofactors).
long long det(Matrix a) {
  const std::size_t n = a.size();
  long long sign = 1, previous = 1;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (a[k][k] == 0) {
      std::size_t r = k + 1;
      while (r < n && a[r][k] == 0) ++r;
      if (r == n) return 0;
      std::swap(a[k], a[r]);
      sign = -sign;
    }
    for (std::size_t i = k + 1; i < n; ++i)
      for (std::size_t j = k + 1; j < n; ++j)
        a[i][j] = (a[i][j] * a[k][k] - a[i][k] * a[k][j]) / previous;
    previous = a[k][k];
  }
  return sign * a[n - 1][n - 1];
}

std::vector<long long> point_of(std::uint8_t mask, int n) {
  std::vector<long long> p(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = (mask >> i) & 1;
  return p;
}

long long factorial(int n) {
  long long f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

/// det[v₁ − v₀, …, v_n − v₀] (columns).
template <std::size_t m>
long long orientation(const std::array<std::uint8_t, m>& s, int n) {
  Matrix a(static_cast<std::size_t>(n), std::vector<long long>(static_cast<std::size_t>(n)));
  const auto v0 = point_of(s[0], n);
  for (int j = 0; j < n; ++j) {
    const auto v = point_of(s[static_cast<std::size_t>(j + 1)], n);
    for (int i = 0; i < n; ++i)
      a[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          v[static_cast<std::size_t>(i)] - v0[static_cast<std::size_t>(i)];
  }
  return det(a);
}

/// Barycentric coordinates of x in the simplex (Gaussian elimination in doubles).
template <std::size_t m>
std::vector<double> barycentric(const std::array<std::uint8_t, m>& s, const std::vector<double>& x,
                                int n) {
  // Solve Σ λ_j (v_j − v₀) = x − v₀ for λ₁..λ_n, then λ₀ = 1 − Σ.
  std::vector<std::vector<double>> a(static_cast<std::size_t>(n),
                                     std::vector<double>(static_cast<std::size_t>(n + 1)));
  const auto v0 = point_of(s[0], n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const auto v = point_of(s[static_cast<std::size_t>(j + 1)], n);
      a[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          static_cast<double>(v[static_cast<std::size_t>(i)] - v0[static_cast<std::size_t>(i)]);
    }
    a[static_cast<std::size_t>(i)][static_cast<std::size_t>(n)] =
        x[static_cast<std::size_t>(i)] - static_cast<double>(v0[static_cast<std::size_t>(i)]);
  }
  const auto N = static_cast<std::size_t>(n);
  for (std::size_t k = 0; k < N; ++k) {
    std::size_t p = k;
    for (std::size_t r = k + 1; r < N; ++r)
      if (std::abs(a[r][k]) > std::abs(a[p][k])) p = r;
    std::swap(a[k], a[p]);
    for (std::size_t r = 0; r < N; ++r) {
      if (r == k) continue;
      const double f = a[r][k] / a[k][k];
      for (std::size_t c = k; c <= N; ++c) a[r][c] -= f * a[k][c];
    }
  }
  std::vector<double> l(N + 1);
  double sum = 0;
  for (std::size_t j = 0; j < N; ++j) {
    l[j + 1] = a[j][N] / a[j][j];
    sum += l[j + 1];
  }
  l[0] = 1 - sum;
  return l;
}

template <int n>
void check_simplices() {
  const auto simplices = kuhn_simplices<n>();
  ASSERT_EQ(static_cast<long long>(simplices.size()), factorial(n));
  long long total = 0;  // in units of 1/n!
  std::set<std::array<std::uint8_t, n + 1>> distinct;
  for (const auto& s : simplices) {
    const long long d = orientation(s, n);
    EXPECT_GT(d, 0) << "a simplex is not positively oriented";
    EXPECT_EQ(d, 1);  // volume 1/n!: corners of a unimodular simplex
    total += d;
    auto sorted = s;
    std::sort(sorted.begin(), sorted.end());
    distinct.insert(sorted);
  }
  EXPECT_EQ(total, factorial(n));  // Σ volumes = n!/n! = 1, exactly
  EXPECT_EQ(static_cast<long long>(distinct.size()), factorial(n));

  // Cover without overlap: a random point (distinct coordinates almost surely) lies strictly
  // inside exactly one simplex, and in no other even loosely.
  auto rng = rng_for(static_cast<std::uint64_t>(90 + n));
  SCOPED_TRACE(seed_note());
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<double> x(static_cast<std::size_t>(n));
    for (double& c : x) c = u(rng);
    int inside = 0, loose = 0;
    for (const auto& s : simplices) {
      const auto l = barycentric(s, x, n);
      const double lo = *std::min_element(l.begin(), l.end());
      inside += lo > 1e-9;
      loose += lo > -1e-9;
    }
    EXPECT_EQ(inside, 1);
    EXPECT_EQ(loose, 1);
  }
}

TEST(Kuhn, Simplices1D) {
  check_simplices<1>();
}
TEST(Kuhn, Simplices2D) {
  check_simplices<2>();
}
TEST(Kuhn, Simplices3D) {
  check_simplices<3>();
}
TEST(Kuhn, Simplices4D) {
  check_simplices<4>();
}

/// The corners of a facet simplex as points of ℤⁿ, cube offset by `shift`, sorted.
template <int n>
std::vector<std::vector<long long>> points(const std::array<std::uint8_t, n>& f,
                                           const std::vector<long long>& shift) {
  std::vector<std::vector<long long>> out;
  for (const std::uint8_t c : f) {
    auto p = point_of(c, n);
    for (int i = 0; i < n; ++i)
      p[static_cast<std::size_t>(i)] += shift[static_cast<std::size_t>(i)];
    out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// det[N, w₁ − w₀, …, w_{n−1} − w₀] for the facet normal N = ±e_axis.
template <int n>
long long facet_orientation(const std::array<std::uint8_t, n>& f, int axis, int side) {
  Matrix a(static_cast<std::size_t>(n), std::vector<long long>(static_cast<std::size_t>(n), 0));
  a[static_cast<std::size_t>(axis)][0] = side ? 1 : -1;
  const auto w0 = point_of(f[0], n);
  for (int j = 1; j < n; ++j) {
    const auto w = point_of(f[static_cast<std::size_t>(j)], n);
    for (int i = 0; i < n; ++i)
      a[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          w[static_cast<std::size_t>(i)] - w0[static_cast<std::size_t>(i)];
  }
  return det(a);
}

template <int n>
void check_facets() {
  const auto simplices = kuhn_simplices<n>();
  for (int axis = 0; axis < n; ++axis) {
    for (int side = 0; side < 2; ++side) {
      SCOPED_TRACE("axis " + std::to_string(axis) + " side " + std::to_string(side));
      const auto facet = kuhn_facet<n>(axis, side);
      ASSERT_EQ(static_cast<long long>(facet.size()), factorial(n - 1));
      long long area = 0;  // in units of 1/(n−1)!
      for (const auto& f : facet) {
        for (const std::uint8_t c : f) EXPECT_EQ((c >> axis) & 1, side) << "corner off the facet";
        const long long o = facet_orientation<n>(f, axis, side);
        EXPECT_GT(o, 0) << "facet simplex not oriented outward";
        area += o;  // |det| = (n−1)!·(n−1)-volume for a facet of an axis-aligned face
        // It is a facet of one of the cube's simplices.
        bool found = false;
        for (const auto& s : simplices) {
          int hits = 0;
          for (const std::uint8_t c : f) hits += std::count(s.begin(), s.end(), c) > 0;
          found = found || hits == n;
        }
        EXPECT_TRUE(found);
      }
      EXPECT_EQ(area, factorial(n - 1));  // the facet's (n−1)-volume 1, tiled exactly
    }
    // The cube at 0 and the cube at e_axis induce the same simplices on their shared facet, with
    // opposite orientations (each outward from its own cube).
    std::vector<long long> zero(static_cast<std::size_t>(n), 0), next = zero;
    next[static_cast<std::size_t>(axis)] = 1;
    std::map<std::vector<std::vector<long long>>, long long> top, bottom;
    for (const auto& f : kuhn_facet<n>(axis, 1))
      top[points<n>(f, zero)] = facet_orientation<n>(f, axis, 1);
    for (const auto& f : kuhn_facet<n>(axis, 0))
      bottom[points<n>(f, next)] = facet_orientation<n>(f, axis, 0);
    ASSERT_EQ(top.size(), bottom.size());
    for (const auto& [corners, o] : top) {
      ASSERT_TRUE(bottom.count(corners))
          << "the neighbouring cube triangulates the facet otherwise";
      EXPECT_GT(o, 0);
      EXPECT_GT(bottom[corners], 0);
    }
  }
}

TEST(Kuhn, Facets2D) {
  check_facets<2>();
}
TEST(Kuhn, Facets3D) {
  check_facets<3>();
}
TEST(Kuhn, Facets4D) {
  check_facets<4>();
}

// The oracles bite: a reversed simplex and a facet from the wrong side are caught.
TEST(Kuhn, OraclesDetectBrokenInput) {
  auto s = kuhn_simplices<3>()[0];
  std::swap(s[0], s[1]);
  EXPECT_LT(orientation(s, 3), 0);
  auto f = kuhn_facet<3>(1, 1)[0];
  EXPECT_LT(facet_orientation<3>(f, 1, 0), 0);  // outward for side 1 is inward for side 0
  std::swap(f[0], f[1]);
  EXPECT_LT(facet_orientation<3>(f, 1, 1), 0);
}

}  // namespace
}  // namespace cedar::test
