#pragma once
// Issue 14: certified adaptive meshes of a 3-D CDR. The plain marching-simplices mesh (to_mesh)
// is simplified by edge collapses in the order of a quadric error (Garland–Heckbert 1997) and its
// shape improved (tangential vertex relocation, edge flips raising the smallest angle); a change
// is kept only if the mesh stays closed, manifold, oriented and free of self-intersections and
// every triangle it touches is certified within E (BoundField::triangles_within)
// (include/cedar/mesh_bound.hpp): every point of such a triangle is within E of ∂A for every
// shape A the CDR is correct for. docs/adaptive_mesh.md states the rules.

#include <cstdint>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_extract.hpp"

namespace cedar {

/// What the adaptive meshing did (for reports and benchmarks).
struct AdaptiveStats {
  double max_error = 0.0;    ///< the E used
  double plain_bound = 0.0;  ///< the certified bound of the plain mesh
  std::int64_t plain_triangles = 0;
  std::int64_t collapses = 0, flips = 0, relocations = 0;
  /// Where the proposed changes went (for profiles): every proposal, those that reached the
  /// certificate (passed topology, shape and self-intersection tests), and those it certified.
  std::int64_t proposals = 0, certificate_asked = 0, certified = 0;
  /// The coarse start (docs/adaptive_mesh.md): the factor k of the coarse lattice whose checked
  /// and certified mesh the collapses began from (1: the plain mesh), and its triangle count.
  int coarse_factor = 1;
  std::int64_t coarse_triangles = 0;
  /// The edges the coarse start's repair split (where its lattice cut across sharp features)
  /// before it was accepted; 0 when it needed none or the plain mesh is the start.
  std::int64_t coarse_splits = 0;
};

/// The default E for a plain mesh of certified bound `plain_bound`: max(1.5 · plain_bound, σ/4).
double default_max_error(const Cdr<3>& cdr, double plain_bound) noexcept;

/// to_mesh(cdr, {.adaptive = true, .max_error = E}): the plain mesh, then adapt_mesh. Throws
/// cedar::Error for a negative or non-finite max_error; Cancelled when options.exec says so.
Mesh<3> adaptive_mesh(const Cdr<3>& cdr, const MeshOptions& options = {},
                      AdaptiveStats* stats = nullptr);

/// Simplifies and improves `mesh` (closed, manifold, oriented, without self-intersections — a
/// plain mesh of `cdr`) within the certified bound `max_error`: every triangle created or moved
/// is certified within max_error (BoundField::triangles_within, with a small margin below it so
/// that mesh_bound's value stays ≤ max_error); triangles never touched keep their own bound.
/// The collapses begin from a checked, certified mesh of a coarser lattice when one passes (the
/// coarse start, docs/adaptive_mesh.md); `mesh` then serves as the surface estimate only.
/// Serial, in a fixed order: the same bytes for any thread count. A max_error above
/// min(4δ, the diagonal of the image's box) is taken as that (stats->max_error is the E used).
Mesh<3> adapt_mesh(const Cdr<3>& cdr, Mesh<3> mesh, double max_error, const Exec& exec = {},
                   AdaptiveStats* stats = nullptr);

}  // namespace cedar
