#pragma once
// SPEC §8 [seed §10.1]: the accuracy metrics of an extracted boundary mesh of a ball — vertex
// errors (Table 10.1), normal errors (Table 10.2) and the colour rules of the seed's mesh
// pictures (Fig 10.5, 10.6, 10.10–10.13). Independent of how the mesh was made, so BIR, CDR and
// OpenVDB meshes are measured by the same code.

#include <array>
#include <cstdint>
#include <vector>

#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"

namespace cedar::experiments {

struct Sphere {
  Vec<3> centre;
  double radius = 0.0;
};

/// Table 10.1, in the mesh's length unit (mm for the test ball). e(v) = ‖v − c‖ − r.
struct VertexErrors {
  double maxn = 0.0;  ///< max |e| over the vertices with e < 0 (0 when there are none)
  double maxp = 0.0;  ///< max e over the vertices with e > 0 (0 when there are none)
  double avge = 0.0;  ///< area-weighted mean of e (a vertex weighs a third of its triangles' area)
  double rmse = 0.0;  ///< area-weighted root mean square of e
};

/// Table 10.2, in degrees: per triangle, the angle between its normal and the sphere's normal at
/// the projection of its centroid.
struct NormalErrors {
  double mu = 0.0;     ///< µ: the smallest angle
  double alpha = 0.0;  ///< α: the largest angle
  double rmsn = 0.0;   ///< area-weighted root mean square of the angles
};

struct MeshMetrics {
  std::int64_t vertices = 0;   ///< NV (vertices used by a triangle)
  std::int64_t triangles = 0;  ///< NT
  double area = 0.0;
  VertexErrors vertex;
  NormalErrors normal;
};

/// e(v) for every vertex.
std::vector<double> vertex_errors(const Mesh<3>& mesh, const Sphere& sphere);
/// A third of the area of the triangles incident to each vertex (0 for unused vertices).
std::vector<double> vertex_weights(const Mesh<3>& mesh);
/// The normal error of every triangle, in degrees (180 for a degenerate triangle).
std::vector<double> normal_errors(const Mesh<3>& mesh, const Sphere& sphere);

/// Every metric above. Throws cedar::Error for a mesh without triangles or with a vertex index
/// out of range.
MeshMetrics measure(const Mesh<3>& mesh, const Sphere& sphere);

// ---- colour rules (SPEC §8 "Pictures") ---------------------------------------------------------
using Rgb = std::array<std::uint8_t, 3>;

/// Fig 10.5–10.6: gray at e = 0, towards magenta outside (e > 0, saturation e / maxp), towards
/// green inside (e < 0, saturation |e| / maxn).
Rgb vertex_error_colour(double e, const VertexErrors& range);
/// Fig 10.10–10.11: the unit normal n mapped to RGB as (n + 1) / 2.
Rgb normal_colour(const Vec<3>& unit_normal);
/// Fig 10.12–10.13: µ cyan → α red, linearly in the angle.
Rgb normal_error_colour(double degrees, const NormalErrors& range);

/// The mesh with per-vertex colours by `rule` (and, for the normal rules, the per-triangle normal
/// error as the simplex scalar): vertex error, the area-weighted vertex normal, or the
/// area-weighted mean normal error of the incident triangles.
enum class ColourRule { vertex_error, normal, normal_error };
Mesh<3> coloured(const Mesh<3>& mesh, const Sphere& sphere, ColourRule rule);

}  // namespace cedar::experiments
