// SPEC §7: the checks a boundary mesh (BMR) must pass — closed, consistently oriented, manifold,
// no degenerate simplices, no self-intersections — and its measures (area, signed volume, Euler
// characteristic). The orientation convention is the one of mesh.hpp.
//
// Rules, in the order check_mesh applies them:
// * A simplex with a vertex index out of range or repeated is degenerate and is left out of the
//   topology (faces, links, Euler characteristic) and of the intersection test. One whose
//   (n−1)-volume is not finite or not above kDegenerateRelative·ℓ^(n−1) (ℓ its longest edge) is
//   degenerate too, but keeps its place in the topology (it is a real simplex of the complex).
// * Closed: every (n−2)-face (2-D a vertex, 3-D an edge, 4-D a triangle) lies on exactly two
//   simplices. Oriented: the two induce opposite orientations on it — simplex (v₀ … v_{n−1})
//   induces (−1)^k (v₀ … v̂_k … v_{n−1}) on the face without v_k — and the volume is > 0.
// * Manifold vertex: its link — the (n−2)-simplices τ with τ ∪ {v} a simplex of the mesh, taken
//   with multiplicity — is a combinatorial (n−2)-sphere, decided recursively: a 0-sphere is two
//   distinct points; a k-sphere (k ≥ 1) repeats no simplex, is connected, and the link of each
//   of its vertices within it is a (k−1)-sphere; for k = 2 its Euler characteristic is 2. So in
//   2-D the link is a pair of points, in 3-D a single circle, in 4-D a single closed connected
//   surface (every vertex of it has a circle around it) that is a sphere. The last condition
//   (χ = 2) is what a vertex of a 3-manifold needs: a torus or a projective plane there would be
//   a cone point, not a manifold point.
// * Euler characteristic: V − E (+ F − T), V the vertices some simplex uses, the intermediate
//   faces counted once each, the simplices as listed.
// * Self-intersections (3-D): pairs of non-degenerate triangles whose closed bounding boxes
//   overlap are found with a uniform grid, then tested exactly (see "exact predicates"). Vertices
//   are identified by their coordinates for this test, so that triangles meeting at duplicated
//   vertices (same position, different index — the BIR extraction's rule) share them. Triangles
//   sharing no vertex intersect when their closed sets meet (touching counts). Sharing a vertex
//   a, they intersect iff their cones at a meet other than in a (the intersection of two convex
//   sets through a is more than {a} iff it is so near a); sharing an edge, iff they are coplanar
//   and on the same side of it; sharing all three, always (coincident triangles).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/mesh_check.hpp"
#include "self_intersections.hpp"
#include "simplex_geometry.hpp"
#include "vertex_link.hpp"

namespace cedar {
namespace {

using namespace mesh_detail;
using detail::format_number;

/// Zero up to rounding: |N| / (n−1)! ≤ 64 ε ℓ^(n−1), ε = 2⁻⁵² (the rounding error of the
/// cofactor normal is a few ε ℓ^(n−1)).
constexpr double kDegenerateRelative = 64 * std::numeric_limits<double>::epsilon();
constexpr int kProblemsPerKind = 5;

template <int n>
const char* simplex_noun() {
  return n == 2 ? "segment" : n == 3 ? "triangle" : "tetrahedron";
}
template <int n>
const char* simplices_noun() {
  return n == 2 ? "segments" : n == 3 ? "triangles" : "tetrahedra";
}
template <int n>
const char* face_noun() {
  return n == 2 ? "vertex" : n == 3 ? "edge" : "triangle";
}
template <int n>
const char* measure_noun() {
  return n == 2 ? "length" : n == 3 ? "area" : "volume";
}

class Problems {
 public:
  explicit Problems(std::vector<std::string>& out) : out_(out) {}
  /// Adds the message of the kind's count-th problem (0-based) if it is among the first few.
  template <class F>
  void add(int kind, F&& message) {
    if (count_[static_cast<size_t>(kind)]++ < kProblemsPerKind) out_.push_back(message());
  }
  std::int64_t count(int kind) const { return count_[static_cast<size_t>(kind)]; }
  void more(int kind, const std::string& what) {
    const std::int64_t c = count_[static_cast<size_t>(kind)];
    if (c > kProblemsPerKind)
      out_.push_back("... and " + std::to_string(c - kProblemsPerKind) + " more " + what);
  }

 private:
  std::vector<std::string>& out_;
  std::array<std::int64_t, 8> count_{};
};

enum Kind { kOpen, kMisoriented, kNonmanifold, kDegenerate, kIntersection, kUnused };

template <int n>
std::string simplex_text(const Mesh<n>& mesh, size_t s) {
  std::string t = std::string(simplex_noun<n>()) + " " + std::to_string(s) + " (vertices ";
  for (int j = 0; j < n; ++j)
    t += (j ? ", " : "") + std::to_string(mesh.simplices[s][static_cast<size_t>(j)]);
  return t + ")";
}

/// Which simplices take part in what: `topological` ones (indices in range, no repeated vertex)
/// in faces and links, `usable` ones (also of non-zero finite measure) in the intersection test.
struct SimplexClasses {
  std::vector<char> topological, usable;
};

/// Step 1: degenerate simplices.
template <int n>
SimplexClasses classify_simplices(const Mesh<n>& mesh, Problems& problems) {
  using Simplex = typename Mesh<n>::Simplex;
  const size_t count = mesh.simplices.size();
  SimplexClasses classes{std::vector<char>(count, 0), std::vector<char>(count, 0)};
  std::vector<char>& topological = classes.topological;
  std::vector<char>& usable = classes.usable;
  for (size_t s = 0; s < count; ++s) {
    const Simplex& x = mesh.simplices[s];
    if (!in_range<n>(mesh, x)) {
      uint32_t bad = 0;
      for (const uint32_t v : x)
        if (v >= mesh.vertices.size()) bad = v;
      problems.add(kDegenerate, [&] {
        return simplex_text<n>(mesh, s) + " refers to vertex " + std::to_string(bad) +
               ", but the mesh has " + std::to_string(mesh.vertices.size()) + " vertices";
      });
      continue;
    }
    Simplex sorted = x;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      problems.add(kDegenerate, [&] { return simplex_text<n>(mesh, s) + " repeats a vertex"; });
      continue;
    }
    topological[s] = 1;
    const auto p = points_of<n>(mesh, x);
    bool fin = true;
    for (const auto& q : p) fin = fin && finite<n>(q);
    if (!fin) {
      problems.add(kDegenerate,
                   [&] { return simplex_text<n>(mesh, s) + " has a non-finite coordinate"; });
      continue;
    }
    double longest = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        Vec<n> d;
        for (int a = 0; a < n; ++a)
          d[a] = p[static_cast<size_t>(j)][a] - p[static_cast<size_t>(i)][a];
        longest = std::max(longest, norm<n>(d));
      }
    const double measure = norm<n>(cofactor_normal<n>(p)) / factorial(n - 1);
    if (!std::isfinite(measure) || !(measure > kDegenerateRelative * std::pow(longest, n - 1))) {
      problems.add(kDegenerate, [&] {
        return simplex_text<n>(mesh, s) + " has " +
               (std::isfinite(measure)
                    ? std::string("zero ") + measure_noun<n>() + " (" + format_number(measure) + ")"
                    : std::string("a non-finite ") + measure_noun<n>());
      });
      continue;
    }
    usable[s] = 1;
  }
  return classes;
}

/// Step 3: every (n−2)-face on exactly two simplices (closed), inducing opposite orientations
/// (oriented). Returns the number of distinct faces.
template <int n>
std::int64_t match_faces(const Mesh<n>& mesh, const std::vector<char>& topological,
                         Problems& problems) {
  using Simplex = typename Mesh<n>::Simplex;
  using Face = std::array<uint32_t, n - 1>;
  const size_t count = mesh.simplices.size();
  struct FaceUse {
    Face face;
    uint32_t simplex;
    int sign;
    bool operator<(const FaceUse& o) const {
      return face != o.face ? face < o.face : simplex < o.simplex;
    }
  };
  std::vector<FaceUse> uses;
  uses.reserve(static_cast<size_t>(n) * count);
  for (size_t s = 0; s < count; ++s) {
    if (!topological[s]) continue;
    const Simplex& x = mesh.simplices[s];
    for (int k = 0; k < n; ++k) {
      Face f{};
      size_t m = 0;
      for (int j = 0; j < n; ++j)
        if (j != k) f[m++] = x[static_cast<size_t>(j)];
      // Parity of the sort.
      int parity = 1;
      for (size_t a = 0; a < f.size(); ++a)
        for (size_t b = a + 1; b < f.size(); ++b)
          if (f[a] > f[b]) parity = -parity;
      std::sort(f.begin(), f.end());
      uses.push_back({f, static_cast<uint32_t>(s), (k % 2 ? -1 : 1) * parity});
    }
  }
  std::sort(uses.begin(), uses.end());
  std::int64_t distinct_faces = 0;
  for (size_t g = 0; g < uses.size();) {
    size_t end = g;
    while (end < uses.size() && uses[end].face == uses[g].face) ++end;
    ++distinct_faces;
    const size_t k = end - g;
    if (k != 2) {
      problems.add(kOpen, [&] {
        std::string m = std::string(face_noun<n>()) + " " + tuple_text(uses[g].face) + " is on " +
                        std::to_string(k) + " " +
                        (k == 1 ? simplex_noun<n>() : simplices_noun<n>()) + " (";
        for (size_t i = g; i < end && i < g + 4; ++i)
          m += (i > g ? ", " : "") + std::to_string(uses[i].simplex);
        if (k > 4) m += ", ...";
        return m + "); a closed mesh has exactly 2 on every " + face_noun<n>();
      });
    } else if (uses[g].sign == uses[g + 1].sign) {
      problems.add(kMisoriented, [&] {
        return std::string(simplices_noun<n>()) + " " + std::to_string(uses[g].simplex) + " and " +
               std::to_string(uses[g + 1].simplex) + " induce the same orientation on " +
               face_noun<n>() + " " + tuple_text(uses[g].face) + ": one of them is flipped";
      });
    }
    g = end;
  }
  return distinct_faces;
}

/// Step 4: the link of every vertex is a sphere (manifold). Returns the number of vertices some
/// simplex uses.
template <int n>
std::int64_t check_vertex_links(const Mesh<n>& mesh, const std::vector<char>& topological,
                                Problems& problems, std::vector<std::string>& notes) {
  using Simplex = typename Mesh<n>::Simplex;
  using Face = std::array<uint32_t, n - 1>;
  const size_t count = mesh.simplices.size();
  const size_t nv = mesh.vertices.size();
  std::vector<uint32_t> start(nv + 1, 0);
  for (size_t s = 0; s < count; ++s)
    if (topological[s])
      for (const uint32_t v : mesh.simplices[s]) ++start[v + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> star(start[nv]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t s = 0; s < count; ++s)
      if (topological[s])
        for (const uint32_t v : mesh.simplices[s]) star[fill[v]++] = static_cast<uint32_t>(s);
  }
  std::int64_t used = 0, unused = 0;
  uint32_t first_unused = 0;
  std::vector<Face> link;
  for (size_t v = 0; v < nv; ++v) {
    if (start[v] == start[v + 1]) {
      if (unused++ == 0) first_unused = static_cast<uint32_t>(v);
      continue;
    }
    ++used;
    link.clear();
    for (uint32_t k = start[v]; k < start[v + 1]; ++k) {
      const Simplex& x = mesh.simplices[star[k]];
      Face f{};
      size_t m = 0;
      for (const uint32_t w : x)
        if (w != v) f[m++] = w;
      link.push_back(f);
    }
    if (is_sphere<n - 1>(link, nullptr)) continue;
    problems.add(kNonmanifold, [&] {
      std::string why;
      (void)is_sphere<n - 1>(link, &why);
      const std::string on =
          std::to_string(start[v + 1] - start[v]) + " " +
          (start[v + 1] - start[v] == 1 ? simplex_noun<n>() : simplices_noun<n>());
      if constexpr (n == 2) {
        if (link.size() == 2)
          return "vertex " + std::to_string(v) + " is not a manifold vertex: its 2 segments " +
                 "both lead to vertex " + std::to_string(link[0][0]);
        return "vertex " + std::to_string(v) + " is not a manifold vertex: it is on " + on +
               " (a closed curve has 2 at every vertex)";
      } else {
        return "vertex " + std::to_string(v) + " is not a manifold vertex: its link (from its " +
               on + ") is not a " + (n == 3 ? "single circle" : "2-sphere") + ": " + why;
      }
    });
  }
  if (unused > 0) {
    notes.push_back(std::to_string(unused) + (unused == 1 ? " vertex is" : " vertices are") +
                    " on no simplex (the first: vertex " + std::to_string(first_unused) +
                    "); they are not counted in the Euler characteristic");
  }
  return used;
}

/// Step 5: V − E (+ F − T) of the topological simplices.
template <int n>
std::int64_t euler_characteristic(const Mesh<n>& mesh, const std::vector<char>& topological,
                                  std::int64_t used, std::int64_t distinct_faces) {
  using Simplex = typename Mesh<n>::Simplex;
  const size_t count = mesh.simplices.size();
  std::int64_t top = 0;
  for (size_t s = 0; s < count; ++s) top += topological[s];
  if constexpr (n == 2) {
    return used - top;
  } else if constexpr (n == 3) {
    return used - distinct_faces + top;
  } else {
    std::vector<std::array<uint32_t, 2>> edges;
    for (size_t s = 0; s < count; ++s) {
      if (!topological[s]) continue;
      const Simplex& x = mesh.simplices[s];
      for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b)
          edges.push_back({std::min(x[static_cast<size_t>(a)], x[static_cast<size_t>(b)]),
                           std::max(x[static_cast<size_t>(a)], x[static_cast<size_t>(b)])});
    }
    std::sort(edges.begin(), edges.end());
    const auto distinct_edges =
        static_cast<std::int64_t>(std::unique(edges.begin(), edges.end()) - edges.begin());
    return used - distinct_edges + distinct_faces - top;
  }
}

/// Step 7 (3-D): self-intersections, reported.
std::int64_t report_self_intersections(const Mesh<3>& mesh, const std::vector<char>& usable,
                                       Problems& problems) {
  const std::vector<IntersectingPair> hits = self_intersections(mesh, usable);
  for (const IntersectingPair& hit : hits) {
    problems.add(kIntersection, [&] {
      std::string m = "triangles " + std::to_string(hit.s) + " and " + std::to_string(hit.t) + " ";
      if (hit.shared == 3) return m + "coincide (their vertices are at the same positions)";
      m += "intersect";
      if (hit.shared == 1) m += " beyond their shared vertex";
      if (hit.shared == 2) m += " beyond their shared edge (they fold onto each other)";
      return m;
    });
  }
  const auto found = static_cast<std::int64_t>(hits.size());
  problems.more(kIntersection, "intersecting pairs");
  return found;
}

}  // namespace

template <int n>
MeshReport check_mesh(const Mesh<n>& mesh, const MeshCheckOptions& options) {
  MeshReport r;
  r.vertices = static_cast<std::int64_t>(mesh.vertices.size());
  r.simplices = static_cast<std::int64_t>(mesh.simplices.size());
  Problems problems(r.problems);

  const SimplexClasses classes = classify_simplices<n>(mesh, problems);
  r.degenerate = problems.count(kDegenerate);
  problems.more(kDegenerate, std::string("degenerate ") + simplices_noun<n>());

  r.area = mesh_area<n>(mesh);
  r.volume = mesh_volume<n>(mesh);

  const std::int64_t distinct_faces = match_faces<n>(mesh, classes.topological, problems);
  r.open_faces = problems.count(kOpen);
  r.misoriented_faces = problems.count(kMisoriented);
  problems.more(kOpen, std::string("open ") + (n == 2   ? "vertices"
                                               : n == 3 ? "edges"
                                                        : "triangles"));
  problems.more(kMisoriented, std::string("misoriented ") + face_noun<n>() + "s");

  std::vector<std::string> notes;
  const std::int64_t used = check_vertex_links<n>(mesh, classes.topological, problems, notes);
  r.nonmanifold_vertices = problems.count(kNonmanifold);
  problems.more(kNonmanifold, "non-manifold vertices");
  for (std::string& note : notes) r.problems.push_back(std::move(note));

  r.euler = euler_characteristic<n>(mesh, classes.topological, used, distinct_faces);

  // Step 6: orientation as a whole.
  if (r.open_faces == 0 && r.misoriented_faces == 0 && !mesh.simplices.empty() && !(r.volume > 0)) {
    r.problems.push_back("the enclosed volume is " + format_number(r.volume) +
                         ", not > 0: the mesh is oriented inward (its normals point in)");
  }

  if constexpr (n == 3) {
    if (options.self_intersections)
      r.self_intersections = report_self_intersections(mesh, classes.usable, problems);
  }
  return r;
}

template MeshReport check_mesh<2>(const Mesh<2>&, const MeshCheckOptions&);
template MeshReport check_mesh<3>(const Mesh<3>&, const MeshCheckOptions&);
template MeshReport check_mesh<4>(const Mesh<4>&, const MeshCheckOptions&);

}  // namespace cedar
