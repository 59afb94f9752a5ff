#pragma once
// docs/mesh_import.md: certified images of triangle meshes. The solid of a closed mesh is the set
// of points of non-zero winding number (the non-zero rule); its boundary lies in the union S of
// the triangles, so a certified lower bound of d(c, S) bounds |d⁺(c)| from below. Signs are exact
// (ray crossings decided by exact orientation predicates, degenerate rays resolved by symbolic
// perturbation); distances are outward-rounded interval lower bounds over a bounding volume
// hierarchy; blocks of cells whose every triangle is farther than the claim they would make are
// filled without visiting their cells (chunk → tile → sub-block → cell). A centre whose sign
// cannot be proven (its enclosure touches a triangle) gets 0.
//
// With thicken T > 0 the solid is instead {x : d(x, S) ≤ T} for any triangle soup S (open or
// not): d(x, S) − T is its exact signed distance outside, and a certified lower bound of the
// depth inside (docs/mesh_import.md).
//
// Results are the same bit for bit for any thread count.

#include <array>
#include <cstdint>
#include <string>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/convert.hpp"
#include "cedar/mesh.hpp"
#include "cedar/properties.hpp"
#include "cedar/tir.hpp"

namespace cedar {

/// How a mesh defines its solid.
struct MeshSolid {
  /// 0: the mesh must be closed and the solid is its non-zero winding region. T > 0: the solid is
  /// {x : d(x, S) ≤ T} around the triangle set S, closed or not.
  double thicken = 0.0;
};

/// The directed edges of a mesh not matched by a reversed edge (with multiplicity), vertices
/// identified by their coordinates (so duplicated vertices do not open a mesh).
struct UnmatchedEdges {
  std::int64_t count = 0;  ///< Σ over vertex pairs of |#(a→b) − #(b→a)|
  Vec<3> first_from{};     ///< the first unmatched edge in mesh order (when count > 0)
  Vec<3> first_to{};
  std::int64_t first_triangle = -1;  ///< the triangle it belongs to
};
UnmatchedEdges unmatched_edges(const Mesh<3>& mesh);

/// Throws cedar::Error naming `source` when the mesh has no triangles, a vertex index out of range
/// or a coordinate that is not finite; and, when `closed` is asked for, when it has unmatched
/// edges ("part.stl: the mesh is not closed: 3 unmatched edges, the first (0, 0, 0) → (1, 0, 0)
/// of triangle 7; use --thicken T for open surfaces").
void check_mesh_input(const Mesh<3>& mesh, const std::string& source, bool closed);

/// The frame `cedar make` rasterises a mesh on: the vertices' bounding box padded by δ + 2σ (and
/// the thickening), the origin snapped to a multiple of sigma — as frame_for does for scenes.
Frame<3> frame_for(const Mesh<3>& mesh, double sigma, double delta, const MeshSolid& solid = {});

/// What a mesh conversion did. For a closed mesh (scan conversion, docs/mesh_import.md) cells
/// are cell–triangle pairs visited, blocks the chunks' BVH queries and rays the rows of a chunk
/// that some triangle crosses.
struct MeshConvertStats {
  std::int64_t triangles = 0;
  std::int64_t block_tests = 0;           ///< blocks of more than one cell tested against the BVH
  std::int64_t cell_evaluations = 0;      ///< cells whose distance was bounded one by one
  std::int64_t distance_evaluations = 0;  ///< point–triangle distance bounds computed
  std::int64_t rays = 0;                  ///< scanlines or single rays cast for signs
  std::int64_t unproven_cells = 0;        ///< cells left at 0 (CDR, TIR) because no sign was proven
  /// The counts of two conversions of one mesh (e.g. of separate windows) added; `triangles`
  /// stays the mesh's.
  MeshConvertStats& operator+=(const MeshConvertStats& o) noexcept {
    triangles = o.triangles;
    block_tests += o.block_tests;
    cell_evaluations += o.cell_evaluations;
    distance_evaluations += o.distance_evaluations;
    rays += o.rays;
    unproven_cells += o.unproven_cells;
    return *this;
  }
};

template <class Image>
struct MeshConverted {
  Image image;
  MeshConvertStats stats;
};

/// SPEC §4 for meshes. CDR: u = ±min(m, ⌊ℓ/γ + ½⌋) with ℓ the certified lower bound of the
/// distance from the centre to the solid's boundary and the sign of the centre's winding number,
/// 0 when ℓ = 0. TIR: ±1 when the closed cell box certainly misses the boundary, by the side it
/// lies on, else 0. BIR: 1 when the centre lies in the solid (its winding number, perturbed
/// symbolically when the centre lies on a triangle: not conservative, as for scenes). The
/// surround is exterior; throws cedar::Error when the frame does not leave the room that needs
/// (the mesh's box grown by the surround's claim must lie inside the domain), when the mesh is
/// invalid (check_mesh_input) or, without thickening, open.
MeshConverted<Cdr<3>> to_cdr_with_stats(const Mesh<3>& mesh, const Frame<3>& frame,
                                        const Quant& quant, const ConvertOptions& options = {},
                                        const MeshSolid& solid = {});
MeshConverted<Tir<3>> to_tir_with_stats(const Mesh<3>& mesh, const Frame<3>& frame,
                                        const ConvertOptions& options = {},
                                        const MeshSolid& solid = {});
MeshConverted<Bir<3>> to_bir_with_stats(const Mesh<3>& mesh, const Frame<3>& frame,
                                        const ConvertOptions& options = {},
                                        const MeshSolid& solid = {});

inline Cdr<3> to_cdr(const Mesh<3>& mesh, const Frame<3>& frame, const Quant& quant,
                     const ConvertOptions& options = {}, const MeshSolid& solid = {}) {
  return to_cdr_with_stats(mesh, frame, quant, options, solid).image;
}
inline Tir<3> to_tir(const Mesh<3>& mesh, const Frame<3>& frame, const ConvertOptions& options = {},
                     const MeshSolid& solid = {}) {
  return to_tir_with_stats(mesh, frame, options, solid).image;
}
inline Bir<3> to_bir(const Mesh<3>& mesh, const Frame<3>& frame, const ConvertOptions& options = {},
                     const MeshSolid& solid = {}) {
  return to_bir_with_stats(mesh, frame, options, solid).image;
}

/// SPEC §5.1 against a mesh (src/verify/check_mesh_correct.cpp): every claim of the CDR checked by
/// an evaluation independent of the builder (buckets instead of a BVH, barycentric distances,
/// tilted rays in interval arithmetic). Violated when the mesh certainly contradicts a claim, else
/// undecided when rounding cannot decide. Throws what check_mesh_input throws.
/// Chunks are checked in parallel (options.exec); the report is the same for any thread count.
PropertyReport check_correct(const Cdr<3>& cdr, const Mesh<3>& mesh, const MeshSolid& solid = {},
                             const CheckOptions& options = {});

/// SPEC §5.2 against a mesh (src/verify/check_mesh_tight.cpp, the same independent evaluation):
/// every cell with |u| < m is tight when the quantity it certifies — d(c, S) for a closed mesh,
/// d(c, S) − T outside and T − d(c, S) inside when thickened — is certainly below γ(|u| + ½),
/// loose (violated, with the steps it could gain in lost_steps) when certainly not, else
/// undecided. Parallel, deterministic. Throws what check_mesh_input throws.
PropertyReport check_tight(const Cdr<3>& cdr, const Mesh<3>& mesh, const MeshSolid& solid = {},
                           const CheckOptions& options = {});

}  // namespace cedar
