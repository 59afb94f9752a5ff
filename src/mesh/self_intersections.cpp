// SPEC §7: the self-intersection search of self_intersections.hpp — a uniform grid of cells of
// side h (the median triangle extent, doubled while the triangles would cover too many cells), each
// overlapping pair of boxes tested once, in the cell of the low corner of the boxes' intersection.

#include "self_intersections.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <unordered_map>
#include <utility>

#include "triangle_intersection.hpp"

namespace cedar::mesh_detail {

std::vector<IntersectingPair> self_intersections(const Mesh<3>& mesh,
                                                 const std::vector<char>& usable) {
  // Position ids: the first vertex with the same coordinates (+0 and −0 are the same).
  std::vector<uint32_t> pos_id(mesh.vertices.size());
  {
    struct Hash {
      size_t operator()(const std::array<double, 3>& a) const noexcept {
        size_t h = 0;
        for (const double x : a) {
          const auto bits = std::bit_cast<std::uint64_t>(x == 0 ? 0.0 : x);
          h ^= std::hash<std::uint64_t>{}(bits) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        }
        return h;
      }
    };
    std::unordered_map<std::array<double, 3>, uint32_t, Hash> first;
    first.reserve(mesh.vertices.size());
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      const Vec<3>& x = mesh.vertices[v];
      std::array<double, 3> key{x[0] == 0 ? 0.0 : x[0], x[1] == 0 ? 0.0 : x[1],
                                x[2] == 0 ? 0.0 : x[2]};
      pos_id[v] = first.emplace(key, static_cast<uint32_t>(v)).first->second;
    }
  }

  struct Item {
    std::array<double, 3> lo, hi;
    uint32_t simplex;
  };
  std::vector<IntersectingPair> hits;
  std::vector<Item> items;
  for (size_t s = 0; s < mesh.simplices.size(); ++s) {
    if (!usable[s]) continue;
    Item it{};
    it.simplex = static_cast<uint32_t>(s);
    for (int i = 0; i < 3; ++i) {
      it.lo[static_cast<size_t>(i)] = std::numeric_limits<double>::infinity();
      it.hi[static_cast<size_t>(i)] = -std::numeric_limits<double>::infinity();
    }
    for (const uint32_t v : mesh.simplices[s])
      for (int i = 0; i < 3; ++i) {
        it.lo[static_cast<size_t>(i)] =
            std::min(it.lo[static_cast<size_t>(i)], mesh.vertices[v][i]);
        it.hi[static_cast<size_t>(i)] =
            std::max(it.hi[static_cast<size_t>(i)], mesh.vertices[v][i]);
      }
    items.push_back(it);
  }
  if (items.size() < 2) return hits;

  // The grid: cells of side h, h the median triangle extent (doubled while the triangles would
  // cover too many cells), at most 2^20 cells per axis.
  std::array<double, 3> glo = items[0].lo, ghi = items[0].hi;
  std::vector<double> extent(items.size());
  for (size_t k = 0; k < items.size(); ++k) {
    double e = 0;
    for (size_t i = 0; i < 3; ++i) {
      glo[i] = std::min(glo[i], items[k].lo[i]);
      ghi[i] = std::max(ghi[i], items[k].hi[i]);
      e = std::max(e, items[k].hi[i] - items[k].lo[i]);
    }
    extent[k] = e;
  }
  double span = 0;
  for (size_t i = 0; i < 3; ++i) span = std::max(span, ghi[i] - glo[i]);
  std::nth_element(extent.begin(), extent.begin() + static_cast<std::ptrdiff_t>(extent.size() / 2),
                   extent.end());
  double h = std::max({extent[extent.size() / 2], span / 1048576.0, 1e-300});
  const double limit = std::max(8.0 * static_cast<double>(items.size()), 1048576.0);
  const auto cell = [&](double x, size_t axis) {
    return static_cast<std::uint64_t>(std::floor((x - glo[axis]) / h));
  };
  while (true) {
    double entries = 0;
    for (const Item& it : items) {
      double c = 1;
      for (size_t i = 0; i < 3; ++i)
        c *= static_cast<double>(cell(it.hi[i], i) - cell(it.lo[i], i) + 1);
      entries += c;
    }
    if (entries <= limit) break;
    h *= 2;
  }
  const auto key = [](std::uint64_t x, std::uint64_t y, std::uint64_t z) {
    return x | (y << 21) | (z << 42);
  };
  std::vector<std::pair<std::uint64_t, uint32_t>> entries;
  for (size_t k = 0; k < items.size(); ++k) {
    const Item& it = items[k];
    for (std::uint64_t z = cell(it.lo[2], 2); z <= cell(it.hi[2], 2); ++z)
      for (std::uint64_t y = cell(it.lo[1], 1); y <= cell(it.hi[1], 1); ++y)
        for (std::uint64_t x = cell(it.lo[0], 0); x <= cell(it.hi[0], 0); ++x)
          entries.emplace_back(key(x, y, z), static_cast<uint32_t>(k));
  }
  std::sort(entries.begin(), entries.end());

  const auto triangle = [&](const Item& it) {
    Triangle t;
    const auto& s = mesh.simplices[it.simplex];
    for (size_t j = 0; j < 3; ++j) {
      t.p[j] = mesh.vertices[s[j]];
      t.id[j] = pos_id[s[j]];
    }
    return t;
  };
  for (size_t g = 0; g < entries.size();) {
    size_t end = g;
    while (end < entries.size() && entries[end].first == entries[g].first) ++end;
    const std::uint64_t here = entries[g].first;
    for (size_t i = g; i < end; ++i) {
      const Item& a = items[entries[i].second];
      for (size_t j = i + 1; j < end; ++j) {
        const Item& b = items[entries[j].second];
        bool overlap = true;
        std::array<double, 3> corner;
        for (size_t ax = 0; ax < 3 && overlap; ++ax) {
          overlap = a.lo[ax] <= b.hi[ax] && b.lo[ax] <= a.hi[ax];
          corner[ax] = std::max(a.lo[ax], b.lo[ax]);
        }
        // Each overlapping pair once: in the cell of the low corner of the boxes' intersection.
        if (!overlap || key(cell(corner[0], 0), cell(corner[1], 1), cell(corner[2], 2)) != here)
          continue;
        const Contact c = triangles_intersect(triangle(a), triangle(b));
        if (c.intersect)
          hits.push_back(
              {std::min(a.simplex, b.simplex), std::max(a.simplex, b.simplex), c.shared});
      }
    }
    g = end;
  }
  std::sort(hits.begin(), hits.end());  // a stable order
  return hits;
}

}  // namespace cedar::mesh_detail
