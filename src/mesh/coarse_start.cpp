// Issue 14 (speed): the coarse estimate image of the adaptive mesher's coarse start
// (src/mesh/coarse_start.hpp). Nothing here is certified: the mesh made from the estimate is
// checked (closed, manifold, oriented, no self-intersection, the fine plain mesh's Euler
// characteristic) and every triangle certified within the target by the adaptive mesher
// (src/mesh/adaptive_mesh.cpp) before it is used; a wrong estimate can only make it fall back
// to the fine plain mesh.

#include "mesh/coarse_start.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "cedar/mesh_bound.hpp"
#include "core/parallel.hpp"

namespace cedar::mesh_detail {

namespace {
using std::int32_t;
using std::int64_t;
using std::uint32_t;
}  // namespace

Cdr<3> coarse_estimate(const Cdr<3>& fine, const std::vector<Vec<3>>& surface, int k,
                       const Exec& exec) {
  const double sigma = fine.frame.sigma, gamma = fine.quant.gamma;
  const int32_t m = fine.quant.m;
  Index<3> size;
  for (int i = 0; i < 3; ++i) size[i] = (fine.frame.size[i] + k - 1) / k;
  // Values in units of the fine γ, up to 4kσ (every coarse Kuhn edge, ≤ √3·kσ, unclipped).
  const int64_t mc64 = std::min<int64_t>(
      (int64_t{1} << 30), static_cast<int64_t>(std::ceil(4.0 * k * sigma / gamma)) + 1);
  const int32_t mc = static_cast<int32_t>(std::max<int64_t>(mc64, m));
  Cdr<3> out;
  out.frame = Frame<3>::make(k * sigma, fine.frame.origin, size);
  out.quant = Quant::make(gamma, mc, Quant::bits_for(mc));
  out.surround = fine.surround < 0 ? -mc : mc;
  const int bytes = Grid<3>::width_for(mc);
  out.grid = Grid<3>(size, bytes, out.surround);
  const int64_t nx = size[0], ny = size[1], nz = size[2];
  const auto at = [&](int64_t x, int64_t y, int64_t z) { return (z * ny + y) * nx + x; };
  // Pass 1: the sign and the fine interpolation at every coarse centre (a fine lattice corner:
  // the centre of coarse cell q is the corner kq + k/2 of the fine cells).
  std::vector<int8_t> sign(static_cast<size_t>(nx * ny * nz));
  std::vector<double> interp(sign.size());
  std::vector<char> clipped(sign.size());
  detail::parallel_chunks_in_arena(nz, exec, [&](int64_t z) {
    for (int64_t y = 0; y < ny; ++y)
      for (int64_t x = 0; x < nx; ++x) {
        const Index<3> j{k * x + k / 2, k * y + k / 2, k * z + k / 2};
        double sum = 0;
        bool clip = false;
        for (int d = 0; d < 8; ++d) {
          const Index<3> p{j[0] - 1 + (d & 1), j[1] - 1 + ((d >> 1) & 1), j[2] - 1 + (d >> 2)};
          const int32_t u = fine.value(p);
          sum += u == 0 ? 0.25 : u;  // the plain mesher's zero rule: 0 samples as +γ/4
          clip = clip || std::abs(u) >= m;
        }
        const size_t c = static_cast<size_t>(at(x, y, z));
        sign[c] = sum < 0 ? -1 : 1;
        interp[c] = sum / 8;
        clipped[c] = clip ? 1 : 0;
      }
  });
  const int8_t outside = fine.surround < 0 ? -1 : 1;
  const auto sign_at = [&](int64_t x, int64_t y, int64_t z) -> int8_t {
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) return outside;
    return sign[static_cast<size_t>(at(x, y, z))];
  };
  // The surface points in buckets of the coarse cells (counting sort: deterministic order).
  const auto bucket_of = [&](const Vec<3>& p, Index<3>& b) {
    for (int i = 0; i < 3; ++i)
      b[i] = static_cast<int64_t>(std::floor((p[i] - out.frame.origin[i]) / out.frame.sigma));
    return b[0] >= 0 && b[1] >= 0 && b[2] >= 0 && b[0] < nx && b[1] < ny && b[2] < nz;
  };
  std::vector<int64_t> start(static_cast<size_t>(nx * ny * nz) + 1, 0);
  std::vector<uint32_t> order(surface.size());
  {
    Index<3> b;
    for (const Vec<3>& p : surface)
      if (bucket_of(p, b)) ++start[static_cast<size_t>(at(b[0], b[1], b[2])) + 1];
    for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (uint32_t v = 0; v < surface.size(); ++v)
      if (bucket_of(surface[v], b))
        order[static_cast<size_t>(fill[static_cast<size_t>(at(b[0], b[1], b[2]))]++)] = v;
  }
  // The distance from a centre to the nearest surface point within 2 coarse cells (+∞ if none).
  const auto nearest = [&](int64_t x, int64_t y, int64_t z) {
    const Vec<3> c = out.frame.centre_point(Index<3>{x, y, z});
    double best = std::numeric_limits<double>::infinity();
    for (int64_t bz = std::max<int64_t>(0, z - 2); bz <= std::min(nz - 1, z + 2); ++bz)
      for (int64_t by = std::max<int64_t>(0, y - 2); by <= std::min(ny - 1, y + 2); ++by)
        for (int64_t bx = std::max<int64_t>(0, x - 2); bx <= std::min(nx - 1, x + 2); ++bx) {
          const size_t b = static_cast<size_t>(at(bx, by, bz));
          for (int64_t i = start[b]; i < start[b + 1]; ++i) {
            const Vec<3>& p = surface[order[static_cast<size_t>(i)]];
            const double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
            best = std::min(best, dx * dx + dy * dy + dz * dz);
          }
        }
    return std::sqrt(best);
  };
  // Pass 2: values where a neighbour (the 26 of the Kuhn edges) has the other sign.
  const BoundField field(fine);
  std::vector<int32_t> value(sign.size());
  detail::parallel_chunks_in_arena(nz, exec, [&](int64_t z) {
    for (int64_t y = 0; y < ny; ++y)
      for (int64_t x = 0; x < nx; ++x) {
        const size_t c = static_cast<size_t>(at(x, y, z));
        const int8_t s = sign[c];
        bool near = false;
        for (int64_t dz = -1; dz <= 1 && !near; ++dz)
          for (int64_t dy = -1; dy <= 1 && !near; ++dy)
            for (int64_t dx = -1; dx <= 1 && !near; ++dx)
              near = sign_at(x + dx, y + dy, z + dz) != s;
        if (!near) {
          value[c] = s * mc;
          continue;
        }
        double units;  // |distance| / γ
        if (!clipped[c]) {
          units = std::abs(interp[c]);
        } else {
          // The nearest surface point (the fine plain mesh's vertices: for a centre at distance
          // D from a surface sampled at spacing s that is within s²/(2D) of the distance), else
          // the certificate's upper bound of the distance to ∂A.
          double e = nearest(x, y, z);
          if (!std::isfinite(e)) e = field.point(out.frame.centre_point(Index<3>{x, y, z}));
          units = std::isfinite(e) ? e / gamma : mc;
        }
        const double r = std::clamp(std::round(units), 1.0, static_cast<double>(mc));
        value[c] = s * static_cast<int32_t>(r);
      }
  });
  for (int64_t z = 0; z < nz; ++z)
    for (int64_t y = 0; y < ny; ++y)
      for (int64_t x = 0; x < nx; ++x) {
        const int32_t v = value[static_cast<size_t>(at(x, y, z))];
        if (v != out.surround) out.grid.set(Index<3>{x, y, z}, v);
      }
  return out;
}

std::int64_t split_sagging_edges(Mesh<3>& mesh, const std::vector<std::uint32_t>& bad,
                                 const std::function<Vec<3>(const Vec<3>&)>& place,
                                 std::vector<char>& fresh) {
  using Tri = std::array<uint32_t, 3>;
  const auto key = [](uint32_t a, uint32_t b) { return (std::uint64_t{a} << 32) | b; };
  // Directed edge (a, b) → the triangle holding it in its orientation (one in a closed,
  // oriented manifold). Only untouched triangles are looked up, whose entries stay valid.
  std::unordered_map<std::uint64_t, uint32_t> owner;
  owner.reserve(3 * mesh.simplices.size());
  for (uint32_t t = 0; t < mesh.simplices.size(); ++t) {
    const Tri& tr = mesh.simplices[t];
    for (int i = 0; i < 3; ++i) owner.emplace(key(tr[i], tr[(i + 1) % 3]), t);
  }
  // The vertex positions (bit patterns, +0 = −0): a placed point that is one already is refused.
  const auto bits = [](const Vec<3>& p) {
    std::array<std::uint64_t, 3> out{};
    for (int i = 0; i < 3; ++i) {
      const double x = p[i] == 0 ? 0.0 : p[i];
      std::memcpy(&out[static_cast<size_t>(i)], &x, sizeof x);
    }
    return out;
  };
  const auto hash = [](const std::array<std::uint64_t, 3>& k) {
    return static_cast<size_t>(k[0] * 0x9E3779B97F4A7C15ULL ^ (k[1] + 0x632BE59BD9B4E019ULL) * 31 ^
                               k[2] * 0xC2B2AE3D27D4EB4FULL);
  };
  std::unordered_set<std::array<std::uint64_t, 3>, decltype(hash)> positions(
      2 * mesh.vertices.size(), hash);
  for (const Vec<3>& p : mesh.vertices) positions.insert(bits(p));
  std::vector<char> touched(mesh.simplices.size(), 0);
  fresh.resize(mesh.simplices.size(), 0);
  std::int64_t splits = 0;
  const auto length2 = [&](uint32_t a, uint32_t b) {
    double l = 0;
    for (int i = 0; i < 3; ++i) {
      const double d = mesh.vertices[a][i] - mesh.vertices[b][i];
      l += d * d;
    }
    return l;
  };
  for (const uint32_t t : bad) {
    if (t >= touched.size() || touched[t]) continue;
    const Tri tr = mesh.simplices[t];
    // The edge whose midpoint place() moves farthest (the chord cutting across a crease the
    // most), ties to the longer, then the first. When its placed point is already a vertex
    // (placing onto a crease may land on one) the triangle is left as it is: a split there would
    // only stack triangles.
    int e = 0;
    double most = -1, longest = -1;
    Vec<3> at{};
    for (int i = 0; i < 3; ++i) {
      const uint32_t x = tr[i], y = tr[(i + 1) % 3];
      Vec<3> mid;
      for (int j = 0; j < 3; ++j) mid[j] = 0.5 * (mesh.vertices[x][j] + mesh.vertices[y][j]);
      const Vec<3> q = place(mid);
      double moved = 0;
      for (int j = 0; j < 3; ++j) moved += (q[j] - mid[j]) * (q[j] - mid[j]);
      const double l = length2(x, y);
      if (moved > most || (moved == most && l > longest)) most = moved, longest = l, e = i, at = q;
    }
    if (positions.count(bits(at)) != 0) continue;
    const uint32_t a = tr[e], b = tr[(e + 1) % 3], c = tr[(e + 2) % 3];
    const auto it = owner.find(key(b, a));
    if (it == owner.end() || touched[it->second]) continue;
    const uint32_t u = it->second;
    uint32_t d = 0;
    for (const uint32_t w : mesh.simplices[u])
      if (w != a && w != b) d = w;
    const auto m = static_cast<uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back(at);
    positions.insert(bits(at));
    mesh.simplices[t] = Tri{a, m, c};
    mesh.simplices[u] = Tri{b, m, d};
    mesh.simplices.push_back(Tri{m, b, c});
    mesh.simplices.push_back(Tri{m, a, d});
    touched[t] = touched[u] = 1;
    touched.push_back(1);
    touched.push_back(1);
    fresh[t] = fresh[u] = 1;
    fresh.push_back(1);
    fresh.push_back(1);
    ++splits;
  }
  return splits;
}

}  // namespace cedar::mesh_detail
