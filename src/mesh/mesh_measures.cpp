// SPEC §7: the measures of a mesh (include/cedar/mesh.hpp) — simplex normals and measures, total
// area, signed enclosed volume.

#include <cstddef>
#include <limits>

#include "cedar/mesh.hpp"
#include "simplex_geometry.hpp"

namespace cedar {

using namespace mesh_detail;

template <int n>
Vec<n> simplex_normal(const Mesh<n>& mesh, std::size_t s) {
  if (s >= mesh.simplices.size() || !in_range<n>(mesh, mesh.simplices[s])) return Vec<n>{};
  return cofactor_normal<n>(points_of<n>(mesh, mesh.simplices[s]));
}

template <int n>
double simplex_area(const Mesh<n>& mesh, std::size_t s) {
  if (s >= mesh.simplices.size() || !in_range<n>(mesh, mesh.simplices[s]))
    return std::numeric_limits<double>::quiet_NaN();
  return norm<n>(simplex_normal<n>(mesh, s)) / factorial(n - 1);
}

template <int n>
double mesh_area(const Mesh<n>& mesh) {
  double a = 0;
  for (size_t s = 0; s < mesh.simplices.size(); ++s)
    if (in_range<n>(mesh, mesh.simplices[s])) a += simplex_area<n>(mesh, s);
  return a;
}

template <int n>
double mesh_volume(const Mesh<n>& mesh) {
  const Vec<n> c = bounding_centre<n>(mesh);
  double v = 0;
  for (const auto& s : mesh.simplices) {
    if (!in_range<n>(mesh, s)) continue;
    const auto p = points_of<n>(mesh, s);
    v += cone_determinant<n>(p, cofactor_normal<n>(p), c);
  }
  return v / factorial(n);
}

#define CEDAR_MESH_MEASURES_INSTANTIATE(n)                        \
  template double simplex_area<n>(const Mesh<n>&, std::size_t);   \
  template Vec<n> simplex_normal<n>(const Mesh<n>&, std::size_t); \
  template double mesh_area<n>(const Mesh<n>&);                   \
  template double mesh_volume<n>(const Mesh<n>&);
CEDAR_MESH_MEASURES_INSTANTIATE(2)
CEDAR_MESH_MEASURES_INSTANTIATE(3)
CEDAR_MESH_MEASURES_INSTANTIATE(4)
#undef CEDAR_MESH_MEASURES_INSTANTIATE

}  // namespace cedar
