// SPEC §5.1 against a mesh (issue 13, docs/mesh_import.md "Checking"): every claim of a CDR checked
// against a triangle mesh by an evaluation that shares no code with the builder
// (src/verify/mesh_distance.hpp: buckets, barycentric distances, tilted interval rays).
//
// A claim is violated when the evaluation certifies that it fails (the wrong side, or a triangle
// certainly closer than rad(u)), else undecided when rounding cannot decide. Uniform tiles are
// checked as a whole: the box of their centres must be farther than rad(u) from every triangle,
// and one point of it on the claimed side. Chunks are checked in parallel and their reports
// merged in chunk order (src/properties/neighbourhood.hpp), so the report does not depend on the
// thread count.

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "../properties/neighbourhood.hpp"
#include "cedar/mesh_import.hpp"
#include "core/parallel.hpp"
#include "mesh_distance.hpp"
#include "tiles.hpp"

namespace cedar {
namespace {

using verify::mesh::Buckets;
using verify::mesh::IP;
using verify::mesh::IV;
using verify::mesh::Side;

PropertyReport check_in_arena(const Cdr<3>& cdr, const Mesh<3>& mesh, const MeshSolid& solid,
                              const CheckOptions& options) {
  const Frame<3>& f = cdr.frame;
  const double T = solid.thicken;
  const Buckets buckets(mesh, std::max({cdr.quant.delta(), f.sigma, T}));
  // The claim of value u over the box p (a cell's centre enclosure, or a tile's hull of them):
  // 1 holds, 0 undecided, −1 violated. Only the triangles that may come within rad(u) + T of p
  // decide it (those farther are skipped), and a closed mesh's triangles touching p (d = 0).
  const auto judge = [&](const IP& p, std::int32_t u, std::vector<std::uint32_t>& near,
                         std::vector<std::uint32_t>& scratch) -> int {
    const IV rad = cdr.quant.rad(u);
    const double need = (IV(T) + rad).hi;
    const IV lower = verify::mesh::distance_within(p, need, buckets, near);
    if (T > 0) {
      if (u > 0) return lower.lo >= (IV(T) + rad).hi ? 1 : lower.hi < (IV(T) + rad).lo ? -1 : 0;
      return lower.hi <= (IV(T) - rad).lo ? 1 : lower.lo > (IV(T) - rad).hi ? -1 : 0;
    }
    if (lower.hi <= 0) return -1;  // on a triangle: no side
    const int dist = lower.lo >= rad.hi ? 1 : lower.hi < rad.lo ? -1 : 0;
    if (dist < 0) return -1;
    if (!(lower.lo > 0)) return 0;
    const Side s = verify::mesh::side_of(p, buckets, scratch);
    if (s == Side::unknown) return 0;
    if ((s == Side::inside) != (u < 0)) return -1;
    return dist;
  };
  PropertyReport r = detail::scan_chunks<3>(
      cdr.grid, options, [&](std::int64_t chunk, detail::ReportBuilder& out) {
        std::vector<std::uint32_t> near, scratch;
        verify::for_tiles_of_chunk<3>(
            cdr.grid, chunk, [&](const Index<3>& t, const auto& values, const auto& mask) {
              Index<3> lo, hi;
              verify::tile_cells<3>(t, f.size, lo, hi);
              if (cdr.grid.tile_uniform(t) && cdr.grid.tile_value(t) != 0) {
                const IBox<3> h = f.centres_hull(lo, hi);
                if (judge({h[0], h[1], h[2]}, cdr.grid.tile_value(t), near, scratch) == 1) {
                  out.report.checked += (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
                  return;
                }  // else: judge its cells one by one
              }
              for (int k = 0; k < Grid<3>::kTileCells; ++k) {
                const std::int32_t u = values[static_cast<std::size_t>(k)];
                if (!mask[static_cast<std::size_t>(k)] || u == 0) continue;
                ++out.report.checked;
                const Index<3> p = detail::tile_cell<3>(t, k);
                const IBox<3> c = f.centre(p);
                const int v = judge({c[0], c[1], c[2]}, u, near, scratch);
                if (v < 0) {
                  ++out.report.violated;
                  out.add_worst(
                      1.0, detail::cell_report<3>(
                               f, p, u, -1.0, "the mesh contradicts the claim (side or distance)"));
                } else if (v == 0) {
                  ++out.report.undecided;
                }
              }
            });
      });
  // The surround: the mesh's box grown by its claim must lie inside the domain.
  const IV claim = cdr.surround == 0 ? IV(0.0) : cdr.quant.rad(cdr.surround) + IV(T);
  bool ok = cdr.surround > 0;
  for (int i = 0; i < 3; ++i)
    ok = ok && (IV(buckets.lo()[i]) - claim).lo >= IV(f.origin[i]).hi &&
         (IV(buckets.hi()[i]) + claim).hi <=
             (IV(f.origin[i]) + IV(f.sigma) * IV(static_cast<double>(f.size[i]))).lo;
  ++r.checked;
  if (!ok) {
    ++r.undecided;
    r.note = "the surround's claim is not certified by the mesh's bounding box";
  }
  return r;
}

}  // namespace

PropertyReport check_correct(const Cdr<3>& cdr, const Mesh<3>& mesh, const MeshSolid& solid,
                             const CheckOptions& options) {
  check_mesh_input(mesh, "mesh", !(solid.thicken > 0));
  return detail::in_arena(options.exec, [&] { return check_in_arena(cdr, mesh, solid, options); });
}

}  // namespace cedar
