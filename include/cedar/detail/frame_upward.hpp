#pragma once
// SPEC §0: cell and centre enclosures as inline kernels. PRECONDITION: inside
// RoundingScope(upward) (see detail/interval_upward.hpp). Frame's public methods wrap these.

#include "cedar/detail/interval_upward.hpp"
#include "cedar/frame.hpp"

namespace cedar::upward {

/// Enclosure of o + σ·t for a real t given exactly as a double.
CEDAR_KERNEL Interval affine(double o, double sigma, double t) noexcept {
  return unchecked::add(Interval::raw(o, o),
                        unchecked::mul(Interval::raw(sigma, sigma), Interval::raw(t, t)));
}

/// Enclosure of the centre o + σ·(p + ½) (p + ½ is exact for |p| < 2⁵²).
template <int n>
CEDAR_KERNEL IBox<n> centre(const Frame<n>& f, const Index<n>& p) noexcept {
  IBox<n> c;
  for (int i = 0; i < n; ++i) c[i] = affine(f.origin[i], f.sigma, static_cast<double>(p[i]) + 0.5);
  return c;
}

/// Enclosure of the box hull of the centres of the cells lo ≤ p < hi.
template <int n>
CEDAR_KERNEL IBox<n> centres_hull(const Frame<n>& f, const Index<n>& lo,
                                  const Index<n>& hi) noexcept {
  IBox<n> c;
  for (int i = 0; i < n; ++i) {
    const Interval a = affine(f.origin[i], f.sigma, static_cast<double>(lo[i]) + 0.5);
    const Interval b = affine(f.origin[i], f.sigma, static_cast<double>(hi[i] - 1) + 0.5);
    c[i] = Interval::raw(a.lo, b.hi);
  }
  return c;
}

/// Enclosure of the closed cell box o + σ·[p, p + 1].
template <int n>
CEDAR_KERNEL IBox<n> cell_box(const Frame<n>& f, const Index<n>& p) noexcept {
  IBox<n> c;
  for (int i = 0; i < n; ++i) {
    const Interval a = affine(f.origin[i], f.sigma, static_cast<double>(p[i]));
    const Interval b = affine(f.origin[i], f.sigma, static_cast<double>(p[i]) + 1.0);
    c[i] = Interval::raw(a.lo, b.hi);
  }
  return c;
}

}  // namespace cedar::upward
