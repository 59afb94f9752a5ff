#pragma once
// SPEC §7 (no self-intersections): whether two non-degenerate triangles of a mesh intersect other
// than in the vertices or the edge they share, decided with exact orientation predicates
// (src/core/exact_predicates.hpp). Internal to src/mesh; check_mesh.cpp's comment states the rule.

#include <array>
#include <cstdint>

#include "cedar/vec.hpp"

namespace cedar::mesh_detail {

using P3 = Vec<3>;

struct Triangle {
  std::array<P3, 3> p;
  std::array<std::uint32_t, 3> id;  // position ids: equal iff the coordinates are equal
};

/// What two non-degenerate triangles share, for the report.
struct Contact {
  bool intersect = false;
  int shared = 0;
};

/// Sharing no vertex, the triangles intersect when their closed sets meet (touching counts).
/// Sharing a vertex a, iff their cones at a meet other than in a; sharing an edge, iff they are
/// coplanar and on the same side of it; sharing all three, always (coincident triangles).
Contact triangles_intersect(const Triangle& s, const Triangle& t);

}  // namespace cedar::mesh_detail
