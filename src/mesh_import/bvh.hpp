#pragma once
// docs/mesh_import.md "Bounding volume hierarchy": the triangles of a mesh in a binary tree of
// axis-aligned boxes (median split on the longest axis, at most kLeafTriangles per leaf), for the
// two queries of mesh_to_image.cpp — the triangles within a distance of a box (certified, in
// upward rounding) and the triangles a ray along +x may cross (exact comparisons). The boxes are
// the exact minima and maxima of the vertex coordinates: no rounding is involved in building them.
// Built in a fixed order, so every query visits triangles in the same order on every run.

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "cedar/interval.hpp"
#include "cedar/mesh.hpp"

namespace cedar::mesh_import {

/// The interval enclosures of the kernel (point_triangle_distance.hpp,
/// point_triangle_lower_bound), computed once per triangle that needs them.
struct Enclosure {
  // The edges e_k = v_{k+1} − v_k, their squared lengths, and ‖n‖ for the normal
  // n = e_0 × (v_2 − v_0).
  std::array<std::array<Interval, 3>, 3> edge;
  std::array<Interval, 3> edge_length2;
  Interval normal_length;
  // side[k] = n × e_k: the edge function ((v_{k+1} − v_k) × (x − v_k))·n of k is side[k]·(x − v_k).
  std::array<std::array<Interval, 3>, 3> side;
  // n / ‖n‖ (when ‖n‖ > 0 certainly): the plane distance is |unit_normal·(x − v_0)|.
  std::array<Interval, 3> unit_normal;
};

struct Triangle {
  static constexpr std::uint32_t kNoEnclosure = 0xffffffffu;
  std::array<Vec<3>, 3> v;     ///< the vertices in mesh order (orientation)
  Vec<3> lo, hi;               ///< the exact bounding box
  bool collinear = false;      ///< the vertices are exactly collinear (a zero-area triangle)
  bool nondegenerate = false;  ///< ‖n‖ > 0 certainly (its enclosure's lower end)
  // The plain bounds (point_triangle_distance.hpp, plane_bound_squared), when `planes`: dir[0]
  // and dir[1 + k] are plain doubles within plane_error (each coordinate) of the exact unit
  // normal n/‖n‖ and of the exact outward unit normal −side[k]/‖side[k]‖ of the plane through
  // edge k perpendicular to T; plane_mu = plane_error + 2⁻⁴⁸ and plane_span ≥ max_k ‖v_k − v_0‖₁,
  // both rounded up. `planes` is false for collinear or near-degenerate triangles and whenever
  // plane_error > 2⁻³⁰ or plane_span < 2⁻⁵⁰⁰.
  bool planes = false;
  /// Index of the kernel's enclosures (Bvh::enclosure), or kNoEnclosure.
  std::uint32_t enclosure = kNoEnclosure;
  std::array<std::array<double, 3>, 4> dir{};
  double plane_mu = 0.0, plane_span = 0.0;
};

/// Triangle k of the mesh (precondition: its indices in range), with its box, flags and plain
/// bounds' directions; the kernel's enclosures in `e`. The BVH and the scan conversion
/// (scan_convert.cpp, which makes them per column of chunks) both take their triangles from here.
Triangle make_triangle(const Mesh<3>& mesh, std::uint32_t k, Enclosure& e);

class Bvh {
 public:
  static constexpr std::uint32_t kLeafTriangles = 4;
  struct Node {
    Vec<3> lo, hi;
    std::uint32_t first = 0;  ///< leaf: first triangle; inner: index of the left child
    std::uint32_t count = 0;  ///< leaf: triangle count (> 0); inner: 0 (right child = first + 1)
  };

  /// Which triangles keep the kernel's enclosures: all (a TIR's cells are whole boxes, always
  /// bounded by the kernel), or only those without planes (a closed CDR's others take the plain
  /// bound; signs and --thicken need none). The enclosures are 400 bytes a triangle.
  enum class Enclosures { all, without_planes };

  /// Precondition: every index in range (check_mesh_input).
  explicit Bvh(const Mesh<3>& mesh, Enclosures which = Enclosures::all);

  /// Which triangles (by their exact box) a restricted BVH keeps.
  using Keep = std::function<bool(const Vec<3>& lo, const Vec<3>& hi)>;
  /// The BVH of the triangles whose box `keep` accepts, visited in the order the BVH of the whole
  /// mesh visits them: the leaf order of Bvh(mesh) filtered by `keep`, in a tree split by
  /// position in that order. So a query whose leaf test is by the triangle's box, and whose
  /// answer holds only kept triangles, lists the same triangles in the same order as on
  /// Bvh(mesh) (mesh_to_image.cpp's windows of --stream). Only the kept triangles are made and
  /// enclosed; the whole mesh costs its boxes, order and flags while building (about 53 bytes a
  /// triangle, freed), and its tree is split only where a part holds a kept triangle.
  Bvh(const Mesh<3>& mesh, Enclosures which, const Keep& keep);

  const std::vector<Triangle>& triangles() const noexcept { return triangles_; }
  /// PRECONDITION: t.enclosure != Triangle::kNoEnclosure.
  const Enclosure& enclosure(const Triangle& t) const noexcept { return enclosures_[t.enclosure]; }
  /// Bytes held by the triangles, their enclosures and the nodes.
  std::size_t memory_bytes() const noexcept {
    return triangles_.capacity() * sizeof(Triangle) + enclosures_.capacity() * sizeof(Enclosure) +
           nodes_.capacity() * sizeof(Node);
  }
  const Node& root() const noexcept { return nodes_.front(); }
  bool empty() const noexcept { return triangles_.empty(); }

  /// Depth-first, left child first: descends into nodes for which enter(lo, hi) is true and calls
  /// leaf(index) for each triangle of an entered leaf.
  template <class Enter, class Leaf>
  void visit(Enter&& enter, Leaf&& leaf) const {
    if (nodes_.empty()) return;
    std::array<std::uint32_t, 128> stack;  // depth ≤ 100 (bvh.cpp)
    int top = 0;
    stack[static_cast<std::size_t>(top++)] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[static_cast<std::size_t>(--top)]];
      if (!enter(node.lo, node.hi)) continue;
      if (node.count > 0) {
        for (std::uint32_t k = node.first; k < node.first + node.count; ++k) leaf(k);
      } else {
        stack[static_cast<std::size_t>(top++)] = node.first + 1;
        stack[static_cast<std::size_t>(top++)] = node.first;
      }
    }
  }

 private:
  void build_into(std::uint32_t slot, std::uint32_t first, std::uint32_t count, int depth);
  /// build_into without reordering: triangles [first, first + count) of order_ halved by position.
  void build_in_order(std::uint32_t slot, std::uint32_t first, std::uint32_t count);
  void order_into(std::uint32_t first, std::uint32_t count, int depth,
                  const std::vector<char>& kept);
  int split_axis(std::uint32_t first, std::uint32_t count, Node* box = nullptr) const;
  /// Stores `node` (its box set) at `slot`: as the leaf of triangles [first, first + count), or
  /// as the parent of two new slots, the first of which it returns (0 for a leaf).
  std::uint32_t store_node(std::uint32_t slot, Node node, std::uint32_t first, std::uint32_t count,
                           bool leaf);
  void split(std::uint32_t first, std::uint32_t count, int axis);
  void make_boxes(const Mesh<3>& mesh);
  void make_triangles(const Mesh<3>& mesh, Enclosures which);
  std::vector<Triangle> triangles_;
  std::vector<Enclosure> enclosures_;
  std::vector<Node> nodes_;
  // While building: the triangles' boxes in mesh order, and the order being made.
  std::vector<std::array<Vec<3>, 2>> boxes_;
  std::vector<std::uint32_t> order_;
};

/// The bounding box [lo, hi] of the vertices the triangles use (the mesh has ≥ 1 triangle).
inline void triangle_bounds(const Mesh<3>& mesh, Vec<3>& lo, Vec<3>& hi) {
  lo = hi = mesh.vertices[mesh.simplices[0][0]];
  for (const auto& s : mesh.simplices)
    for (const std::uint32_t k : s)
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], mesh.vertices[k][i]);
        hi[i] = std::max(hi[i], mesh.vertices[k][i]);
      }
}

}  // namespace cedar::mesh_import
