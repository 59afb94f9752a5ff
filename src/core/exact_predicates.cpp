// src/core/exact_predicates.hpp: Shewchuk's orientation predicates with a floating-point filter
// and exact expansion arithmetic (two-sum, fma two-product, grow-expansion with zero
// elimination). Round to nearest is the default mode and the library never leaves another mode
// set outside a RoundingScope.

#include "exact_predicates.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace cedar::exact {
namespace {

using std::size_t;

constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;  // 2⁻⁵³
constexpr double kOrient2Bound = (3.0 + 16.0 * kEps) * kEps;
constexpr double kOrient3Bound = (7.0 + 56.0 * kEps) * kEps;

using Expansion = std::vector<double>;  // nonoverlapping, increasing magnitude, no zeros

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}

void grow(Expansion& e, double b) {
  if (b == 0) return;
  double q = b;
  size_t out = 0;
  for (size_t i = 0; i < e.size(); ++i) {
    double x, y;
    two_sum(q, e[i], x, y);
    q = x;
    if (y != 0) e[out++] = y;
  }
  e.resize(out);
  if (q != 0) e.push_back(q);
}

Expansion difference(double a, double b) {
  Expansion e;
  grow(e, a);
  grow(e, -b);
  return e;
}

Expansion sum(Expansion a, const Expansion& b) {
  for (const double x : b) grow(a, x);
  return a;
}

Expansion negate(Expansion a) {
  for (double& x : a) x = -x;
  return a;
}

Expansion product(const Expansion& a, const Expansion& b) {
  Expansion r;
  for (const double x : a) {
    for (const double y : b) {
      const double p = x * y;
      const double err = std::fma(x, y, -p);
      grow(r, err);
      grow(r, p);
    }
  }
  return r;
}

int sign(const Expansion& e) {
  if (e.empty()) return 0;
  return e.back() > 0 ? 1 : -1;
}

int sign_of(double x) {
  return (x > 0) - (x < 0);
}

}  // namespace

int orient2(double ax, double ay, double bx, double by, double cx, double cy) {
  const double ux = bx - ax, uy = by - ay, vx = cx - ax, vy = cy - ay;
  const double l = ux * vy, r = uy * vx;
  const double det = l - r;
  const double bound = kOrient2Bound * (std::abs(l) + std::abs(r));
  if (det > bound || -det > bound) return sign_of(det);
  const Expansion eux = difference(bx, ax), euy = difference(by, ay);
  const Expansion evx = difference(cx, ax), evy = difference(cy, ay);
  return sign(sum(product(eux, evy), negate(product(euy, evx))));
}

int orient3(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, const Vec<3>& d) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  const double m0 = vy * wz - vz * wy, m1 = vz * wx - vx * wz, m2 = vx * wy - vy * wx;
  const double det = ux * m0 + uy * m1 + uz * m2;
  const double permanent = std::abs(ux) * (std::abs(vy * wz) + std::abs(vz * wy)) +
                           std::abs(uy) * (std::abs(vz * wx) + std::abs(vx * wz)) +
                           std::abs(uz) * (std::abs(vx * wy) + std::abs(vy * wx));
  const double bound = kOrient3Bound * permanent;
  if (det > bound || -det > bound) return sign_of(det);
  std::array<Expansion, 3> u, v, w;
  for (int i = 0; i < 3; ++i) {
    u[static_cast<size_t>(i)] = difference(b[i], a[i]);
    v[static_cast<size_t>(i)] = difference(c[i], a[i]);
    w[static_cast<size_t>(i)] = difference(d[i], a[i]);
  }
  const auto minor = [&](int i, int j) {  // v_i w_j − v_j w_i
    return sum(product(v[static_cast<size_t>(i)], w[static_cast<size_t>(j)]),
               negate(product(v[static_cast<size_t>(j)], w[static_cast<size_t>(i)])));
  };
  Expansion total = product(u[0], minor(1, 2));
  total = sum(std::move(total), product(u[1], minor(2, 0)));
  total = sum(std::move(total), product(u[2], minor(0, 1)));
  return sign(total);
}

}  // namespace cedar::exact
