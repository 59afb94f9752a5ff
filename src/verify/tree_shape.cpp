// src/verify (issue 18): the node tree evaluated directly with the safe Interval operations —
// the check path's own IDR, independent of the tape and its interpreter (see tree_shape.hpp).

#include "tree_shape.hpp"

#include <algorithm>
#include <utility>

#include "core/instantiate.hpp"

namespace cedar::verify {

namespace {

template <int n>
IBox<n> vec_at(const std::vector<Interval>& params, std::size_t first) {
  IBox<n> v;
  for (int i = 0; i < n; ++i) v[i] = params[first + static_cast<std::size_t>(i)];
  return v;
}

template <int n>
Interval dot(const IBox<n>& a, const IBox<n>& b) {
  Interval s = a[0] * b[0];
  for (int i = 1; i < n; ++i) s = s + a[i] * b[i];
  return s;
}

template <int n>
Interval length(const IBox<n>& a) {
  Interval s = sqr(a[0]);
  for (int i = 1; i < n; ++i) s = s + sqr(a[i]);
  return sqrt(s);
}

template <int n>
IBox<n> minus(const IBox<n>& a, const IBox<n>& b) {
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = a[i] - b[i];
  return r;
}

// The signed distance to the box of centre c and half-extents h: ‖max(a, 0)‖ + min(maxᵢ aᵢ, 0)
// with aᵢ = |pᵢ − cᵢ| − hᵢ.
template <int n>
Interval box_distance(const IBox<n>& p, const IBox<n>& c, const IBox<n>& h) {
  const Interval zero(0.0);
  Interval outside(0.0);
  Interval largest = Interval::empty();
  for (int i = 0; i < n; ++i) {
    const Interval a = abs(p[i] - c[i]) - h[i];
    outside = outside + sqr(max(a, zero));
    largest = i == 0 ? a : max(largest, a);
  }
  return sqrt(outside) + min(largest, zero);
}

// 3-D: the axial coordinate y = (p − c)·u and the radial distance x = √max(‖p − c‖² − y², 0).
template <int n>
void axial_radial(const IBox<n>& p, const IBox<n>& c, const IBox<n>& u, Interval& y, Interval& x) {
  const IBox<n> d = minus<n>(p, c);
  y = dot<n>(d, u);
  Interval s = sqr(d[0]);
  for (int i = 1; i < n; ++i) s = s + sqr(d[i]);
  x = sqrt(max(s - sqr(y), Interval(0.0)));
}

// The rotation matrix R (row-major) of a rotate node: 2-D params (degrees), 3-D (axis[3],
// degrees), right-hand rule (Rodrigues: R = cI + s[k]× + (1 − c)kkᵀ).
template <int n>
std::vector<Interval> rotation(const std::vector<Interval>& params) {
  if constexpr (n == 2) {
    const Interval c = cos_degrees(params[0]), s = sin_degrees(params[0]);
    return {c, -s, s, c};
  } else if constexpr (n == 3) {
    const IBox<3> axis = vec_at<3>(params, 0);
    const Interval len = length<3>(axis);
    const Interval x = axis[0] / len, y = axis[1] / len, z = axis[2] / len;
    const Interval c = cos_degrees(params[3]), s = sin_degrees(params[3]);
    const Interval t = Interval(1.0) - c;
    return {c + t * x * x,     t * x * y - s * z, t * x * z + s * y,
            t * y * x + s * z, c + t * y * y,     t * y * z - s * x,
            t * z * x - s * y, t * z * y + s * x, c + t * z * z};
  } else {
    (void)params;
    return {};
  }
}

// M·p for a row-major n×n matrix (transposed: Mᵀ·p).
template <int n>
IBox<n> apply(const std::vector<Interval>& m, const IBox<n>& p, bool transposed) {
  IBox<n> r;
  for (int i = 0; i < n; ++i) {
    r[i] = Interval(0.0);
    for (int j = 0; j < n; ++j) {
      const std::size_t at = static_cast<std::size_t>(transposed ? j * n + i : i * n + j);
      r[i] = r[i] + m[at] * p[j];
    }
  }
  return r;
}

}  // namespace

template <int n>
struct TreeShape<n>::Compiled {
  NodeKind kind;
  std::vector<Interval> params;   // as given
  std::vector<Interval> derived;  // unit vectors, matrices, factors
  std::vector<Compiled> children;

  explicit Compiled(const Node& node) : kind(node.kind), params(node.params) {
    for (const auto& c : node.children) children.emplace_back(*c);
    switch (kind) {
      case NodeKind::half_space:
        derived.push_back(length<n>(vec_at<n>(params, 0)));  // ‖ν‖
        break;
      case NodeKind::cylinder:
      case NodeKind::torus: {
        const IBox<n> axis = vec_at<n>(params, n);
        const Interval len = length<n>(axis);
        for (int i = 0; i < n; ++i) derived.push_back(axis[i] / len);
        break;
      }
      case NodeKind::rotate:
        derived = rotation<n>(params);  // the child sees Rᵀp = R⁻¹p
        break;
      case NodeKind::scale: {
        Interval k = abs(params[0]);
        for (int i = 1; i < n; ++i) k = min(k, abs(params[static_cast<std::size_t>(i)]));
        derived.push_back(k);
        break;
      }
      default:
        break;
    }
  }

  Interval operator()(const IBox<n>& p) const {
    const std::vector<Interval>& q = params;
    switch (kind) {
      case NodeKind::ball:
        return length<n>(minus<n>(p, vec_at<n>(q, 0))) - q[n];
      case NodeKind::box:
        return box_distance<n>(p, vec_at<n>(q, 0), vec_at<n>(q, n));
      case NodeKind::rounded_box:
        return box_distance<n>(p, vec_at<n>(q, 0), vec_at<n>(q, n)) - q[2 * n];
      case NodeKind::half_space:
        return (dot<n>(vec_at<n>(q, 0), p) - q[n]) / derived[0];
      case NodeKind::capsule: {
        // h = clamp((p − a)·(b − a) / ‖b − a‖², 0, 1); d = ‖p − a − h(b − a)‖ − r.
        const IBox<n> a = vec_at<n>(q, 0), ba = minus<n>(vec_at<n>(q, n), a);
        const IBox<n> pa = minus<n>(p, a);
        const Interval baba = dot<n>(ba, ba);
        if (baba.hi == 0.0) return length<n>(pa) - q[2 * n];  // a = b: a ball
        const Interval h = min(max(dot<n>(pa, ba) / baba, Interval(0.0)), Interval(1.0));
        IBox<n> off;
        for (int i = 0; i < n; ++i) off[i] = pa[i] - h * ba[i];
        return length<n>(off) - q[2 * n];
      }
      case NodeKind::cylinder: {
        Interval y, x;
        axial_radial<n>(p, vec_at<n>(q, 0), vec_at<n>(derived, 0), y, x);
        // The 2-D box distance in (radial, axial): half-extents (r, half_length).
        const Interval dx = x - q[2 * n], dy = abs(y) - q[2 * n + 1];
        const Interval zero(0.0);
        return sqrt(sqr(max(dx, zero)) + sqr(max(dy, zero))) + min(max(dx, dy), zero);
      }
      case NodeKind::torus: {
        Interval y, x;
        axial_radial<n>(p, vec_at<n>(q, 0), vec_at<n>(derived, 0), y, x);
        return sqrt(sqr(x - q[2 * n]) + sqr(y)) - q[2 * n + 1];
      }
      case NodeKind::union_of: {
        Interval r = children[0](p);
        for (std::size_t i = 1; i < children.size(); ++i) r = min(r, children[i](p));
        return r;
      }
      case NodeKind::intersection: {
        Interval r = children[0](p);
        for (std::size_t i = 1; i < children.size(); ++i) r = max(r, children[i](p));
        return r;
      }
      case NodeKind::difference: {
        Interval r = children[0](p);
        for (std::size_t i = 1; i < children.size(); ++i) r = max(r, -children[i](p));
        return r;
      }
      case NodeKind::complement:
        return -children[0](p);
      case NodeKind::offset:
        return children[0](p) - q[0];
      case NodeKind::translate:
        return children[0](minus<n>(p, vec_at<n>(q, 0)));
      case NodeKind::rotate: {
        return children[0](apply<n>(derived, p, true));
      }
      case NodeKind::scale: {
        IBox<n> r;
        for (int i = 0; i < n; ++i) r[i] = p[i] / q[static_cast<std::size_t>(i)];
        return children[0](r) * derived[0];
      }
    }
    return Interval::whole();
  }
};

template <int n>
TreeShape<n>::TreeShape(const Node& root) : root_(std::make_unique<Compiled>(root)) {}
template <int n>
TreeShape<n>::~TreeShape() = default;
template <int n>
TreeShape<n>::TreeShape(TreeShape&&) noexcept = default;
template <int n>
TreeShape<n>& TreeShape<n>::operator=(TreeShape&&) noexcept = default;

template <int n>
Interval TreeShape<n>::operator()(const IBox<n>& box) const {
  return (*root_)(box);
}

template <int n>
IBox<n> centre_of(const Frame<n>& frame, const Index<n>& p) {
  IBox<n> c;
  for (int i = 0; i < n; ++i) {
    // p + ½ is exact for |p| < 2⁵¹.
    c[i] = Interval(frame.origin[i]) +
           Interval(frame.sigma) * Interval(static_cast<double>(p[i]) + 0.5);
  }
  return c;
}

template <int n>
IBox<n> centres_between(const Frame<n>& frame, const Index<n>& lo, const Index<n>& hi) {
  Index<n> last;
  for (int i = 0; i < n; ++i) last[i] = hi[i] - 1;
  const IBox<n> a = centre_of<n>(frame, lo), b = centre_of<n>(frame, last);
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = hull(a[i], b[i]);
  return r;
}

namespace {

template <int n>
IBox<n> empty_box() {
  IBox<n> b;
  for (int i = 0; i < n; ++i) b[i] = Interval::empty();
  return b;
}
template <int n>
bool is_empty(const IBox<n>& b) {
  for (int i = 0; i < n; ++i)
    if (b[i].is_empty()) return true;
  return false;
}
// The box grown by e ≥ 0 on every side.
template <int n>
IBox<n> grown(const IBox<n>& b, const Interval& e) {
  if (is_empty<n>(b)) return b;
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = hull(b[i] - e, b[i] + e);
  return r;
}
template <int n>
IBox<n> around(const IBox<n>& c, const IBox<n>& e) {
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = hull(c[i] - e[i], c[i] + e[i]);
  return r;
}
template <int n>
std::optional<IBox<n>> hull_of(const std::optional<IBox<n>>& a, const std::optional<IBox<n>>& b) {
  if (!a || !b) return std::nullopt;
  if (is_empty<n>(*a)) return b;
  if (is_empty<n>(*b)) return a;
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = hull((*a)[i], (*b)[i]);
  return r;
}
template <int n>
std::optional<IBox<n>> meet(const std::optional<IBox<n>>& a, const std::optional<IBox<n>>& b) {
  if (!a) return b;
  if (!b) return a;
  IBox<n> r;
  for (int i = 0; i < n; ++i) r[i] = intersect((*a)[i], (*b)[i]);
  return is_empty<n>(r) ? empty_box<n>() : r;
}

}  // namespace

template <int n>
std::optional<IBox<n>> enclosing_box(const Node& node, bool complemented) {
  const std::vector<Interval>& q = node.params;
  const auto child = [&](std::size_t i, bool c) { return enclosing_box<n>(*node.children[i], c); };
  const auto each = [&](Interval r) {
    IBox<n> e;
    for (int i = 0; i < n; ++i) e[i] = r;
    return e;
  };
  switch (node.kind) {
    case NodeKind::ball:
    case NodeKind::box:
    case NodeKind::rounded_box:
    case NodeKind::capsule:
    case NodeKind::cylinder:
    case NodeKind::torus:
    case NodeKind::half_space:
      break;
    case NodeKind::union_of: {  // complement: the intersection of the complements
      std::optional<IBox<n>> r = complemented ? std::nullopt : std::optional(empty_box<n>());
      for (std::size_t i = 0; i < node.children.size(); ++i)
        r = complemented ? meet<n>(r, child(i, true)) : hull_of<n>(r, child(i, false));
      return r;
    }
    case NodeKind::intersection: {  // complement: the union of the complements
      std::optional<IBox<n>> r = complemented ? std::optional(empty_box<n>()) : std::nullopt;
      for (std::size_t i = 0; i < node.children.size(); ++i)
        r = complemented ? hull_of<n>(r, child(i, true)) : meet<n>(r, child(i, false));
      return r;
    }
    case NodeKind::difference: {  // A ∖ B ⊆ A; its complement is Ā ∪ B₁ ∪ …
      if (!complemented) return child(0, false);
      std::optional<IBox<n>> r = child(0, true);
      for (std::size_t i = 1; i < node.children.size(); ++i) r = hull_of<n>(r, child(i, false));
      return r;
    }
    case NodeKind::complement:
      return child(0, !complemented);
    case NodeKind::offset: {
      // A ⊕ r ⊆ A grown by r⁺; the complement of A ⊖ |r| is Ā ⊕ |r|.
      const std::optional<IBox<n>> b = child(0, complemented);
      if (!b) return b;
      const double e = complemented ? std::max(-q[0].lo, 0.0) : std::max(q[0].hi, 0.0);
      return grown<n>(*b, Interval(0.0, e));
    }
    case NodeKind::translate: {
      std::optional<IBox<n>> b = child(0, complemented);
      if (!b || is_empty<n>(*b)) return b;
      for (int i = 0; i < n; ++i) (*b)[i] = (*b)[i] + q[static_cast<std::size_t>(i)];
      return b;
    }
    case NodeKind::rotate: {
      const std::optional<IBox<n>> b = child(0, complemented);
      if (!b || is_empty<n>(*b)) return b;
      return apply<n>(rotation<n>(q), *b, false);
    }
    case NodeKind::scale: {
      std::optional<IBox<n>> b = child(0, complemented);
      if (!b || is_empty<n>(*b)) return b;
      for (int i = 0; i < n; ++i) (*b)[i] = (*b)[i] * q[static_cast<std::size_t>(i)];
      return b;
    }
  }
  // A primitive: its complement is unbounded.
  if (complemented) return std::nullopt;
  switch (node.kind) {
    case NodeKind::ball:
      return around<n>(vec_at<n>(q, 0), each(q[n]));
    case NodeKind::box:
      return around<n>(vec_at<n>(q, 0), vec_at<n>(q, n));
    case NodeKind::rounded_box: {
      IBox<n> e = vec_at<n>(q, n);
      for (int i = 0; i < n; ++i) e[i] = e[i] + q[2 * n];
      return around<n>(vec_at<n>(q, 0), e);
    }
    case NodeKind::capsule: {
      const IBox<n> a = vec_at<n>(q, 0), b = vec_at<n>(q, n);
      IBox<n> h;
      for (int i = 0; i < n; ++i) h[i] = hull(a[i], b[i]);
      return around<n>(h, each(q[2 * n]));
    }
    case NodeKind::cylinder:
    case NodeKind::torus: {
      // Along axis i a disc of radius ρ normal to the unit axis u reaches ρ·√(1 − uᵢ²): the
      // cylinder is a segment of half-length hl along u swept by a disc of radius r, the torus a
      // circle of radius R normal to u swept by a ball of radius r.
      const IBox<n> axis = vec_at<n>(q, n);
      const Interval len = length<n>(axis);
      IBox<n> e;
      for (int i = 0; i < n; ++i) {
        const Interval u = axis[i] / len;
        const Interval across = sqrt(max(Interval(1.0) - sqr(u), Interval(0.0)));
        e[i] = node.kind == NodeKind::cylinder ? q[2 * n + 1] * abs(u) + q[2 * n] * across
                                               : q[2 * n] * across + q[2 * n + 1];
      }
      return around<n>(vec_at<n>(q, 0), e);
    }
    default:
      return std::nullopt;  // a half-space
  }
}

template <int n>
bool surround_certified(const Node& root, const Frame<n>& frame, std::int32_t surround,
                        const Interval& claim) {
  if (surround == 0) return true;  // no claim
  const std::optional<IBox<n>> set = enclosing_box<n>(root, surround < 0);
  if (!set) return false;
  if (is_empty<n>(*set)) return true;
  // A cell outside the domain has, on some axis i, its centre at or below o − σ/2 or at or above
  // o + σ(N + ½); its distance to the set's box is then at least the gap on that axis.
  const Interval half = Interval(frame.sigma) * Interval(0.5);
  for (int i = 0; i < n; ++i) {
    const Interval o(frame.origin[i]);
    const Interval below = Interval((*set)[i].lo) - (o - half);
    const Interval above =
        o + Interval(frame.sigma) * Interval(static_cast<double>(frame.size[i]) + 0.5) -
        Interval((*set)[i].hi);
    if (!(below.lo >= claim.hi) || !(above.lo >= claim.hi)) return false;
  }
  return true;
}

#define CEDAR_INSTANTIATE(n)                                                              \
  template class TreeShape<n>;                                                            \
  template IBox<n> centre_of<n>(const Frame<n>&, const Index<n>&);                        \
  template IBox<n> centres_between<n>(const Frame<n>&, const Index<n>&, const Index<n>&); \
  template std::optional<IBox<n>> enclosing_box<n>(const Node&, bool);                    \
  template bool surround_certified<n>(const Node&, const Frame<n>&, std::int32_t, const Interval&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar::verify
