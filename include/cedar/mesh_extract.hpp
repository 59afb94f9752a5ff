#pragma once
// SPEC §7 [seed §5, §9]: boundary meshes of images — BIR faces (seed Alg 10), TIR by dilation,
// CDR by marching simplices on the lattice of cell centres.

#include <cstdint>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/mesh.hpp"
#include "cedar/tir.hpp"

namespace cedar {

struct MeshOptions {
  Exec exec;               ///< threads, progress, cancellation
  std::uint64_t seed = 0;  ///< TIR meshes: the seed of the dilation's tie rule (SPEC §6.6)
  /// CDR meshes: accept δ < σ√n (see to_mesh(Cdr)); otherwise such an image is refused.
  bool allow_thin_band = false;
  /// 3-D CDR meshes (issue 14, include/cedar/adaptive_mesh.hpp): simplify and improve the
  /// marching-simplices mesh while every triangle's certified bound stays ≤ max_error.
  bool adaptive = false;
  /// The certified bound E the adaptive mesh keeps (world units); 0 = the default, the larger of
  /// 1.5 × the plain mesh's certified bound and σ/4.
  double max_error = 0.0;
};

/// seed Alg 10 [SPEC §7]: the faces between 1-cells and 0-cells (surround cells included), each
/// split into (n−1)! simplices by the Kuhn decomposition of the face, oriented from the 1-cells
/// out. Where the 1-cells touch only along an edge or at a vertex the shared vertices are
/// duplicated, so the result is a manifold (the rule is documented in bir_to_mesh.cpp).
template <int n>
Mesh<n> to_mesh(const Bir<n>& bir, const MeshOptions& options = {});

/// SPEC §7 [seed §5.2]: to_bir(tir) (dilation, SPEC §6.6), then Alg 10.
template <int n>
Mesh<n> to_mesh(const Tir<n>& tir, const MeshOptions& options = {});

/// SPEC §7 [seed §9]: marching simplices on the lattice of cell centres, surround cells included
/// so that surfaces close at the domain border; each dual cube split by Kuhn; the zero set of the
/// affine interpolant of f = γ·u in each simplex, with a cell of value 0 sampled as +γ/4 (the zero
/// rule); vertices keyed by lattice edge so neighbours share them; no zero-area simplices.
/// Closed, manifold, oriented outward. Identical output for any thread count.
///
/// Saturation (SPEC §7): a lattice edge, of length up to σ√n, that crosses ∂A has both ends
/// unsaturated (|u| < m) when δ ≥ σ√n, so every vertex is placed from two distance claims.
/// With δ < σ√n an end may read ±m and the vertex lands anywhere along the edge; such images
/// are refused (cedar::Error naming δ and σ√n) unless options.allow_thin_band (the CLI warns
/// and allows). thin_band(cdr) tells beforehand.
template <int n>
bool thin_band(const Cdr<n>& cdr) noexcept;
template <int n>
Mesh<n> to_mesh(const Cdr<n>& cdr, const MeshOptions& options = {});

}  // namespace cedar
