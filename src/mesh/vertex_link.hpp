#pragma once
// SPEC §7 (manifold): whether the link of a vertex — a multiset of simplices — is a combinatorial
// sphere, decided recursively (check_mesh.cpp's comment states the rule). Internal to src/mesh.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "cedar/mesh_check.hpp"

namespace cedar::mesh_detail {

using std::size_t;
using std::uint32_t;

/// "(3, 5, 8)", or "3" for a single index.
template <size_t k>
std::string tuple_text(const std::array<uint32_t, k>& a) {
  if constexpr (k == 1) {
    return std::to_string(a[0]);
  } else {
    std::string s = "(";
    for (size_t i = 0; i < k; ++i) s += (i ? ", " : "") + std::to_string(a[i]);
    return s + ")";
  }
}

/// Is the multiset of k-vertex simplices a combinatorial (k−1)-sphere (file comment)? When
/// `why` is given and the answer is no, it says why.
template <size_t k>
bool is_sphere(std::vector<std::array<uint32_t, k>> simplices, std::string* why) {
  if constexpr (k == 1) {
    if (simplices.size() != 2) {
      if (why) *why = std::to_string(simplices.size()) + " points, not 2";
      return false;
    }
    if (simplices[0] == simplices[1]) {
      if (why) *why = "twice the point " + std::to_string(simplices[0][0]);
      return false;
    }
    return true;
  } else {
    const char* noun = k == 2 ? "edge" : "triangle";
    for (auto& s : simplices) std::sort(s.begin(), s.end());
    std::sort(simplices.begin(), simplices.end());
    if (simplices.size() < k + 1) {
      if (why)
        *why = std::to_string(simplices.size()) + " " + noun + (simplices.size() == 1 ? "" : "s");
      return false;
    }
    for (size_t i = 1; i < simplices.size(); ++i) {
      if (simplices[i] == simplices[i - 1]) {
        if (why) *why = std::string("it repeats the ") + noun + " " + tuple_text(simplices[i]);
        return false;
      }
    }
    std::vector<uint32_t> verts;
    for (const auto& s : simplices) verts.insert(verts.end(), s.begin(), s.end());
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    // The link of each vertex within the complex.
    for (const uint32_t w : verts) {
      std::vector<std::array<uint32_t, k - 1>> sub;
      for (const auto& s : simplices) {
        if (std::find(s.begin(), s.end(), w) == s.end()) continue;
        std::array<uint32_t, k - 1> r{};
        size_t m = 0;
        for (const uint32_t x : s)
          if (x != w) r[m++] = x;
        sub.push_back(r);
      }
      std::string inner;
      if (!is_sphere<k - 1>(std::move(sub), why ? &inner : nullptr)) {
        if (why) {
          *why = "around its vertex " + std::to_string(w) + " there " + (k == 2 ? "are " : "is ") +
                 inner + (k == 2 ? " (a circle has 2)" : " (a closed surface has a circle)");
        }
        return false;
      }
    }
    // Connected: union–find over the vertices.
    std::vector<uint32_t> parent(verts.size());
    std::iota(parent.begin(), parent.end(), 0u);
    const auto index = [&](uint32_t v) {
      return static_cast<uint32_t>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
    };
    const auto find = [&](uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    size_t components = verts.size();
    for (const auto& s : simplices) {
      for (size_t i = 1; i < k; ++i) {
        const uint32_t a = find(index(s[0])), b = find(index(s[i]));
        if (a != b) {
          parent[a] = b;
          --components;
        }
      }
    }
    if (components != 1) {
      if (why) *why = std::to_string(components) + (k == 2 ? " circles" : " separate surfaces");
      return false;
    }
    if constexpr (k == 3) {
      std::vector<std::array<uint32_t, 2>> edges;
      for (const auto& s : simplices) {
        edges.push_back({s[0], s[1]});
        edges.push_back({s[0], s[2]});
        edges.push_back({s[1], s[2]});
      }
      std::sort(edges.begin(), edges.end());
      edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
      const auto chi = static_cast<std::int64_t>(verts.size()) -
                       static_cast<std::int64_t>(edges.size()) +
                       static_cast<std::int64_t>(simplices.size());
      if (chi != 2) {
        if (why)
          *why = "a closed surface of Euler characteristic " + std::to_string(chi) +
                 ", not a sphere (2)";
        return false;
      }
    }
    return true;
  }
}

/// is_sphere<2>(edges, nullptr) without allocating, for the links of 3-D meshes (a few edges
/// each; more than kSmall go to is_sphere). The same rule: at least 3 edges, none repeated, each
/// vertex on exactly 2 of them (so the link of each is two distinct points), connected.
inline bool is_circle(const std::vector<std::array<uint32_t, 2>>& edges) {
  constexpr size_t kSmall = 64;
  const size_t count = edges.size();
  if (count > kSmall) return is_sphere<2>(edges, nullptr);
  if (count < 3) return false;
  std::array<std::array<uint32_t, 2>, kSmall> e;
  std::array<uint32_t, 2 * kSmall> ends;
  for (size_t i = 0; i < count; ++i) {
    e[i] = {std::min(edges[i][0], edges[i][1]), std::max(edges[i][0], edges[i][1])};
    ends[2 * i] = e[i][0];
    ends[2 * i + 1] = e[i][1];
  }
  std::sort(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(count));
  for (size_t i = 1; i < count; ++i)
    if (e[i] == e[i - 1]) return false;
  const auto ends_end = ends.begin() + static_cast<std::ptrdiff_t>(2 * count);
  std::sort(ends.begin(), ends_end);
  // Every vertex exactly twice: then there are `count` distinct vertices, ends[2i] the i-th.
  for (size_t i = 0; i < count; ++i)
    if (ends[2 * i] != ends[2 * i + 1] || (i > 0 && ends[2 * i] == ends[2 * i - 1])) return false;
  // Connected: union–find over the vertices (index i for ends[2i]).
  std::array<uint32_t, kSmall> parent;
  for (size_t i = 0; i < count; ++i) parent[i] = static_cast<uint32_t>(i);
  const auto index = [&](uint32_t v) {
    size_t lo = 0, hi = count;
    while (hi - lo > 1) {
      const size_t mid = (lo + hi) / 2;
      if (ends[2 * mid] <= v)
        lo = mid;
      else
        hi = mid;
    }
    return static_cast<uint32_t>(lo);
  };
  const auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  size_t components = count;
  for (size_t i = 0; i < count; ++i) {
    const uint32_t a = find(index(e[i][0])), b = find(index(e[i][1]));
    if (a != b) {
      parent[a] = b;
      --components;
    }
  }
  return components == 1;
}

/// check_mesh (src/mesh/check_mesh.cpp) with the vertices' stars built in batches of at most
/// `star_budget` entries (0: the default, a quarter of the simplices' memory but at least 2²³
/// entries) and filled by tasks owning chunks of `owner_chunk` vertices (0: the default, 2¹⁷),
/// for the tests: the report is the same for any budget and chunk.
template <int n>
MeshReport check_mesh_with_star_budget(const Mesh<n>& mesh, const MeshCheckOptions& options,
                                       size_t star_budget, size_t owner_chunk = 0);

}  // namespace cedar::mesh_detail
