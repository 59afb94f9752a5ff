#pragma once
// SPEC §7 (no self-intersections, 3-D): the pairs of triangles of a mesh that intersect other
// than in a shared face. Candidate pairs (closed bounding boxes overlapping) come from a uniform
// grid, each tested exactly (triangle_intersection.hpp). Internal to src/mesh.

#include <cstdint>
#include <vector>

#include "cedar/mesh.hpp"

namespace cedar::mesh_detail {

struct IntersectingPair {
  std::uint32_t s, t;  ///< simplex indices, s < t
  int shared;          ///< positions the two share (0..3)
  bool operator<(const IntersectingPair& o) const { return s != o.s ? s < o.s : t < o.t; }
};

/// Vertices are identified by their coordinates (+0 = −0), so that triangles meeting at
/// duplicated vertices (the BIR extraction's rule) share them. Only triangles with usable[s]
/// (non-degenerate) take part. Sorted by (s, t).
std::vector<IntersectingPair> self_intersections(const Mesh<3>& mesh,
                                                 const std::vector<char>& usable);

}  // namespace cedar::mesh_detail
