// docs/mesh_import.md "Input": what a mesh must be before it defines a solid — triangles with
// indices in range and finite coordinates, and (without --thicken) closed: every directed edge
// matched by a reversed one, with multiplicity, vertices identified by their coordinates. And the
// default frame around a mesh (as frame_for for scenes).

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <utility>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/mesh_import.hpp"
#include "mesh_import/bvh.hpp"

namespace cedar {
namespace {

using detail::format_number;

std::string point_text(const Vec<3>& p) {
  return "(" + format_number(p[0]) + ", " + format_number(p[1]) + ", " + format_number(p[2]) + ")";
}

// Canonical vertex numbers: the first index with the same coordinates (−0 = +0). Sorted, not
// hashed: (coordinates, index) in lexicographic order puts each group's first index first.
std::vector<std::uint32_t> weld(const Mesh<3>& mesh) {
  struct Entry {
    std::array<std::uint64_t, 3> key;
    std::uint32_t index;
  };
  std::vector<Entry> order(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (int i = 0; i < 3; ++i)
      order[v].key[static_cast<std::size_t>(i)] =
          std::bit_cast<std::uint64_t>(mesh.vertices[v][i] + 0.0);
    order[v].index = static_cast<std::uint32_t>(v);
  }
  std::sort(order.begin(), order.end(), [](const Entry& a, const Entry& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  });
  std::vector<std::uint32_t> canonical(mesh.vertices.size());
  for (std::size_t j = 0; j < order.size();) {
    std::size_t e = j;
    while (e < order.size() && order[e].key == order[j].key)
      canonical[order[e++].index] = order[j].index;
    j = e;
  }
  return canonical;
}

}  // namespace

UnmatchedEdges unmatched_edges(const Mesh<3>& mesh) {
  const std::vector<std::uint32_t> id = weld(mesh);
  // Net count per unordered pair {a < b}: +1 for a → b, −1 for b → a — by grouping the edges by
  // their pair's key and summing each key's run (a sum: the order within a run does not matter).
  // Grouped by a counting sort on a (canonical numbers are vertex indices), then each a's few
  // edges sorted by b: the pairs in key order, as one sort of all edges would give, in linear
  // time (the sort of 4 M edges was 5 % of to_cdr's time at 1.3 M triangles).
  const auto key = [](std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
  };
  struct Edge {
    std::uint32_t b;  // the larger canonical number
    std::int32_t sign;
  };
  std::vector<std::size_t> start(mesh.vertices.size() + 1, 0);
  const auto each_edge = [&](auto&& f) {
    for (const auto& s : mesh.simplices)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = id[s[static_cast<std::size_t>(k)]];
        const std::uint32_t b = id[s[static_cast<std::size_t>((k + 1) % 3)]];
        if (a != b) f(a, b);  // a collapsed edge matches itself
      }
  };
  each_edge([&](std::uint32_t a, std::uint32_t b) { ++start[std::min(a, b) + 1]; });
  for (std::size_t v = 0; v + 1 < start.size(); ++v) start[v + 1] += start[v];
  std::vector<Edge> edges(start.back());
  {
    std::vector<std::size_t> next(start.begin(), start.end() - 1);
    each_edge([&](std::uint32_t a, std::uint32_t b) {
      edges[next[std::min(a, b)]++] = Edge{std::max(a, b), a < b ? 1 : -1};
    });
  }
  std::vector<std::pair<std::uint64_t, std::int64_t>> net;  // the pairs with a non-zero count
  UnmatchedEdges r;
  for (std::size_t v = 0; v + 1 < start.size(); ++v) {
    const auto first = edges.begin() + start[v], last = edges.begin() + start[v + 1];
    std::sort(first, last, [](const Edge& x, const Edge& y) { return x.b < y.b; });
    for (auto j = first; j != last;) {
      const std::uint32_t b = j->b;
      std::int64_t c = 0;
      for (; j != last && j->b == b; ++j) c += j->sign;
      if (c != 0) net.emplace_back(key(static_cast<std::uint32_t>(v), b), c);
      r.count += c < 0 ? -c : c;
    }
  }
  if (r.count == 0) return r;
  // The first unmatched edge in mesh order, with the direction that is in excess.
  for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
    const auto& s = mesh.simplices[t];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = id[s[static_cast<std::size_t>(k)]];
      const std::uint32_t b = id[s[static_cast<std::size_t>((k + 1) % 3)]];
      if (a == b) continue;
      const auto it = std::lower_bound(net.begin(), net.end(), key(a, b),
                                       [](const std::pair<std::uint64_t, std::int64_t>& e,
                                          std::uint64_t v) { return e.first < v; });
      const std::int64_t c = it != net.end() && it->first == key(a, b) ? it->second : 0;
      if ((a < b && c > 0) || (a > b && c < 0)) {
        r.first_from = mesh.vertices[a];
        r.first_to = mesh.vertices[b];
        r.first_triangle = static_cast<std::int64_t>(t);
        return r;
      }
    }
  }
  return r;
}

void check_mesh_input(const Mesh<3>& mesh, const std::string& source, bool closed) {
  if (mesh.simplices.empty()) throw Error(source + ": the mesh has no triangles");
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(mesh.vertices[v][i]))
        throw Error(source + ": vertex " + std::to_string(v) + ": coordinate " + std::to_string(i) +
                    " is " + format_number(mesh.vertices[v][i]) + ", not a finite number");
  for (std::size_t t = 0; t < mesh.simplices.size(); ++t)
    for (const std::uint32_t k : mesh.simplices[t])
      if (k >= mesh.vertices.size())
        throw Error(source + ": triangle " + std::to_string(t) + ": vertex index " +
                    std::to_string(k) + " out of range (" + std::to_string(mesh.vertices.size()) +
                    " vertices)");
  if (!closed) return;
  const UnmatchedEdges u = unmatched_edges(mesh);
  if (u.count > 0)
    throw Error(
        source + ": the mesh is not closed: " + std::to_string(u.count) + " unmatched edge" +
        (u.count == 1 ? "" : "s") + ", the first " + point_text(u.first_from) + " -> " +
        point_text(u.first_to) + " of triangle " + std::to_string(u.first_triangle) +
        " (its solid is undefined; use --thicken T to make a solid around an open surface)");
}

Frame<3> frame_for(const Mesh<3>& mesh, double sigma, double delta, const MeshSolid& solid) {
  if (mesh.simplices.empty()) throw Error("mesh: no triangles: no domain to rasterise");
  Box<3> domain;
  Vec<3> lo, hi;
  mesh_import::triangle_bounds(mesh, lo, hi);
  const double pad = delta + 2 * sigma + solid.thicken;
  for (int i = 0; i < 3; ++i) {
    const double a = lo[i] - pad;
    double k = std::floor(a / sigma);
    while (k * sigma > a) k -= 1.0;  // snapped to whole cells, never inside the padded box
    domain.lo[i] = k * sigma;
    domain.hi[i] = hi[i] + pad;
  }
  return frame_covering<3>(domain, sigma);
}

}  // namespace cedar
