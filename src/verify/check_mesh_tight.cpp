// SPEC §5.2 tightness against a mesh (issue 13, docs/mesh_import.md "Checking"): for |u| < m, no
// value could grow by one step and stay correct — the certified quantity is below γ(|u| + ½); for
// u = 0 it is within γ/2 of zero. The quantity is the one the image certifies
// (include/cedar/mesh_import.hpp): d(c, S), the distance from the centre to the triangle set, for
// a closed mesh (equal to the distance to the solid's boundary when every triangle lies on it);
// d(c, S) − T outside and T − d(c, S) inside for a mesh thickened by T. Per cell: certified tight,
// certified loose (counted with the steps it could gain), or undecided. Informational, as for
// scenes: `cedar check` fails on it only with --require-tight.
//
// The evaluation is the mesh check's own (src/verify/mesh_distance.hpp), never the builder's.
// Chunks run in parallel, reports merge in chunk order: the same report for any thread count.

#include <algorithm>
#include <cmath>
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

PropertyReport tight_in_arena(const Cdr<3>& cdr, const Mesh<3>& mesh, const MeshSolid& solid,
                              const CheckOptions& options) {
  const Frame<3>& f = cdr.frame;
  const Quant& q = cdr.quant;
  const double T = solid.thicken;
  const Buckets buckets(mesh, std::max({q.delta(), f.sigma, T}));
  const IV half = IV(q.gamma) * IV(0.5);
  // The certified quantity's bounds on the side u claims (for u = 0: its magnitude, either
  // side), from an enclosure `d` of d(c, S) valid up to `need`.
  struct Bounds {
    double near, far;  // near ≤ quantity ≤ far
  };
  const auto bounds = [&](const IV& d, std::int32_t u) -> Bounds {
    if (!(T > 0)) return {d.lo, d.hi};
    const IV out = d - IV(T), in = IV(T) - d;
    if (u > 0) return {out.lo, out.hi};
    if (u < 0) return {in.lo, in.hi};
    // u = 0: |d − T|.
    const double lo = out.lo > 0 ? out.lo : in.lo > 0 ? in.lo : 0.0;
    return {lo, std::max(out.hi, in.hi)};
  };
  return detail::scan_chunks<3>(
      cdr.grid, options, [&](std::int64_t chunk, detail::ReportBuilder& out) {
        std::vector<std::uint32_t> near;
        verify::for_tiles_of_chunk<3>(
            cdr.grid, chunk, [&](const Index<3>& t, const auto& values, const auto& mask) {
              for (int k = 0; k < Grid<3>::kTileCells; ++k) {
                const std::int32_t u = values[static_cast<std::size_t>(k)];
                if (!mask[static_cast<std::size_t>(k)] || u == q.m || u == -q.m) continue;
                ++out.report.checked;
                const std::int32_t a = u < 0 ? -u : u;
                const IV next = u == 0 ? half : q.rad(a + 1);  // γ(|u| + ½)
                const Index<3> p = detail::tile_cell<3>(t, k);
                const IBox<3> c = f.centre(p);
                const IP box{c[0], c[1], c[2]};
                // Every triangle that can change the verdict lies within T + γ(|u| + ½).
                const Bounds b =
                    bounds(verify::mesh::distance_within(box, (IV(T) + next).hi, buckets, near), u);
                if (b.far < next.lo) {
                  ++out.report.lost_steps[0];
                } else if (b.near >= next.hi) {
                  // Loose: how many steps, from the distance up to the clip (a wider search).
                  const Bounds w = bounds(
                      verify::mesh::distance_within(box, (IV(T) + q.rad(q.m)).hi, buckets, near),
                      u);
                  const auto best = static_cast<std::int64_t>(
                      std::min<double>(q.m, std::floor(w.near / q.gamma + 0.5)));
                  const std::int64_t lost = std::max<std::int64_t>(1, best - a);
                  ++out.report.violated;
                  ++out.report.lost_steps[lost];
                  out.add_worst(static_cast<double>(lost),
                                detail::cell_report<3>(f, p, u, static_cast<double>(lost),
                                                       "could claim " + std::to_string(lost) +
                                                           " more step(s) for this mesh"));
                } else {
                  ++out.report.undecided;
                }
              }
            });
      });
}

}  // namespace

PropertyReport check_tight(const Cdr<3>& cdr, const Mesh<3>& mesh, const MeshSolid& solid,
                           const CheckOptions& options) {
  check_mesh_input(mesh, "mesh", !(solid.thicken > 0));
  return detail::in_arena(options.exec, [&] { return tight_in_arena(cdr, mesh, solid, options); });
}

}  // namespace cedar
