#pragma once
// What the mesh reader fuzz targets (stl_fuzz.cpp, ply_fuzz.cpp, obj_fuzz.cpp) check of a mesh a
// reader returned: that it is valid, and whether two meshes are bit for bit the same.

#include <bit>
#include <cmath>
#include <cstdint>

#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"

namespace cedar::fuzz {

template <int n>
void check_valid(const Mesh<n>& mesh) {
  for (const auto& v : mesh.vertices)
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(v[i])) __builtin_trap();
  for (const auto& s : mesh.simplices)
    for (const std::uint32_t k : s)
      if (k >= mesh.vertices.size()) __builtin_trap();
  if (!mesh.vertex_colours.empty() && mesh.vertex_colours.size() != mesh.vertices.size())
    __builtin_trap();
  if (!mesh.simplex_scalars.empty() && mesh.simplex_scalars.size() != mesh.simplices.size())
    __builtin_trap();
}

template <int n>
bool same(const Mesh<n>& a, const Mesh<n>& b) {
  if (a.vertices.size() != b.vertices.size() || a.simplices != b.simplices ||
      a.vertex_colours != b.vertex_colours || a.simplex_scalars.size() != b.simplex_scalars.size())
    return false;
  for (std::size_t v = 0; v < a.vertices.size(); ++v)
    for (int i = 0; i < n; ++i)
      if (std::bit_cast<std::uint64_t>(a.vertices[v][i]) !=
          std::bit_cast<std::uint64_t>(b.vertices[v][i]))
        return false;
  for (std::size_t s = 0; s < a.simplex_scalars.size(); ++s)
    if (std::bit_cast<std::uint32_t>(a.simplex_scalars[s]) !=
        std::bit_cast<std::uint32_t>(b.simplex_scalars[s]))
      return false;
  return true;
}

}  // namespace cedar::fuzz
