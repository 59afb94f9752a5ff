#pragma once
// Issue 14, SPEC §3.2: the certificate of a mesh — how far a mesh's points can be from the
// boundary of any shape a CDR is correct for. docs/mesh_bound.md has the proofs.
//
// A CDR certifies int K ⊆ int A and ext K ⊆ ext A, int K / ext K the unions of its open interior /
// exterior balls B°(ċ(q), γ(|u| − ½)), surround cells included. For any point p,
// ε(p) = max(d(p, int K), d(p, ext K)) ≥ d(p, ∂A) for every such A: the segment from a point of
// int K to a point of ext K crosses ∂A, and the ball of radius ε(p) around p holds the segment
// (up to the limit towards the nearest points). ε is 1-Lipschitz, and each d(·, β) to a single
// ball is convex, so over a triangle T: max_T d(·, int K) ≤ min_β max_{v vertex of T} d(v, β).
//
// Every bound here is rounded outward (distances up, radii down) and is an upper bound of ε for
// any candidate set of balls; the candidate search only decides how tight it is.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/mesh.hpp"
#include "cedar/vec.hpp"

namespace cedar {

/// What a CDR certifies about where the boundary ∂A may lie, for every A it is correct for:
/// int K / ext K = unions of the certified interior / exterior balls (surround included).
/// ε(p) = max(d(p, int K), d(p, ext K)) ≥ d(p, ∂A) (issue 14's lemma).
///
/// Thread-safe (const methods; the only state is a per-thread cache of values read, the same
/// answers with or without it); cheap to construct.
class BoundField {
 public:
  explicit BoundField(const Cdr<3>& cdr);  // keeps a reference; precomputes what it needs

  /// Certified upper bound of ε(p) (outward rounding). Exact up to rounding when the nearest
  /// ball of each side lies within kMaxReachCells cells of p; otherwise the best ball found
  /// there (a valid but looser bound), +∞ when a side has no ball that near.
  double point(const Vec<3>& p) const;

  /// Certified upper bound of max ε over the whole closed triangle abc (not only its vertices):
  /// per side, the best single-ball bound min_β max_v d(v, β), refined by subdividing the
  /// triangle where it is loose (docs/mesh_bound.md "The triangle term").
  double triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const;
  /// The same, but refinement stops as soon as the bound is ≤ `enough` (still certified; use it
  /// when only "≤ enough?" matters, e.g. against a target error or the largest vertex bound).
  double triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, double enough) const;

  /// A decision, for callers that only need "≤ e?" (the adaptive mesher): true only when
  /// ε(p) ≤ e is certified, false when it is not (a false answer may be conservative).
  /// Faster than point(p) <= e: one gather of the balls within e of p, no growing search.
  bool point_within(const Vec<3>& p, double e) const;
  /// The same for every point of the closed triangle abc: true only when max ε over it is
  /// certainly ≤ e (by the single-ball convexity bound or the Lipschitz bound, on subdivided
  /// pieces as in triangle()); it stops at the first piece that cannot be shown (false).
  /// Only the balls that can come within e of the triangle are gathered, once.
  bool triangle_within(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, double e) const;
  /// The same for every triangle of `triangles` (true when all are certainly within e): one
  /// gather of the balls near all of them (they should lie close together, as the triangles of
  /// one change of a mesh do), then each triangle in order, stopping at the first that fails.
  bool triangles_within(const std::vector<std::array<Vec<3>, 3>>& triangles, double e) const;

  /// True when the closed triangle certainly meets no interior and no exterior ball; false when
  /// it meets one or when that cannot be decided (e.g. a degenerate triangle).
  bool triangle_separates(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const;

  const Cdr<3>& cdr() const noexcept { return *cdr_; }

  /// The candidate search never looks farther than this many cells from the query.
  static constexpr int kMaxReachCells = 64;

 private:
  const Cdr<3>* cdr_;
  double reach_ = 0;  // rad(m) rounded up: no ball is larger
  // Names this field's values for a per-thread cache of the cells read last (point_within and
  // triangle_within read a window of cells once for many nearby queries; the cache holds copies
  // of the CDR's values, so the answers are the same with or without it).
  std::uint64_t id_ = 0;
};

struct MeshBound {
  double hausdorff_bound = 0;                     // ε: every point of M within ε of ∂A
  std::optional<double> hausdorff_bound_reverse;  // ε′ where provable (state when), else empty
  bool separates = false;                         // no triangle meets an interior/exterior ball
  double min_angle_p1 = 0;                        // degrees, 1st percentile of smallest angles
  std::int64_t triangles = 0;
};

/// The certificate of `mesh` against `cdr`: ε = max over the triangles of BoundField::triangle
/// (vertices not used by any triangle are not points of M), separates = every triangle
/// separates, and (when `reverse`) ε′ = hausdorff_bound_reverse(cdr, mesh). Parallel over pieces
/// of triangles; the same result for any thread count. Throws cedar::Error naming the triangle
/// when a vertex index is out of range or a coordinate is not finite.
MeshBound mesh_bound(const Cdr<3>& cdr, const Mesh<3>& mesh, const Exec& exec = {},
                     bool reverse = true);

/// ε′: a certified upper bound of d(x, M) for every point x of ∂A, for every shape A the CDR is
/// correct for (docs/mesh_bound.md "The reverse side ε′"). Needs only M closed (every directed
/// edge matched by its reverse); the cell centres are classified by M's exact winding number.
/// Empty (null) when M is empty or not closed, when the CDR has no uncertain cell (one sign
/// only), when the clip distance is too small for a cell's ball to cover its own box
/// (γ(m − ½) ≤ (√3/2)σ: the surround's uncertain region would be unbounded), or when an
/// uncertain cell has no centre of one side within 4 cells. Deterministic for any thread count.
std::optional<double> hausdorff_bound_reverse(const Cdr<3>& cdr, const Mesh<3>& mesh,
                                              const Exec& exec = {});

namespace detail {
/// Throws cedar::Error naming the triangle or vertex when an index is out of range or a used
/// vertex has a coordinate that is not finite (mesh_bound's input check).
void check_mesh_for_bound(const Mesh<3>& mesh);
}  // namespace detail

/// The quality part of MeshBound alone (cheap, no CDR): the smallest interior angle of each
/// triangle in degrees, and its 1st percentile by the nearest-rank rule (the ⌈N/100⌉-th
/// smallest; 0 for an empty mesh; a degenerate triangle counts as 0°).
/// Parallel over triangles (exec.threads; the same result for any count).
double min_angle_percentile(const Mesh<3>& mesh, double percent = 1.0, const Exec& exec = {});

}  // namespace cedar
