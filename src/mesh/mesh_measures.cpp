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
  // Batches of terms: computed in parallel, then added in order (a skipped simplex adds +0,
  // which leaves every partial sum as it was: the sums start at +0 and never become −0).
  constexpr size_t kBatch = size_t{1} << 18, kGrain = size_t{1} << 12;
  const size_t count = mesh.simplices.size();
  const Vec<n> c = volume ? bounding_centre<n>(mesh) : Vec<n>{};
  std::vector<double> area_terms(area ? std::min(kBatch, count) : 0);
  std::vector<double> volume_terms(volume ? std::min(kBatch, count) : 0);
  MeshSums sums;
  for (size_t first = 0; first < count; first += kBatch) {
    const size_t m = std::min(kBatch, count - first);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, m, kGrain),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t i = r.begin(); i != r.end(); ++i) {
                          const auto& s = mesh.simplices[first + i];
                          if (!in_range<n>(mesh, s)) {
                            if (area) area_terms[i] = 0.0;
                            if (volume) volume_terms[i] = 0.0;
                            continue;
                          }
                          const auto p = points_of<n>(mesh, s);
                          const Vec<n> N = cofactor_normal<n>(p);
                          if (area) area_terms[i] = norm<n>(N) / factorial(n - 1);
                          if (volume) volume_terms[i] = cone_determinant<n>(p, N, c);
                        }
                      });
    if (area)
      for (size_t i = 0; i < m; ++i) sums.area += area_terms[i];
    if (volume)
      for (size_t i = 0; i < m; ++i) sums.volume += volume_terms[i];
  }
  sums.volume /= factorial(n);
  return sums;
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
