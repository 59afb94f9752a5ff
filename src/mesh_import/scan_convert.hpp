#pragma once
// docs/mesh_import.md "Scan conversion": mesh → CDR / TIR / BIR of a closed mesh, triangle
// outward. Each chunk's triangles scatter certified distance lower bounds into the cells within
// reach of them (keeping the minimum per cell); signs come from exact ray crossings found per row
// of centres (along +x) and carried from chunk to chunk along the row, from the domain's +x end
// down. It computes the same values as the hierarchical path of mesh_to_image.cpp (its oracle in
// tests/mesh_import/scan_convert_test.cpp), which it replaces for closed meshes.

#include <cstdint>

#include "cedar/convert.hpp"
#include "cedar/grid.hpp"
#include "cedar/mesh_import.hpp"
#include "mesh_import/bvh.hpp"

namespace cedar::mesh_import {

struct ScanSetup {
  enum class Kind { cdr, tir, bir } kind = Kind::cdr;
  Quant quant;
  /// A triangle whose box lies farther than reach from a cell's box cannot change its value.
  double reach = 0.0;
  /// The distance bound is capped here (CDR: rad(m); TIR: +∞).
  double cap = 0.0;
};

/// The grid of the image (values as mesh_to_image.cpp defines them). Chunks run by columns along
/// axis 0 (one task per column, +x end first); options.chunk_filter selects the chunks computed
/// (the others are left at `fill`). The result does not depend on the number of threads.
/// PRECONDITION: the mesh passed check_mesh_input (closed, finite, indices in range). The
/// triangles are binned by column of chunks and made per column (make_triangle): no BVH.
Grid<3> scan_convert(const Mesh<3>& mesh, const Frame<3>& frame, const ScanSetup& setup,
                     const ConvertOptions& options, int value_bytes, std::int32_t fill,
                     MeshConvertStats& stats);

/// What scan_convert holds besides the grid on one thread (the column lists, the largest
/// column's triangles and lists; a TIR's enclosures): for mesh_to_cdr_bench's memory figure.
std::size_t scan_transient_bytes(const Mesh<3>& mesh, const Frame<3>& frame,
                                 const ScanSetup& setup);

}  // namespace cedar::mesh_import
