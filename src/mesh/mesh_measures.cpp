// SPEC §7: the measures of a mesh (include/cedar/mesh.hpp) — simplex normals and measures, total
// area, signed enclosed volume.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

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

namespace mesh_detail {

template <int n>
MeshSums mesh_sums(const Mesh<n>& mesh, bool area, bool volume) {
  const Vec<n> c = volume ? bounding_centre<n>(mesh) : Vec<n>{};
  const MeshSums sums = sum_in_order<n>(
      mesh.simplices.size(), [&](size_t, size_t first, size_t last, SimplexTerms* terms) {
        std::array<Vec<n>, n> p;
        for (size_t s = first; s < last; ++s) (void)simplex_terms<n>(mesh, s, c, p, terms[s]);
      });
  return {area ? sums.area : 0.0, volume ? sums.volume : 0.0};
}

template MeshSums mesh_sums<2>(const Mesh<2>&, bool, bool);
template MeshSums mesh_sums<3>(const Mesh<3>&, bool, bool);
template MeshSums mesh_sums<4>(const Mesh<4>&, bool, bool);

}  // namespace mesh_detail

template <int n>
double mesh_area(const Mesh<n>& mesh) {
  return mesh_sums<n>(mesh, true, false).area;
}

template <int n>
double mesh_volume(const Mesh<n>& mesh) {
  return mesh_sums<n>(mesh, false, true).volume;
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
