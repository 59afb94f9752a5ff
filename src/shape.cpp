// SPEC §2, seed §3.1 and Alg 5–7: shape builders (validation and certification flags), the
// compiler from the node tree to the tape, certified bounding boxes, and the printout.

#include "cedar/shape.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <sstream>
#include <utility>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "core/sabotage.hpp"

namespace cedar {

const char* node_name(NodeKind kind) noexcept {
  switch (kind) {
    case NodeKind::ball:
      return "ball";
    case NodeKind::box:
      return "box";
    case NodeKind::rounded_box:
      return "rounded_box";
    case NodeKind::half_space:
      return "half_space";
    case NodeKind::capsule:
      return "capsule";
    case NodeKind::cylinder:
      return "cylinder";
    case NodeKind::torus:
      return "torus";
    case NodeKind::union_of:
      return "union";
    case NodeKind::intersection:
      return "intersection";
    case NodeKind::difference:
      return "difference";
    case NodeKind::complement:
      return "complement";
    case NodeKind::offset:
      return "offset";
    case NodeKind::translate:
      return "translate";
    case NodeKind::rotate:
      return "rotate";
    case NodeKind::scale:
      return "scale";
  }
  return "?";
}

namespace {

using detail::format_scalar;
using NodePtr = std::shared_ptr<const Node>;

// ---- validation: messages are "<field>: <problem>"; the scene parser prefixes the JSON path ----

[[noreturn]] void fail(const std::string& field, const std::string& problem) {
  throw Error(field + ": " + problem);
}
std::string indexed(const char* field, int i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

bool finite(const Interval& x) {
  return !x.is_empty() && std::isfinite(x.lo) && std::isfinite(x.hi);
}

void check_finite(const Interval& x, const std::string& field) {
  if (!finite(x)) fail(field, "must be a finite number or interval, got " + format_scalar(x));
}
template <int n>
void check_finite(const IBox<n>& v, const char* field) {
  for (int i = 0; i < n; ++i) check_finite(v[i], indexed(field, i));
}
void check_positive(const Interval& x, const char* field) {
  check_finite(x, field);
  if (!(x.lo > 0.0)) fail(field, "must be > 0, got " + format_scalar(x));
}
void check_nonnegative(const Interval& x, const std::string& field) {
  check_finite(x, field);
  if (!(x.lo >= 0.0)) fail(field, "must be >= 0, got " + format_scalar(x));
}
template <int n>
void check_nonnegative(const IBox<n>& v, const char* field) {
  for (int i = 0; i < n; ++i) check_nonnegative(v[i], indexed(field, i));
}
/// ‖v‖, outward rounded.
template <int n>
Interval norm(const IBox<n>& v) {
  Interval s = sqr(v[0]);
  for (int i = 1; i < n; ++i) s = s + sqr(v[i]);
  return sqrt(s);
}

template <int n>
Interval checked_norm(const IBox<n>& v, const char* field) {
  check_finite(v, field);
  const Interval len = norm<n>(v);
  if (!(len.lo > 0.0)) fail(field, "must not be (or, as a tolerance, contain) the zero vector");
  return len;
}

template <int n>
void append(std::vector<Interval>& out, const IBox<n>& v) {
  out.insert(out.end(), v.c.begin(), v.c.end());
}
template <int n>
IBox<n> vec_param(const Node& node, int offset) {
  IBox<n> v;
  for (int i = 0; i < n; ++i) v[i] = node.params[static_cast<std::size_t>(offset + i)];
  return v;
}

template <int n>
NodePtr make_primitive(NodeKind kind, std::vector<Interval> params, bool convex = true) {
  auto node = std::make_shared<Node>();
  node->kind = kind;
  node->dimension = n;
  node->params = std::move(params);
  node->upper = node->lower = true;
  node->convex = convex;
  return node;
}

template <int n>
std::shared_ptr<Node> make_operator(NodeKind kind, std::vector<NodePtr> children,
                                    std::vector<Interval> params = {}) {
  auto node = std::make_shared<Node>();
  node->kind = kind;
  node->dimension = n;
  node->params = std::move(params);
  node->children = std::move(children);
  return node;
}

template <int n>
std::vector<NodePtr> roots(const std::vector<Shape<n>>& shapes) {
  std::vector<NodePtr> r;
  r.reserve(shapes.size());
  for (const Shape<n>& s : shapes) r.push_back(s.root_ptr());
  return r;
}

// ---- derived constants (outward-rounded, computed with the safe Interval operations) ----------

template <int n>
IBox<n> unit(const IBox<n>& v, const Interval& len) {
  IBox<n> u;
  for (int i = 0; i < n; ++i) u[i] = v[i] / len;
  return u;
}

/// The rotation matrix R (row-major, n×n intervals) of a rotate node.
template <int n>
std::vector<Interval> rotation_matrix(const Node& node) {
  if constexpr (n == 2) {
    const Interval c = cos_degrees(node.params[0]), s = sin_degrees(node.params[0]);
    return {c, -s, s, c};
  } else if constexpr (n == 3) {
    const IBox<3> axis = vec_param<3>(node, 0);
    const Interval len = norm<3>(axis);
    const IBox<3> k = unit<3>(axis, len);
    const Interval c = cos_degrees(node.params[3]), s = sin_degrees(node.params[3]);
    const Interval t = Interval(1.0) - c;
    // Rodrigues: R = c·I + s·[k]× + (1 − c)·k kᵀ.
    const Interval kx = k[0], ky = k[1], kz = k[2];
    return {c + t * kx * kx,      t * kx * ky - s * kz, t * kx * kz + s * ky,
            t * ky * kx + s * kz, c + t * ky * ky,      t * ky * kz - s * kx,
            t * kz * kx - s * ky, t * kz * ky + s * kx, c + t * kz * kz};
  } else {
    (void)node;
    return {};
  }
}

// ---- the compiler: node tree → tape ----------------------------------------------------------

template <int n>
class Compiler {
 public:
  Tape<n> compile(const Node& root) {
    const std::uint32_t input = emit(Op::input, 0, 0, {});
    node(root, input);
    return Tape<n>(std::move(code_), std::move(params_));
  }

 private:
  std::vector<Instruction> code_;
  std::vector<Interval> params_;

  std::uint32_t emit(Op op, std::uint32_t a, std::uint32_t b, std::span<const Interval> params) {
    Instruction ins{op, a, b, static_cast<std::uint32_t>(params_.size())};
    params_.insert(params_.end(), params.begin(), params.end());
    code_.push_back(ins);
    return static_cast<std::uint32_t>(code_.size() - 1);
  }
  std::uint32_t emit(Op op, std::uint32_t a, std::initializer_list<Interval> params) {
    return emit(op, a, 0, std::span<const Interval>(params.begin(), params.size()));
  }
  std::uint32_t fold(Op op, std::span<const std::uint32_t> values) {
    std::uint32_t acc = values[0];
    for (std::size_t i = 1; i < values.size(); ++i) acc = emit(op, acc, values[i], {});
    return acc;
  }

  std::uint32_t node(const Node& nd, std::uint32_t point) {
    const std::vector<Interval>& p = nd.params;
    switch (nd.kind) {
      case NodeKind::ball:
        return emit(Op::ball, point, 0, detail::sabotage_tape_ball(p));  // core/sabotage.hpp
      case NodeKind::box:
        return emit(Op::box, point, 0, p);
      case NodeKind::rounded_box:
        return emit(Op::rounded_box, point, 0, p);
      case NodeKind::half_space: {
        // (ν·p − o)/‖ν‖ = u·p − o/‖ν‖ with u = ν/‖ν‖.
        const IBox<n> normal = vec_param<n>(nd, 0);
        const Interval len = norm<n>(normal);
        std::vector<Interval> q;
        append<n>(q, unit<n>(normal, len));
        q.push_back(p[n] / len);
        return emit(Op::half_space, point, 0, q);
      }
      case NodeKind::capsule: {
        const IBox<n> a = vec_param<n>(nd, 0), b = vec_param<n>(nd, n);
        IBox<n> ba;
        Interval baba(0.0);
        for (int i = 0; i < n; ++i) {
          ba[i] = b[i] - a[i];
          baba = baba + sqr(ba[i]);
        }
        if (baba.hi == 0.0) {  // a = b exactly: a ball
          std::vector<Interval> q(p.begin(), p.begin() + n);
          q.push_back(p[2 * n]);
          return emit(Op::ball, point, 0, q);
        }
        std::vector<Interval> q;
        append<n>(q, a);
        append<n>(q, ba);
        q.push_back(baba);
        q.push_back(p[2 * n]);
        return emit(Op::capsule, point, 0, q);
      }
      case NodeKind::cylinder:
      case NodeKind::torus: {
        const IBox<n> axis = vec_param<n>(nd, n);
        const Interval len = norm<n>(axis);
        std::vector<Interval> q(p.begin(), p.begin() + n);
        append<n>(q, unit<n>(axis, len));
        q.push_back(p[2 * n]);
        q.push_back(p[2 * n + 1]);
        return emit(nd.kind == NodeKind::cylinder ? Op::cylinder : Op::torus, point, 0, q);
      }
      case NodeKind::union_of:
      case NodeKind::intersection: {
        std::vector<std::uint32_t> v;
        for (const NodePtr& c : nd.children) v.push_back(node(*c, point));
        return fold(nd.kind == NodeKind::union_of ? Op::minimum : Op::maximum, v);
      }
      case NodeKind::difference: {
        // A ∖ (B ∪ C …): max(h_A, −h_B, −h_C, …).
        std::vector<std::uint32_t> v{node(*nd.children[0], point)};
        for (std::size_t i = 1; i < nd.children.size(); ++i) {
          v.push_back(emit(Op::negate, node(*nd.children[i], point), {}));
        }
        return fold(Op::maximum, v);
      }
      case NodeKind::complement:
        return emit(Op::negate, node(*nd.children[0], point), {});
      case NodeKind::offset:
        return emit(Op::offset, node(*nd.children[0], point), {p[0]});
      case NodeKind::translate:
        return node(*nd.children[0], emit(Op::translate, point, 0, p));
      case NodeKind::rotate: {
        const std::vector<Interval> r = rotation_matrix<n>(nd);
        std::vector<Interval> rt(r.size());  // Rᵀ, row-major: the child sees Rᵀp = R⁻¹p
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j)
            rt[static_cast<std::size_t>(i * n + j)] = r[static_cast<std::size_t>(j * n + i)];
        return node(*nd.children[0], emit(Op::rotate, point, 0, rt));
      }
      case NodeKind::scale: {
        const std::uint32_t inner = node(*nd.children[0], emit(Op::scale, point, 0, p));
        // |s|·h(p/s) for a uniform scale; min|sᵢ|·h(S⁻¹p) otherwise (weak).
        Interval k = abs(p[0]);
        for (int i = 1; i < n; ++i) k = min(k, abs(p[static_cast<std::size_t>(i)]));
        if (k.lo == 1.0 && k.hi == 1.0) return inner;
        return emit(Op::multiply, inner, {k});
      }
    }
    return 0;
  }
};

// ---- bounds --------------------------------------------------------------------------------

template <int n>
Bounds<n> bounded(const IBox<n>& b) {
  Bounds<n> r;
  r.kind = Bounds<n>::Kind::bounded;
  for (int i = 0; i < n; ++i) {
    r.box.lo[i] = b[i].lo;
    r.box.hi[i] = b[i].hi;
  }
  return r;
}
template <int n>
IBox<n> ibox(const Bounds<n>& b) {
  return to_ibox<n>(b.box);
}

template <int n>
Bounds<n> node_bounds(const Node& nd) {
  using Kind = typename Bounds<n>::Kind;
  const std::vector<Interval>& p = nd.params;
  auto around = [](const IBox<n>& c, const IBox<n>& e) {
    IBox<n> b;
    for (int i = 0; i < n; ++i) b[i] = hull(c[i] - e[i], c[i] + e[i]);
    return b;
  };
  auto uniform = [](const Interval& x) {
    IBox<n> e;
    for (int i = 0; i < n; ++i) e[i] = x;
    return e;
  };
  switch (nd.kind) {
    case NodeKind::ball:
      return bounded<n>(around(vec_param<n>(nd, 0), uniform(p[n])));
    case NodeKind::box:
      return bounded<n>(around(vec_param<n>(nd, 0), vec_param<n>(nd, n)));
    case NodeKind::rounded_box: {
      IBox<n> e = vec_param<n>(nd, n);
      for (int i = 0; i < n; ++i) e[i] = e[i] + p[2 * n];
      return bounded<n>(around(vec_param<n>(nd, 0), e));
    }
    case NodeKind::half_space:
      return Bounds<n>{};
    case NodeKind::capsule: {
      const IBox<n> a = vec_param<n>(nd, 0), b = vec_param<n>(nd, n);
      IBox<n> h;
      for (int i = 0; i < n; ++i) h[i] = hull(a[i], b[i]);
      return bounded<n>(around(h, uniform(p[2 * n])));
    }
    case NodeKind::cylinder:
    case NodeKind::torus: {
      // Extent along axis i: cylinder hl·|uᵢ| + r·√(1 − uᵢ²); torus R·√(1 − uᵢ²) + r.
      const IBox<n> axis = vec_param<n>(nd, n);
      const Interval len = norm<n>(axis);
      IBox<n> e;
      for (int i = 0; i < n; ++i) {
        const Interval u = axis[i] / len;
        const Interval across = sqrt(max(Interval(1.0) - sqr(u), Interval(0.0)));
        e[i] = nd.kind == NodeKind::cylinder ? p[2 * n + 1] * abs(u) + p[2 * n] * across
                                             : p[2 * n] * across + p[2 * n + 1];
      }
      return bounded<n>(around(vec_param<n>(nd, 0), e));
    }
    case NodeKind::union_of: {
      Bounds<n> r;
      r.kind = Kind::empty;
      for (const NodePtr& c : nd.children) {
        const Bounds<n> b = node_bounds<n>(*c);
        if (b.kind == Kind::unbounded) return b;
        if (b.kind == Kind::empty) continue;
        if (r.kind == Kind::empty) {
          r = b;
        } else {
          for (int i = 0; i < n; ++i) {
            r.box.lo[i] = std::min(r.box.lo[i], b.box.lo[i]);
            r.box.hi[i] = std::max(r.box.hi[i], b.box.hi[i]);
          }
        }
      }
      return r;
    }
    case NodeKind::intersection: {
      Bounds<n> r;  // unbounded until a bounded child constrains it
      for (const NodePtr& c : nd.children) {
        const Bounds<n> b = node_bounds<n>(*c);
        if (b.kind == Kind::unbounded) continue;
        if (b.kind == Kind::empty) return b;
        if (r.kind == Kind::unbounded) {
          r = b;
        } else {
          for (int i = 0; i < n; ++i) {
            r.box.lo[i] = std::max(r.box.lo[i], b.box.lo[i]);
            r.box.hi[i] = std::min(r.box.hi[i], b.box.hi[i]);
            if (r.box.lo[i] > r.box.hi[i]) {
              r.kind = Kind::empty;
              return r;
            }
          }
        }
      }
      return r;
    }
    case NodeKind::difference:
      return node_bounds<n>(*nd.children[0]);
    case NodeKind::complement: {
      const Node& c = *nd.children[0];
      if (c.kind == NodeKind::complement) return node_bounds<n>(*c.children[0]);
      return Bounds<n>{};
    }
    case NodeKind::offset: {
      Bounds<n> b = node_bounds<n>(*nd.children[0]);
      if (b.kind != Kind::bounded || !(p[0].hi > 0.0)) return b;
      return bounded<n>(around(ibox<n>(b), uniform(Interval(0.0, p[0].hi))));
    }
    case NodeKind::translate: {
      Bounds<n> b = node_bounds<n>(*nd.children[0]);
      if (b.kind != Kind::bounded) return b;
      IBox<n> x = ibox<n>(b);
      for (int i = 0; i < n; ++i) x[i] = x[i] + p[static_cast<std::size_t>(i)];
      return bounded<n>(x);
    }
    case NodeKind::rotate: {
      Bounds<n> b = node_bounds<n>(*nd.children[0]);
      if (b.kind != Kind::bounded) return b;
      const IBox<n> x = ibox<n>(b);
      const std::vector<Interval> r = rotation_matrix<n>(nd);
      IBox<n> y;
      for (int i = 0; i < n; ++i) {
        Interval s(0.0);
        for (int j = 0; j < n; ++j) s = s + r[static_cast<std::size_t>(i * n + j)] * x[j];
        y[i] = s;
      }
      return bounded<n>(y);
    }
    case NodeKind::scale: {
      Bounds<n> b = node_bounds<n>(*nd.children[0]);
      if (b.kind != Kind::bounded) return b;
      IBox<n> x = ibox<n>(b);
      for (int i = 0; i < n; ++i) x[i] = x[i] * p[static_cast<std::size_t>(i)];
      return bounded<n>(x);
    }
  }
  return Bounds<n>{};
}

// ---- printout ------------------------------------------------------------------------------

std::string certification(const Node& nd) {
  if (nd.exact()) return "exact";
  if (nd.upper) return "weak: upper bound";
  if (nd.lower) return "weak: lower bound";
  return "weak";
}

template <int n>
std::string vector_text(const Node& nd, int offset, int count) {
  std::string s = "(";
  for (int i = 0; i < count; ++i) {
    if (i) s += ", ";
    s += format_scalar(nd.params[static_cast<std::size_t>(offset + i)]);
  }
  return s + ")";
}

template <int n>
std::string parameters_text(const Node& nd) {
  const auto& p = nd.params;
  const auto v = [&](int offset) { return vector_text<n>(nd, offset, n); };
  switch (nd.kind) {
    case NodeKind::ball:
      return "center " + v(0) + " radius " + format_scalar(p[n]);
    case NodeKind::box:
      return "center " + v(0) + " half " + v(n);
    case NodeKind::rounded_box:
      return "center " + v(0) + " half " + v(n) + " radius " + format_scalar(p[2 * n]);
    case NodeKind::half_space:
      return "normal " + v(0) + " offset " + format_scalar(p[n]);
    case NodeKind::capsule:
      return "a " + v(0) + " b " + v(n) + " radius " + format_scalar(p[2 * n]);
    case NodeKind::cylinder:
      return "center " + v(0) + " axis " + v(n) + " radius " + format_scalar(p[2 * n]) +
             " half_length " + format_scalar(p[2 * n + 1]);
    case NodeKind::torus:
      return "center " + v(0) + " axis " + v(n) + " major " + format_scalar(p[2 * n]) + " minor " +
             format_scalar(p[2 * n + 1]);
    case NodeKind::offset:
      return "by " + format_scalar(p[0]);
    case NodeKind::translate:
      return "by " + v(0);
    case NodeKind::rotate:
      if (n == 3) return "axis " + v(0) + " degrees " + format_scalar(p[3]);
      return "degrees " + format_scalar(p[0]);
    case NodeKind::scale: {
      bool same = true;
      for (int i = 1; i < n; ++i)
        same = same && same_set(p[static_cast<std::size_t>(i)], p[0]) && p[0].is_point();
      return same ? "by " + format_scalar(p[0]) : "by " + v(0);
    }
    default:
      return "";
  }
}

template <int n>
void describe_node(const Node& nd, const std::string& prefix, const std::string& child_prefix,
                   std::ostringstream& out) {
  std::string line = prefix + node_name(nd.kind);
  const std::string params = parameters_text<n>(nd);
  if (!params.empty()) line += " " + params;
  out << line << "  [" << certification(nd) << "]\n";
  for (std::size_t i = 0; i < nd.children.size(); ++i) {
    const bool last = i + 1 == nd.children.size();
    describe_node<n>(*nd.children[i], child_prefix + (last ? "└─ " : "├─ "),
                     child_prefix + (last ? "   " : "│  "), out);
  }
}

}  // namespace

// ---- Shape -----------------------------------------------------------------------------------

template <int n>
Shape<n>::Shape(std::shared_ptr<const Node> root) : root_(std::move(root)) {
  if (!root_ || root_->dimension != n) throw Error("shape: node tree of the wrong dimension");
  tape_ = std::make_shared<const Tape<n>>(Compiler<n>().compile(*root_));
}

template <int n>
Bounds<n> Shape<n>::bounds() const {
  return node_bounds<n>(*root_);
}

template <int n>
std::string Shape<n>::describe() const {
  std::ostringstream out;
  describe_node<n>(*root_, "", "", out);
  return out.str();
}

// ---- builders ------------------------------------------------------------------------------

template <int n>
Shape<n> ball(const IBox<n>& center, Interval radius) {
  check_finite<n>(center, "center");
  check_positive(radius, "radius");
  std::vector<Interval> p(center.c.begin(), center.c.end());
  p.push_back(radius);
  return Shape<n>(make_primitive<n>(NodeKind::ball, std::move(p)));
}

template <int n>
Shape<n> box(const IBox<n>& center, const IBox<n>& half) {
  check_finite<n>(center, "center");
  check_nonnegative<n>(half, "half");
  std::vector<Interval> p;
  append<n>(p, center);
  append<n>(p, half);
  return Shape<n>(make_primitive<n>(NodeKind::box, std::move(p)));
}

template <int n>
Shape<n> rounded_box(const IBox<n>& center, const IBox<n>& half, Interval radius) {
  check_finite<n>(center, "center");
  check_nonnegative<n>(half, "half");
  check_nonnegative(radius, "radius");
  std::vector<Interval> p;
  append<n>(p, center);
  append<n>(p, half);
  p.push_back(radius);
  return Shape<n>(make_primitive<n>(NodeKind::rounded_box, std::move(p)));
}

template <int n>
Shape<n> half_space(const IBox<n>& normal, Interval offset_value) {
  checked_norm<n>(normal, "normal");
  check_finite(offset_value, "offset");
  std::vector<Interval> p;
  append<n>(p, normal);
  p.push_back(offset_value);
  return Shape<n>(make_primitive<n>(NodeKind::half_space, std::move(p)));
}

template <int n>
Shape<n> capsule(const IBox<n>& a, const IBox<n>& b, Interval radius) {
  check_finite<n>(a, "a");
  check_finite<n>(b, "b");
  check_positive(radius, "radius");
  std::vector<Interval> p;
  append<n>(p, a);
  append<n>(p, b);
  p.push_back(radius);
  return Shape<n>(make_primitive<n>(NodeKind::capsule, std::move(p)));
}

Shape<3> cylinder(const IBox<3>& center, const IBox<3>& axis, Interval radius,
                  Interval half_length) {
  check_finite<3>(center, "center");
  checked_norm<3>(axis, "axis");
  check_positive(radius, "radius");
  check_positive(half_length, "half_length");
  std::vector<Interval> p;
  append<3>(p, center);
  append<3>(p, axis);
  p.push_back(radius);
  p.push_back(half_length);
  return Shape<3>(make_primitive<3>(NodeKind::cylinder, std::move(p)));
}

Shape<3> torus(const IBox<3>& center, const IBox<3>& axis, Interval major, Interval minor) {
  check_finite<3>(center, "center");
  checked_norm<3>(axis, "axis");
  check_positive(major, "major");
  check_positive(minor, "minor");
  // With minor > major the tube crosses the axis and |q| − minor is no longer the distance.
  if (!(minor.hi <= major.lo)) {
    fail("minor", "must be <= major (" + format_scalar(major) + "), got " + format_scalar(minor));
  }
  std::vector<Interval> p;
  append<3>(p, center);
  append<3>(p, axis);
  p.push_back(major);
  p.push_back(minor);
  return Shape<3>(make_primitive<3>(NodeKind::torus, std::move(p), /*convex=*/false));
}

template <int n>
Shape<n> unite(const std::vector<Shape<n>>& shapes) {
  if (shapes.empty()) throw Error("union: must list at least one shape");
  auto node = make_operator<n>(NodeKind::union_of, roots<n>(shapes));
  node->upper =
      std::all_of(shapes.begin(), shapes.end(), [](const Shape<n>& s) { return s.root().upper; });
  node->lower = shapes.size() == 1 && shapes[0].root().lower;
  node->convex = shapes.size() == 1 && shapes[0].root().convex;
  return Shape<n>(node);
}

template <int n>
Shape<n> intersection(const std::vector<Shape<n>>& shapes) {
  if (shapes.empty()) throw Error("intersection: must list at least one shape");
  auto node = make_operator<n>(NodeKind::intersection, roots<n>(shapes));
  node->lower =
      std::all_of(shapes.begin(), shapes.end(), [](const Shape<n>& s) { return s.root().lower; });
  node->upper = shapes.size() == 1 && shapes[0].root().upper;
  node->convex =
      std::all_of(shapes.begin(), shapes.end(), [](const Shape<n>& s) { return s.root().convex; });
  return Shape<n>(node);
}

template <int n>
Shape<n> difference(const Shape<n>& first, const std::vector<Shape<n>>& others) {
  if (others.empty())
    throw Error("difference: must list the shape and at least one shape to subtract");
  std::vector<NodePtr> children{first.root_ptr()};
  for (const Shape<n>& s : others) children.push_back(s.root_ptr());
  auto node = make_operator<n>(NodeKind::difference, std::move(children));
  node->lower = first.root().lower && std::all_of(others.begin(), others.end(),
                                                  [](const Shape<n>& s) { return s.root().upper; });
  node->upper = false;
  node->convex = false;
  return Shape<n>(node);
}

template <int n>
Shape<n> complement(const Shape<n>& shape) {
  auto node = make_operator<n>(NodeKind::complement, {shape.root_ptr()});
  node->upper = shape.root().lower;
  node->lower = shape.root().upper;
  node->convex = false;
  return Shape<n>(node);
}

template <int n>
Shape<n> offset(const Shape<n>& shape, Interval r) {
  check_finite(r, "by");
  const Node& c = shape.root();
  if (r.hi > 0.0 && !c.upper) {
    fail("by", std::string("cannot dilate (by > 0) a shape whose interval distance is not an upper "
                           "bound (here: ") +
                   node_name(c.kind) +
                   "); it may under-report exterior distances, and the dilation would then claim "
                   "interior it cannot certify. Dilate the parts before combining them "
                   "(docs/scene.md, \"offset\")");
  }
  if (r.lo < 0.0 && !c.lower) {
    fail("by", std::string("cannot erode (by < 0) a shape whose interval distance is not a lower "
                           "bound (here: ") +
                   node_name(c.kind) +
                   "); it may under-report interior depths, and the erosion would then claim "
                   "exterior it cannot certify. Erode the parts before combining them "
                   "(docs/scene.md, \"offset\")");
  }
  auto node = make_operator<n>(NodeKind::offset, {shape.root_ptr()}, {r});
  node->upper = r.lo >= 0.0;
  node->lower = r.hi <= 0.0 || (c.exact() && c.convex);  // Theorem 1 for r ≥ 0
  node->convex = c.convex;
  return Shape<n>(node);
}

template <int n>
Shape<n> translate(const Shape<n>& shape, const IBox<n>& by) {
  check_finite<n>(by, "by");
  auto node = make_operator<n>(NodeKind::translate, {shape.root_ptr()},
                               std::vector<Interval>(by.c.begin(), by.c.end()));
  node->upper = shape.root().upper;
  node->lower = shape.root().lower;
  node->convex = shape.root().convex;
  return Shape<n>(node);
}

namespace {
template <int n>
Shape<n> rigid(const Shape<n>& shape, NodeKind kind, std::vector<Interval> params) {
  auto node = make_operator<n>(kind, {shape.root_ptr()}, std::move(params));
  node->upper = shape.root().upper;
  node->lower = shape.root().lower;
  node->convex = shape.root().convex;
  return Shape<n>(node);
}
}  // namespace

Shape<2> rotate(const Shape<2>& shape, Interval degrees) {
  check_finite(degrees, "degrees");
  return rigid<2>(shape, NodeKind::rotate, {degrees});
}

Shape<3> rotate(const Shape<3>& shape, const IBox<3>& axis, Interval degrees) {
  checked_norm<3>(axis, "axis");
  check_finite(degrees, "degrees");
  return rigid<3>(shape, NodeKind::rotate, {axis[0], axis[1], axis[2], degrees});
}

template <int n>
Shape<n> scale(const Shape<n>& shape, Interval s) {
  IBox<n> v;
  for (int i = 0; i < n; ++i) v[i] = s;
  check_finite(s, "by");
  if (s.lo <= 0.0 && s.hi >= 0.0) fail("by", "must be nonzero, got " + format_scalar(s));
  if (!s.is_point()) {
    // An interval uniform factor: the family {s·A}; |s|·h(p/s) still encloses every member.
    auto node = make_operator<n>(NodeKind::scale, {shape.root_ptr()},
                                 std::vector<Interval>(v.c.begin(), v.c.end()));
    node->upper = shape.root().upper;
    node->lower = shape.root().lower;
    node->convex = shape.root().convex;
    return Shape<n>(node);
  }
  return scale<n>(shape, v);
}

template <int n>
Shape<n> scale(const Shape<n>& shape, const IBox<n>& s) {
  check_finite<n>(s, "by");
  bool uniform = s[0].is_point();
  for (int i = 0; i < n; ++i) {
    if (s[i].lo <= 0.0 && s[i].hi >= 0.0)
      fail(indexed("by", i), "must be nonzero, got " + format_scalar(s[i]));
    uniform = uniform && s[i].is_point() && s[i].lo == s[0].lo;
  }
  auto node = make_operator<n>(NodeKind::scale, {shape.root_ptr()},
                               std::vector<Interval>(s.c.begin(), s.c.end()));
  node->upper = uniform && shape.root().upper;
  node->lower = uniform && shape.root().lower;
  node->convex = shape.root().convex;
  return Shape<n>(node);
}

#define CEDAR_INSTANTIATE_SHAPE(N)                                                \
  template class Shape<N>;                                                        \
  template Shape<N> ball<N>(const IBox<N>&, Interval);                            \
  template Shape<N> box<N>(const IBox<N>&, const IBox<N>&);                       \
  template Shape<N> rounded_box<N>(const IBox<N>&, const IBox<N>&, Interval);     \
  template Shape<N> half_space<N>(const IBox<N>&, Interval);                      \
  template Shape<N> capsule<N>(const IBox<N>&, const IBox<N>&, Interval);         \
  template Shape<N> unite<N>(const std::vector<Shape<N>>&);                       \
  template Shape<N> intersection<N>(const std::vector<Shape<N>>&);                \
  template Shape<N> difference<N>(const Shape<N>&, const std::vector<Shape<N>>&); \
  template Shape<N> complement<N>(const Shape<N>&);                               \
  template Shape<N> offset<N>(const Shape<N>&, Interval);                         \
  template Shape<N> translate<N>(const Shape<N>&, const IBox<N>&);                \
  template Shape<N> scale<N>(const Shape<N>&, Interval);                          \
  template Shape<N> scale<N>(const Shape<N>&, const IBox<N>&);

CEDAR_INSTANTIATE_SHAPE(1)
CEDAR_INSTANTIATE_SHAPE(2)
CEDAR_INSTANTIATE_SHAPE(3)
CEDAR_INSTANTIATE_SHAPE(4)

}  // namespace cedar
