// docs/mesh_import.md "Bounding volume hierarchy" (see bvh.hpp).

#include "mesh_import/bvh.hpp"

#include <algorithm>
#include <cmath>

#include "cedar/detail/interval_upward.hpp"
#include "core/exact_predicates.hpp"

namespace cedar::mesh_import {
namespace {

// Exactly collinear: every coordinate-plane projection has zero exact orientation.
bool exactly_collinear(const std::array<Vec<3>, 3>& v) {
  for (int i = 0; i < 3; ++i) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    if (exact::orient2(v[0][a], v[0][b], v[1][a], v[1][b], v[2][a], v[2][b]) != 0) return false;
  }
  return true;
}

// The kernel's enclosures, and the plain bounds' directions from them (in upward rounding; not
// inlined so that no arithmetic crosses the mode switch).
[[gnu::noinline]] void enclose(Triangle& t, Enclosure& enc) {
  const RoundingScope scope(RoundingScope::Mode::upward);
  namespace iv = upward::unchecked;
  const auto pt = [](double x) { return Interval::raw(x, x); };
  for (int k = 0; k < 3; ++k) {
    const Vec<3>& u = t.v[static_cast<std::size_t>(k)];
    const Vec<3>& w = t.v[static_cast<std::size_t>((k + 1) % 3)];
    Interval ee = pt(0.0);
    for (int i = 0; i < 3; ++i) {
      const Interval e = iv::sub(pt(w[i]), pt(u[i]));
      enc.edge[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] = e;
      ee = iv::add(ee, iv::sqr(e));
    }
    enc.edge_length2[static_cast<std::size_t>(k)] = ee;
  }
  std::array<Interval, 3> e1;
  for (int i = 0; i < 3; ++i)
    e1[static_cast<std::size_t>(i)] = iv::sub(pt(t.v[2][i]), pt(t.v[0][i]));
  const auto& e0 = enc.edge[0];
  const std::array<Interval, 3> n = {iv::sub(iv::mul(e0[1], e1[2]), iv::mul(e0[2], e1[1])),
                                     iv::sub(iv::mul(e0[2], e1[0]), iv::mul(e0[0], e1[2])),
                                     iv::sub(iv::mul(e0[0], e1[1]), iv::mul(e0[1], e1[0]))};
  Interval nn = pt(0.0);
  for (const Interval& c : n) nn = iv::add(nn, iv::sqr(c));
  enc.normal_length = iv::sqrt(nn);
  if (enc.normal_length.lo > 0.0)
    for (std::size_t i = 0; i < 3; ++i) enc.unit_normal[i] = iv::div(n[i], enc.normal_length);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& e = enc.edge[k];
    enc.side[k] = {iv::sub(iv::mul(n[1], e[2]), iv::mul(n[2], e[1])),
                   iv::sub(iv::mul(n[2], e[0]), iv::mul(n[0], e[2])),
                   iv::sub(iv::mul(n[0], e[1]), iv::mul(n[1], e[0]))};
  }
  // The plane bound's directions: the midpoints of enclosures of the exact unit vectors, and the
  // largest distance from a midpoint to its enclosure's ends (rounded up).
  t.nondegenerate = enc.normal_length.lo > 0.0;
  if (t.collinear || !t.nondegenerate) return;
  double error = 0.0;
  const auto take = [&](const Interval& c, double& out) {
    out = 0.5 * (c.lo + c.hi);
    error = upward::fmax2(error, upward::fmax2(c.hi - out, out - c.lo));
  };
  for (std::size_t i = 0; i < 3; ++i) take(enc.unit_normal[i], t.dir[0][i]);
  for (std::size_t k = 0; k < 3; ++k) {
    Interval ss = pt(0.0);
    for (const Interval& c : enc.side[k]) ss = iv::add(ss, iv::sqr(c));
    const Interval length = iv::sqrt(ss);
    if (!(length.lo > 0.0)) return;
    for (std::size_t i = 0; i < 3; ++i)
      take(iv::div(Interval::raw(-enc.side[k][i].hi, -enc.side[k][i].lo), length), t.dir[k + 1][i]);
  }
  if (!(error <= 0x1p-30)) return;
  t.plane_mu = error + 0x1p-48;
  for (std::size_t k = 1; k < 3; ++k) {
    double span = 0.0;
    for (int i = 0; i < 3; ++i) span += upward::fmax2(t.v[k][i] - t.v[0][i], t.v[0][i] - t.v[k][i]);
    t.plane_span = upward::fmax2(t.plane_span, span);
  }
  // (plane_span ≥ 2⁻⁵⁰⁰: the margins then exceed any underflow in the bounds' products.)
  t.planes = std::isfinite(t.plane_mu) && std::isfinite(t.plane_span) && t.plane_span >= 0x1p-500;
}

}  // namespace

Triangle make_triangle(const Mesh<3>& mesh, std::uint32_t k, Enclosure& e) {
  const auto& s = mesh.simplices[k];
  Triangle t;
  for (std::size_t j = 0; j < 3; ++j) t.v[j] = mesh.vertices[s[j]];
  t.lo = t.hi = t.v[0];
  for (std::size_t j = 1; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      t.lo[i] = std::min(t.lo[i], t.v[j][i]);
      t.hi[i] = std::max(t.hi[i], t.v[j][i]);
    }
  t.collinear = exactly_collinear(t.v);
  enclose(t, e);
  return t;
}

void Bvh::make_boxes(const Mesh<3>& mesh) {
  const std::size_t n = mesh.simplices.size();
  boxes_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& s = mesh.simplices[k];
    auto& [lo, hi] = boxes_[k];
    lo = hi = mesh.vertices[s[0]];
    for (std::size_t j = 1; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], mesh.vertices[s[j]][i]);
        hi[i] = std::max(hi[i], mesh.vertices[s[j]][i]);
      }
  }
}

void Bvh::make_triangles(const Mesh<3>& mesh, Enclosures which) {
  triangles_.reserve(order_.size());
  for (const std::uint32_t k : order_) {
    Enclosure e;
    Triangle& t = triangles_.emplace_back(make_triangle(mesh, k, e));
    if (which == Enclosures::all || !t.planes) {
      t.enclosure = static_cast<std::uint32_t>(enclosures_.size());
      enclosures_.push_back(e);
    }
  }
  enclosures_.shrink_to_fit();
  boxes_ = {};
  order_ = {};
}

Bvh::Bvh(const Mesh<3>& mesh, Enclosures which) {
  // The splits permute indices into the triangles' boxes; the (large) triangles are then made
  // once, in the final order. nth_element's steps depend only on its comparisons, so the order
  // is the one sorting the triangles themselves would give.
  const std::size_t n = mesh.simplices.size();
  make_boxes(mesh);
  if (n == 0) return;
  nodes_.reserve(2 * n / kLeafTriangles + 2);
  nodes_.emplace_back();
  order_.resize(n);
  for (std::uint32_t k = 0; k < n; ++k) order_[k] = k;
  build_into(0, 0, static_cast<std::uint32_t>(n), 0);
  make_triangles(mesh, which);
}

Bvh::Bvh(const Mesh<3>& mesh, Enclosures which, const Keep& keep) {
  // The whole mesh's tree gives the order (its leaves left to right: the order visit() lists
  // triangles in); the kept triangles keep that order, in a tree of their own.
  const std::size_t n = mesh.simplices.size();
  make_boxes(mesh);
  if (n == 0) return;
  std::vector<char> kept_flag(n);
  for (std::size_t k = 0; k < n; ++k) kept_flag[k] = keep(boxes_[k][0], boxes_[k][1]) ? 1 : 0;
  order_.resize(n);
  for (std::uint32_t k = 0; k < n; ++k) order_[k] = k;
  order_into(0, static_cast<std::uint32_t>(n), 0, kept_flag);
  std::size_t kept = 0;
  for (const std::uint32_t k : order_)
    if (kept_flag[k]) order_[kept++] = k;
  order_.resize(kept);
  order_.shrink_to_fit();
  if (kept == 0) {
    boxes_ = {};
    order_ = {};
    return;
  }
  nodes_.reserve(2 * kept / kLeafTriangles + 2);
  nodes_.emplace_back();
  build_in_order(0, 0, static_cast<std::uint32_t>(kept));
  make_triangles(mesh, which);
}

// build_into's order of triangles [first, first + count) without its nodes: the same box, axis
// and split at every node, so the same order, but no descent into a part that holds no kept
// triangle (its order is never used; the other parts' ranges do not depend on it).
void Bvh::order_into(std::uint32_t first, std::uint32_t count, int depth,
                     const std::vector<char>& kept) {
  bool any = false;
  for (std::uint32_t k = first; k < first + count && !any; ++k) any = kept[order_[k]] != 0;
  if (!any || count <= kLeafTriangles || depth >= 100) return;
  const int axis = split_axis(first, count);
  split(first, count, axis);
  const std::uint32_t half = count / 2;
  order_into(first, half, depth + 1, kept);
  order_into(first + half, count - half, depth + 1, kept);
}

void Bvh::build_in_order(std::uint32_t slot, std::uint32_t first, std::uint32_t count) {
  Node node;
  (void)split_axis(first, count, &node);  // the box only
  // Halving: depth ≤ log2(2^32 / 4) = 30.
  const std::uint32_t child = store_node(slot, node, first, count, count <= kLeafTriangles);
  if (child == 0) return;
  const std::uint32_t half = count / 2;
  build_in_order(child, first, half);
  build_in_order(child + 1, first + half, count - half);
}

// The longest axis of the box of triangles [first, first + count) (the node's box in `box`).
int Bvh::split_axis(std::uint32_t first, std::uint32_t count, Node* box) const {
  Vec<3> lo = boxes_[order_[first]][0], hi = boxes_[order_[first]][1];
  for (std::uint32_t k = first + 1; k < first + count; ++k) {
    const auto& b = boxes_[order_[k]];
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], b[0][i]);
      hi[i] = std::max(hi[i], b[1][i]);
    }
  }
  if (box) {
    box->lo = lo;
    box->hi = hi;
  }
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (hi[i] - lo[i] > hi[axis] - lo[axis]) axis = i;
  return axis;
}

// The median split of triangles [first, first + count) along `axis`.
void Bvh::split(std::uint32_t first, std::uint32_t count, int axis) {
  // A total order (ties broken by the other axes): the split is the same on every run.
  const auto before = [axis, this](std::uint32_t ia, std::uint32_t ib) {
    const auto& a = boxes_[ia];
    const auto& b = boxes_[ib];
    for (int j = 0; j < 3; ++j) {
      const int i = (axis + j) % 3;
      const double ca = a[0][i] + a[1][i], cb = b[0][i] + b[1][i];
      if (ca != cb) return ca < cb;
    }
    return false;
  };
  const std::uint32_t half = count / 2;
  const auto begin = order_.begin() + first;
  std::nth_element(begin, begin + half, begin + count, before);
}

std::uint32_t Bvh::store_node(std::uint32_t slot, Node node, std::uint32_t first,
                              std::uint32_t count, bool leaf) {
  if (leaf) {
    node.first = first;
    node.count = count;
    nodes_[slot] = node;
    return 0;
  }
  node.count = 0;
  node.first = static_cast<std::uint32_t>(nodes_.size());
  nodes_[slot] = node;
  nodes_.emplace_back();
  nodes_.emplace_back();
  return node.first;
}

// Fills node `slot` for triangles [first, first + count).
void Bvh::build_into(std::uint32_t slot, std::uint32_t first, std::uint32_t count, int depth) {
  Node node;
  const int axis = split_axis(first, count, &node);
  // visit() keeps at most one pending sibling per level: the depth is capped well below its
  // stack (median splits halve the count, so no real mesh comes near the cap).
  const bool leaf = count <= kLeafTriangles || depth >= 100;
  if (!leaf) split(first, count, axis);
  const std::uint32_t child = store_node(slot, node, first, count, leaf);
  if (child == 0) return;
  const std::uint32_t half = count / 2;
  build_into(child, first, half, depth + 1);
  build_into(child + 1, first + half, count - half, depth + 1);
}

}  // namespace cedar::mesh_import
