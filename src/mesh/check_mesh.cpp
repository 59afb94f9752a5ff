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

#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/mesh_check.hpp"
#include "core/huge_pages.hpp"
#include "core/parallel.hpp"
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

enum Kind { kOpen, kMisoriented, kNonmanifold, kDegenerate, kIntersection, kUnused, kKinds = 8 };

/// The problems one block of work found, in the order found: the first few messages of each
/// kind and the count of every kind.
class BlockProblems {
 public:
  /// Adds the message of the kind's count-th problem (0-based) if it is among the first few.
  template <class F>
  void add(int kind, F&& message) {
    if (count_[static_cast<size_t>(kind)]++ < kProblemsPerKind)
      found_.emplace_back(kind, message());
  }
  std::int64_t count(int kind) const { return count_[static_cast<size_t>(kind)]; }

 private:
  friend class Problems;
  std::vector<std::pair<int, std::string>> found_;
  std::array<std::int64_t, kKinds> count_{};
};

/// The report's problem list. Blocks of work run in parallel, each into its own BlockProblems,
/// and are absorbed here in block order: the result is the list one serial pass would give.
class Problems {
 public:
  explicit Problems(std::vector<std::string>& out) : out_(out) {}
  /// Appends `block`'s problems as if they had been found here, after all before.
  void absorb(BlockProblems& block) {
    std::array<std::int64_t, kKinds> seen{};
    for (auto& [kind, message] : block.found_) {
      const auto k = static_cast<size_t>(kind);
      if (count_[k] + seen[k]++ < kProblemsPerKind) out_.push_back(std::move(message));
    }
    for (size_t k = 0; k < count_.size(); ++k) count_[k] += block.count_[k];
    block.found_.clear();
  }
  std::int64_t count(int kind) const { return count_[static_cast<size_t>(kind)]; }
  void more(int kind, const std::string& what) {
    const std::int64_t c = count_[static_cast<size_t>(kind)];
    if (c > kProblemsPerKind)
      out_.push_back("... and " + std::to_string(c - kProblemsPerKind) + " more " + what);
  }

 private:
  std::vector<std::string>& out_;
  std::array<std::int64_t, kKinds> count_{};
};

/// Work is split into blocks of a fixed size (never by thread count), so that every block's
/// findings, absorbed in order, give the same report for any number of threads.
constexpr size_t kSimplexBlock = size_t{1} << 14;
constexpr size_t kVertexBlock = size_t{1} << 12;

size_t block_count(size_t items, size_t block) {
  return (items + block - 1) / block;
}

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
  /// Per block of kSimplexBlock simplices: the smallest and largest vertex of its topological
  /// simplices (lo > hi for a block without any), so that the stars' passes visit only the
  /// blocks that can reach a range of vertices.
  std::vector<std::array<uint32_t, 2>> reach;
  /// How many simplices are topological (counted per block in the parallel pass, then added:
  /// integers, the serial count).
  std::int64_t topological_count = 0;
};

/// Step 1 for one simplex: its problem, if any, and its classes. `t` and `p` are its terms and
/// points (simplex_terms, which returned `in_range`; p is set when in range): its measure is
/// t.area.
template <int n>
void classify_simplex(const Mesh<n>& mesh, size_t s, bool in_range, const SimplexTerms& t,
                      const std::array<Vec<n>, n>& p, SimplexClasses& classes,
                      BlockProblems& problems) {
  using Simplex = typename Mesh<n>::Simplex;
  const Simplex& x = mesh.simplices[s];
  if (!in_range) {
    uint32_t bad = 0;
    for (const uint32_t v : x)
      if (v >= mesh.vertices.size()) bad = v;
    problems.add(kDegenerate, [&] {
      return simplex_text<n>(mesh, s) + " refers to vertex " + std::to_string(bad) +
             ", but the mesh has " + std::to_string(mesh.vertices.size()) + " vertices";
    });
    return;
  }
  bool repeats = false;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      repeats = repeats || x[static_cast<size_t>(i)] == x[static_cast<size_t>(j)];
  if (repeats) {
    problems.add(kDegenerate, [&] { return simplex_text<n>(mesh, s) + " repeats a vertex"; });
    return;
  }
  classes.topological[s] = 1;
  bool fin = true;
  for (const auto& q : p) fin = fin && finite<n>(q);
  if (!fin) {
    problems.add(kDegenerate,
                 [&] { return simplex_text<n>(mesh, s) + " has a non-finite coordinate"; });
    return;
  }
  // The longest edge: √ of the largest squared length (√ is correctly rounded and monotone, so
  // this is the largest of the edges' norms, bit for bit).
  double longest_squared = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double d2 = 0;
      for (int a = 0; a < n; ++a) {
        const double d = p[static_cast<size_t>(j)][a] - p[static_cast<size_t>(i)][a];
        d2 += d * d;
      }
      longest_squared = std::max(longest_squared, d2);
    }
  const double longest = std::sqrt(longest_squared);
  const double measure = t.area;
  if (!std::isfinite(measure) || !(measure > kDegenerateRelative * std::pow(longest, n - 1))) {
    problems.add(kDegenerate, [&] {
      return simplex_text<n>(mesh, s) + " has " +
             (std::isfinite(measure)
                  ? std::string("zero ") + measure_noun<n>() + " (" + format_number(measure) + ")"
                  : std::string("a non-finite ") + measure_noun<n>());
    });
    return;
  }
  if (!classes.usable.empty()) classes.usable[s] = 1;
}

/// Step 1 and the measures (step 2) in one pass (issue 19: one read of each simplex's points and
/// one cofactor normal for both): degenerate simplices, in parallel over blocks of simplices, and
/// the sums of mesh_sums, bit for bit (sum_in_order). `usable` is kept only when asked for (the
/// intersection test), sparing a byte per simplex at the checks' peak.
template <int n>
SimplexClasses classify_simplices(const Mesh<n>& mesh, const Exec& exec, Problems& problems,
                                  bool keep_usable, MeshSums& sums) {
  static_assert(kSimplexBlock == kSumPiece, "a block of problems is one piece of the sums");
  const size_t count = mesh.simplices.size();
  SimplexClasses classes;  // zeros, first touched in parallel (resize_huge)
  detail::resize_huge(classes.topological, count);
  detail::resize_huge(classes.usable, keep_usable ? count : 0);
  std::vector<BlockProblems> found(block_count(count, kSimplexBlock));
  classes.reach.assign(found.size(), {std::numeric_limits<uint32_t>::max(), 0});
  std::vector<std::int64_t> topological(found.size(), 0);  // per block
  const Vec<n> c = bounding_centre<n>(mesh);
  sums = sum_in_order<n>(count, [&](size_t b, size_t first, size_t last, SimplexTerms* terms) {
    detail::throw_if_cancelled(exec);
    std::array<Vec<n>, n> p;
    auto& [lo, hi] = classes.reach[b];
    std::int64_t tops = 0;
    for (size_t s = first; s < last; ++s) {
      const bool in_range = simplex_terms<n>(mesh, s, c, p, terms[s]);
      classify_simplex<n>(mesh, s, in_range, terms[s], p, classes, found[b]);
      if (classes.topological[s]) {
        ++tops;
        for (const uint32_t v : mesh.simplices[s]) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
      }
    }
    topological[b] = tops;
  });
  for (const std::int64_t tops : topological) classes.topological_count += tops;
  for (BlockProblems& block : found) problems.absorb(block);
  return classes;
}

/// The stars of the vertices (the topological simplices on each), built a batch of vertices at a
/// time (issue 19: all stars at once cost n·4 bytes per simplex at the checks' peak, as much as the
/// simplices themselves). `start` holds the prefix sums of the star sizes over all vertices; a
/// batch holds the stars of the vertices [first, last) in `star`, the star of v at star[start[v] −
/// start[first] ..). Within a star the simplices are in no particular order when filled on several
/// threads: what is computed from a star does not depend on it (the general path sorts a copy).
/// Batches are whole blocks of vertices, chosen from the counts alone, so the same for any
/// thread count.
struct StarCounts {
  detail::HugeArray<uint32_t> start;  // nv + 1
};

/// Which simplex blocks can reach each chunk of kOwnerChunk vertices (from the blocks' reach),
/// when that is few: then each chunk's counts and stars are filled by one task scanning only
/// those blocks, without atomic instructions (on two threads the atomic increments cost 3-4
/// times the plain ones at 1/σ = 128). A mesh whose blocks reach most chunks (vertices numbered
/// without locality) is `local` = false: its stars are filled per simplex block with atomics.
struct OwnerPlan {
  static constexpr size_t kOwnerChunk = size_t{1} << 17;  // the default chunk
  size_t chunk = kOwnerChunk;
  bool local = false;
  std::vector<uint32_t> start, blocks;  // chunk k's blocks: blocks[start[k] .. start[k + 1])
  size_t chunks = 0;
};

OwnerPlan owner_plan(const std::vector<std::array<uint32_t, 2>>& reach, size_t nv, size_t chunk) {
  OwnerPlan plan;
  if (chunk > 0) plan.chunk = chunk;
  plan.chunks = block_count(nv, plan.chunk);
  plan.start.assign(plan.chunks + 1, 0);
  size_t visits = 0, used = 0;
  for (const auto& [lo, hi] : reach) {
    if (lo > hi) continue;
    ++used;
    visits += hi / plan.chunk - lo / plan.chunk + 1;
  }
  // Local: each block is visited by at most 4 chunks on average.
  plan.local = visits <= 4 * used + plan.chunks;
  if (!plan.local) return plan;
  for (const auto& [lo, hi] : reach)
    if (lo <= hi)
      for (size_t k = lo / plan.chunk; k <= hi / plan.chunk; ++k) ++plan.start[k + 1];
  for (size_t k = 0; k < plan.chunks; ++k) plan.start[k + 1] += plan.start[k];
  plan.blocks.resize(visits);
  std::vector<uint32_t> at(plan.start.begin(), plan.start.end() - 1);
  for (size_t b = 0; b < reach.size(); ++b) {
    const auto [lo, hi] = reach[b];
    if (lo <= hi)
      for (size_t k = lo / plan.chunk; k <= hi / plan.chunk; ++k)
        plan.blocks[at[k]++] = static_cast<uint32_t>(b);
  }
  return plan;
}

template <int n>
void for_each_corner(const Mesh<n>& mesh, const std::vector<char>& topological, std::int64_t b,
                     auto&& per_corner) {
  const size_t count = mesh.simplices.size();
  const size_t first = static_cast<size_t>(b) * kSimplexBlock;
  const size_t last = std::min(count, first + kSimplexBlock);
  for (size_t s = first; s < last; ++s)
    if (topological[s])
      for (const uint32_t v : mesh.simplices[s]) per_corner(v, static_cast<uint32_t>(s));
}

/// per_corner(v, s) for every corner v in [first, last) of every topological simplex s: by the
/// owner plan (tasks own disjoint vertex ranges, plain writes) when the mesh is local; else over
/// the simplex blocks that reach the range, in parallel, `atomic` telling per_corner to use atomic
/// instructions (several threads may meet the same vertex).
template <int n>
void for_each_corner_in(const Mesh<n>& mesh, const SimplexClasses& classes, const OwnerPlan& plan,
                        size_t first, size_t last, const Exec& exec, auto&& per_corner) {
  if (first >= last) return;
  const bool serial = tbb::this_task_arena::max_concurrency() == 1;
  if (plan.local) {
    const size_t k0 = first / plan.chunk;
    const size_t k1 = (last - 1) / plan.chunk + 1;
    detail::parallel_chunks(static_cast<std::int64_t>(k1 - k0), exec, [&](std::int64_t i) {
      const size_t k = k0 + static_cast<size_t>(i);
      const size_t lo = std::max(first, k * plan.chunk);
      const size_t hi = std::min(last, (k + 1) * plan.chunk);
      for (uint32_t j = plan.start[k]; j < plan.start[k + 1]; ++j)
        for_each_corner<n>(mesh, classes.topological, plan.blocks[j], [&](uint32_t v, uint32_t s) {
          if (v >= lo && v < hi) per_corner(v, s, std::false_type{});
        });
    });
    return;
  }
  detail::parallel_chunks(
      static_cast<std::int64_t>(classes.reach.size()), exec, [&](std::int64_t b) {
        const auto [lo, hi] = classes.reach[static_cast<size_t>(b)];
        if (lo > hi || hi < first || lo >= last) return;
        for_each_corner<n>(mesh, classes.topological, b, [&](uint32_t v, uint32_t s) {
          if (v < first || v >= last) return;
          if (serial)
            per_corner(v, s, std::false_type{});
          else
            per_corner(v, s, std::true_type{});
        });
      });
}

/// Adds one to x, atomically when Atomic is true.
template <class Atomic>
uint32_t post_increment(uint32_t& x, Atomic) {
  if constexpr (Atomic::value)
    return std::atomic_ref<uint32_t>(x).fetch_add(1, std::memory_order_relaxed);
  else
    return x++;
}

template <int n>
StarCounts star_counts(const Mesh<n>& mesh, const SimplexClasses& classes, const OwnerPlan& plan,
                       const Exec& exec) {
  const size_t nv = mesh.vertices.size();
  StarCounts c;
  c.start = detail::HugeArray<uint32_t>::zeros(nv + 1);  // zeroed in parallel
  for_each_corner_in<n>(mesh, classes, plan, 0, nv, exec, [&](uint32_t v, uint32_t, auto atomic) {
    (void)post_increment(c.start[v + 1], atomic);
  });
  // The prefix sums, block by block in parallel: each block's total, their running sums in
  // order, then each block's own sums from its offset (integers: the serial scan's values).
  constexpr size_t kScanBlock = size_t{1} << 16;
  const size_t blocks = block_count(nv + 1, kScanBlock);
  std::vector<uint32_t> offset(blocks + 1, 0);
  detail::parallel_chunks(static_cast<std::int64_t>(blocks), exec, [&](std::int64_t b) {
    const size_t first = static_cast<size_t>(b) * kScanBlock;
    uint32_t total = 0;
    for (size_t v = first, last = std::min(nv + 1, first + kScanBlock); v < last; ++v)
      total += c.start[v];
    offset[static_cast<size_t>(b) + 1] = total;
  });
  for (size_t b = 0; b < blocks; ++b) offset[b + 1] += offset[b];
  detail::parallel_chunks(static_cast<std::int64_t>(blocks), exec, [&](std::int64_t b) {
    const size_t first = static_cast<size_t>(b) * kScanBlock;
    uint32_t sum = offset[static_cast<size_t>(b)];
    for (size_t v = first, last = std::min(nv + 1, first + kScanBlock); v < last; ++v)
      c.start[v] = sum += c.start[v];
  });
  return c;
}

/// The batches: [first, last) vertex ranges of whole vertex blocks, each holding at most
/// `budget` star entries unless one block alone has more.
std::vector<std::array<size_t, 2>> star_batches(const StarCounts& c, size_t budget) {
  const size_t nv = c.start.size() - 1;
  std::vector<std::array<size_t, 2>> batches;
  size_t first = 0;
  while (first < nv) {
    size_t last = std::min(nv, first + kVertexBlock);
    while (last < nv) {
      const size_t next = std::min(nv, last + kVertexBlock);
      if (c.start[next] - c.start[first] > budget) break;
      last = next;
    }
    batches.push_back({first, last});
    first = last;
  }
  return batches;
}

/// Fills `star` with the stars of the vertices [first, last) (star is sized to hold them).
template <int n>
void fill_stars(const Mesh<n>& mesh, const SimplexClasses& classes, const OwnerPlan& plan,
                const StarCounts& c, size_t first, size_t last, detail::HugeArray<uint32_t>& cursor,
                detail::HugeArray<uint32_t>& star, const Exec& exec) {
  const uint32_t base = c.start[first];
  if (cursor.size() < last - first)
    cursor = detail::HugeArray<uint32_t>::uninitialised(last - first);
  tbb::parallel_for(tbb::blocked_range<size_t>(first, last, size_t{1} << 16),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t v = r.begin(); v != r.end(); ++v)
                        cursor[v - first] = c.start[v] - base;
                    });
  for_each_corner_in<n>(mesh, classes, plan, first, last, exec,
                        [&](uint32_t v, uint32_t s, auto atomic) {
                          star[post_increment(cursor[v - first], atomic)] = s;
                        });
}

/// What the pass over the vertices finds in one block of vertices.
template <int n>
struct VertexBlock {
  BlockProblems faces, links;
  std::int64_t distinct_faces = 0, distinct_edges = 0, used = 0, unused = 0;
  uint32_t first_unused = 0;
};

/// One use of an (n−2)-face by a simplex, seen from the face's smallest vertex v: `rest` packs
/// the face's other vertices (ascending) into one integer, so faces compare as integers.
struct FaceUse {
  uint64_t rest;
  uint32_t simplex;
  int sign;
  bool operator<(const FaceUse& o) const {
    return rest != o.rest ? rest < o.rest : simplex < o.simplex;
  }
};

/// Step 3 at vertex v: every (n−2)-face whose smallest vertex is v lies on exactly two simplices
/// (closed), which induce opposite orientations on it (oriented). The faces of the mesh are
/// those of all vertices, and taking v ascending and the faces at v in order gives the faces in
/// lexicographic order: the order of the problems.
template <int n>
void match_faces_at(const Mesh<n>& mesh, uint32_t v, std::span<const uint32_t> star,
                    std::vector<FaceUse>& uses, VertexBlock<n>& out) {
  using Face = std::array<uint32_t, n - 1>;
  uses.clear();
  for (const uint32_t s : star) {
    const auto& x = mesh.simplices[s];
    if constexpr (n == 3) {
      // The edges (v, w), w > v, of triangle x: dropping x[k] induces (−1)^k times the parity
      // of the other two in order, which is +1 exactly when x runs from v to w (next(v) = w).
      const int j = x[0] == v ? 0 : x[1] == v ? 1 : 2;
      const uint32_t next = x[static_cast<size_t>((j + 1) % 3)];
      const uint32_t prev = x[static_cast<size_t>((j + 2) % 3)];
      if (next > v) uses.push_back({next, s, 1});
      if (prev > v) uses.push_back({prev, s, -1});
      continue;
    }
    for (int k = 0; k < n; ++k) {
      if (x[static_cast<size_t>(k)] == v) continue;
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
      if (f[0] != v) continue;  // the face belongs to its smallest vertex
      uint64_t rest = 0;
      for (size_t a = 1; a < f.size(); ++a) rest = (rest << 32) | f[a];
      uses.push_back({rest, s, (k % 2 ? -1 : 1) * parity});
    }
  }
  std::sort(uses.begin(), uses.end());
  const auto face_of = [&](const FaceUse& u) {
    Face f{};
    f[0] = v;
    for (size_t a = f.size(); a-- > 1;) {
      f[a] = static_cast<uint32_t>(u.rest >> (32 * (f.size() - 1 - a)));
    }
    return f;
  };
  for (size_t g = 0; g < uses.size();) {
    size_t end = g;
    while (end < uses.size() && uses[end].rest == uses[g].rest) ++end;
    ++out.distinct_faces;
    const size_t k = end - g;
    if (k != 2) {
      out.faces.add(kOpen, [&] {
        std::string m = std::string(face_noun<n>()) + " " + tuple_text(face_of(uses[g])) +
                        " is on " + std::to_string(k) + " " +
                        (k == 1 ? simplex_noun<n>() : simplices_noun<n>()) + " (";
        for (size_t i = g; i < end && i < g + 4; ++i)
          m += (i > g ? ", " : "") + std::to_string(uses[i].simplex);
        if (k > 4) m += ", ...";
        return m + "); a closed mesh has exactly 2 on every " + face_noun<n>();
      });
    } else if (uses[g].sign == uses[g + 1].sign) {
      out.faces.add(kMisoriented, [&] {
        return std::string(simplices_noun<n>()) + " " + std::to_string(uses[g].simplex) + " and " +
               std::to_string(uses[g + 1].simplex) + " induce the same orientation on " +
               face_noun<n>() + " " + tuple_text(face_of(uses[g])) + ": one of them is flipped";
      });
    }
    g = end;
  }
}

/// Step 4 at vertex v: its link is a sphere (manifold).
template <int n>
void check_link_at(const Mesh<n>& mesh, uint32_t v, std::span<const uint32_t> star,
                   std::vector<std::array<uint32_t, n - 1>>& link, VertexBlock<n>& out) {
  using Face = std::array<uint32_t, n - 1>;
  link.clear();
  for (const uint32_t s : star) {
    Face f{};
    size_t m = 0;
    for (const uint32_t w : mesh.simplices[s])
      if (w != v) f[m++] = w;
    link.push_back(f);
  }
  bool sphere = false;
  if constexpr (n == 3)
    sphere = is_circle(link);
  else
    sphere = is_sphere<n - 1>(link, nullptr);
  if (sphere) return;
  out.links.add(kNonmanifold, [&] {
    std::string why;
    (void)is_sphere<n - 1>(link, &why);
    const std::string on = std::to_string(star.size()) + " " +
                           (star.size() == 1 ? simplex_noun<n>() : simplices_noun<n>());
    if constexpr (n == 2) {
      if (link.size() == 2)
        return "vertex " + std::to_string(v) + " is not a manifold vertex: its 2 segments " +
               "both lead to vertex " + std::to_string(link[0][0]);
      return "vertex " + std::to_string(v) + " is not a manifold vertex: it is on " + on +
             " (a closed curve has 2 at every vertex)";
    } else {
      return "vertex " + std::to_string(v) + " is not a manifold vertex: its link (from its " + on +
             ") is not a " + (n == 3 ? "single circle" : "2-sphere") + ": " + why;
    }
  });
}

/// 4-D, for the Euler characteristic: the edges (v, w) with w > v.
template <int n>
std::int64_t edges_above(const Mesh<n>& mesh, uint32_t v, std::span<const uint32_t> star,
                         std::vector<uint32_t>& ends) {
  ends.clear();
  for (const uint32_t s : star)
    for (const uint32_t w : mesh.simplices[s])
      if (w > v) ends.push_back(w);
  std::sort(ends.begin(), ends.end());
  return static_cast<std::int64_t>(std::unique(ends.begin(), ends.end()) - ends.begin());
}

/// Steps 3 and 4 at a 3-D vertex v in the common case, without sorting or allocating (issue 19):
/// write each triangle of v's star as (v, a, b) in its cyclic order. When the maps a → b form one
/// cycle through k ≥ 3 link vertices, each link vertex w is `a` of exactly one triangle and `b` of
/// exactly one other, so the edge (v, w) is on exactly two triangles that induce opposite
/// orientations on it (closed, oriented), and the link is a single circle (k distinct edges, each
/// vertex on two, connected): v is a manifold vertex and no problem is found at it. Returns the
/// number of edges (v, w) with w > v (the faces match_faces_at counts at v), or −1 when the star is
/// not such a cycle (then the general path decides and words the problems).
std::int64_t regular_vertex_faces(const Mesh<3>& mesh, uint32_t v, std::span<const uint32_t> star) {
  constexpr size_t kMost = 32;
  const size_t k = star.size();
  if (k < 3 || k > kMost) return -1;
  std::array<uint32_t, kMost> from, to;
  std::int64_t above = 0;
  for (size_t i = 0; i < k; ++i) {
    const auto& x = mesh.simplices[star[i]];
    const int j = x[0] == v ? 0 : x[1] == v ? 1 : 2;
    from[i] = x[static_cast<size_t>((j + 1) % 3)];
    to[i] = x[static_cast<size_t>((j + 2) % 3)];
    above += from[i] > v;
  }
  // Walk i → the one i' with from[i'] = to[i], k steps from triangle 0, each to a triangle not
  // yet visited but the last, which must be triangle 0: then i → i' is one cycle through all k.
  // (Every index is reached as some i', so a value repeated in `from` would be met twice.)
  std::uint64_t visited = 1;
  size_t at = 0;
  for (size_t step = 1; step <= k; ++step) {
    size_t next = kMost, found = 0;
    for (size_t i = 0; i < k; ++i)
      if (from[i] == to[at]) {
        next = i;
        ++found;
      }
    if (found != 1) return -1;
    if (step < k ? (visited >> next & 1) != 0 : next != 0) return -1;
    visited |= std::uint64_t{1} << next;
    at = next;
  }
  return above;
}

/// What steps 3 to 5 need from the pass over the vertices.
struct VertexFacts {
  std::int64_t distinct_faces = 0, distinct_edges = 0, used = 0;
};

/// Steps 3 and 4 (and 4-D's edge count), in parallel over blocks of vertices; the problems are
/// absorbed faces first, then links, each in vertex order.
template <int n>
VertexFacts check_vertices(const Mesh<n>& mesh, const SimplexClasses& classes, const Exec& exec,
                           Problems& problems, std::vector<std::string>& notes, size_t star_budget,
                           size_t owner_chunk) {
  const size_t nv = mesh.vertices.size();
  const OwnerPlan plan = owner_plan(classes.reach, nv, owner_chunk);
  const StarCounts counts = star_counts<n>(mesh, classes, plan, exec);
  const size_t entries = counts.start[nv];
  // A batch's stars take at most a quarter of the simplices' memory (n·4 bytes each), and no
  // batching below 2²³ entries (32 MiB).
  const size_t budget =
      star_budget > 0 ? star_budget : std::max(size_t{1} << 23, (entries + 3) / 4);
  std::vector<VertexBlock<n>> blocks(block_count(nv, kVertexBlock));
  detail::HugeArray<uint32_t> cursor;
  const std::vector<std::array<size_t, 2>> batches = star_batches(counts, budget);
  size_t most = 1;  // the largest batch: star is allocated once
  for (const auto& [first, last] : batches)
    most = std::max<size_t>(most, counts.start[last] - counts.start[first]);
  // Every entry a batch reads is written by its fill_stars first (the counts are of the same
  // corners), so the stars need no zeros.
  detail::HugeArray<uint32_t> star = detail::HugeArray<uint32_t>::uninitialised(most);
  for (const auto& [batch_first, batch_last] : batches) {
    fill_stars<n>(mesh, classes, plan, counts, batch_first, batch_last, cursor, star, exec);
    const uint32_t base = counts.start[batch_first];
    const auto first_block = static_cast<std::int64_t>(batch_first / kVertexBlock);
    const auto batch_blocks =
        static_cast<std::int64_t>(block_count(batch_last - batch_first, kVertexBlock));
    detail::parallel_chunks(batch_blocks, exec, [&](std::int64_t k) {
      const std::int64_t b = first_block + k;
      VertexBlock<n>& out = blocks[static_cast<size_t>(b)];
      std::vector<FaceUse> uses;
      std::vector<std::array<uint32_t, n - 1>> link;
      std::vector<uint32_t> ends, sorted;
      const size_t first = static_cast<size_t>(b) * kVertexBlock;
      const size_t last = std::min(nv, first + kVertexBlock);
      for (size_t v = first; v < last; ++v) {
        const std::span<const uint32_t> star_of(star.data() + (counts.start[v] - base),
                                                counts.start[v + 1] - counts.start[v]);
        if (star_of.empty()) {
          if (out.unused++ == 0) out.first_unused = static_cast<uint32_t>(v);
          continue;
        }
        ++out.used;
        const auto u = static_cast<uint32_t>(v);
        if constexpr (n == 3) {
          const std::int64_t faces = regular_vertex_faces(mesh, u, star_of);
          if (faces >= 0) {
            out.distinct_faces += faces;
            continue;
          }
        }
        // The general path, on the star in ascending order (what its messages were worded on).
        sorted.assign(star_of.begin(), star_of.end());
        std::sort(sorted.begin(), sorted.end());
        match_faces_at<n>(mesh, u, sorted, uses, out);
        check_link_at<n>(mesh, u, sorted, link, out);
        if constexpr (n == 4) out.distinct_edges += edges_above<n>(mesh, u, sorted, ends);
      }
    });
  }
  VertexFacts facts;
  std::int64_t unused = 0;
  uint32_t first_unused = 0;
  for (VertexBlock<n>& block : blocks) {
    problems.absorb(block.faces);
    facts.distinct_faces += block.distinct_faces;
    facts.distinct_edges += block.distinct_edges;
    facts.used += block.used;
    if (block.unused > 0 && unused == 0) first_unused = block.first_unused;
    unused += block.unused;
  }
  problems.more(kOpen, std::string("open ") + (n == 2   ? "vertices"
                                               : n == 3 ? "edges"
                                                        : "triangles"));
  problems.more(kMisoriented, std::string("misoriented ") + face_noun<n>() + "s");
  for (VertexBlock<n>& block : blocks) problems.absorb(block.links);
  problems.more(kNonmanifold, "non-manifold vertices");
  if (unused > 0) {
    notes.push_back(std::to_string(unused) + (unused == 1 ? " vertex is" : " vertices are") +
                    " on no simplex (the first: vertex " + std::to_string(first_unused) +
                    "); they are not counted in the Euler characteristic");
  }
  return facts;
}

/// Step 5: V − E (+ F − T) of the topological simplices.
template <int n>
std::int64_t euler_characteristic(std::int64_t top, const VertexFacts& f) {
  if constexpr (n == 2) {
    return f.used - top;
  } else if constexpr (n == 3) {
    return f.used - f.distinct_faces + top;
  } else {
    return f.used - f.distinct_edges + f.distinct_faces - top;
  }
}

/// Step 7 (3-D): self-intersections, reported.
std::int64_t report_self_intersections(const Mesh<3>& mesh, const std::vector<char>& usable,
                                       Problems& problems) {
  const std::vector<IntersectingPair> hits = self_intersections(mesh, usable);
  BlockProblems found;
  for (const IntersectingPair& hit : hits) {
    found.add(kIntersection, [&] {
      std::string m = "triangles " + std::to_string(hit.s) + " and " + std::to_string(hit.t) + " ";
      if (hit.shared == 3) return m + "coincide (their vertices are at the same positions)";
      m += "intersect";
      if (hit.shared == 1) m += " beyond their shared vertex";
      if (hit.shared == 2) m += " beyond their shared edge (they fold onto each other)";
      return m;
    });
  }
  problems.absorb(found);
  problems.more(kIntersection, "intersecting pairs");
  return static_cast<std::int64_t>(hits.size());
}

template <int n>
MeshReport check_mesh_in_arena(const Mesh<n>& mesh, const MeshCheckOptions& options,
                               size_t star_budget, size_t owner_chunk) {
  MeshReport r;
  r.vertices = static_cast<std::int64_t>(mesh.vertices.size());
  r.simplices = static_cast<std::int64_t>(mesh.simplices.size());
  Problems problems(r.problems);

  MeshSums sums;
  const SimplexClasses classes = classify_simplices<n>(mesh, options.exec, problems,
                                                       n == 3 && options.self_intersections, sums);
  r.degenerate = problems.count(kDegenerate);
  problems.more(kDegenerate, std::string("degenerate ") + simplices_noun<n>());

  r.area = sums.area;
  r.volume = sums.volume;

  // Steps 3 and 4 with their problems in that order, then the notes.
  std::vector<std::string> notes;
  const VertexFacts facts =
      check_vertices<n>(mesh, classes, options.exec, problems, notes, star_budget, owner_chunk);
  r.open_faces = problems.count(kOpen);
  r.misoriented_faces = problems.count(kMisoriented);
  r.nonmanifold_vertices = problems.count(kNonmanifold);
  for (std::string& note : notes) r.problems.push_back(std::move(note));

  r.euler = euler_characteristic<n>(classes.topological_count, facts);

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

}  // namespace

namespace mesh_detail {

template <int n>
MeshReport check_mesh_with_star_budget(const Mesh<n>& mesh, const MeshCheckOptions& options,
                                       size_t star_budget, size_t owner_chunk) {
  // The steps honour cancellation; progress is not reported (each step would restart it).
  MeshCheckOptions quiet = options;
  quiet.exec.progress = nullptr;
  return detail::in_arena(
      options.exec, [&] { return check_mesh_in_arena<n>(mesh, quiet, star_budget, owner_chunk); });
}

}  // namespace mesh_detail

template <int n>
MeshReport check_mesh(const Mesh<n>& mesh, const MeshCheckOptions& options) {
  return check_mesh_with_star_budget<n>(mesh, options, 0, 0);
}

#define CEDAR_CHECK_MESH_INSTANTIATE(n)                                       \
  template MeshReport check_mesh<n>(const Mesh<n>&, const MeshCheckOptions&); \
  template MeshReport mesh_detail::check_mesh_with_star_budget<n>(            \
      const Mesh<n>&, const MeshCheckOptions&, size_t, size_t);
CEDAR_CHECK_MESH_INSTANTIATE(2)
CEDAR_CHECK_MESH_INSTANTIATE(3)
CEDAR_CHECK_MESH_INSTANTIATE(4)
#undef CEDAR_CHECK_MESH_INSTANTIATE

}  // namespace cedar
