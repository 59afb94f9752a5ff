// docs/mesh_import.md "Signs" (see winding_number.hpp).

#include "mesh_import/winding_number.hpp"

#include "core/exact_predicates.hpp"

namespace cedar::mesh_import {
namespace {

// sign det[v − u, q′ − u] in the (y, z) plane for q′ = (y + ε, z + ε²): the exact value when it
// is not 0, else the sign of the perturbation's leading term −(v_z − u_z)·ε, then (v_y − u_y)·ε².
int perturbed_orient(const Vec<3>& u, const Vec<3>& v, double y, double z) {
  const int s = exact::orient2(u[1], u[2], v[1], v[2], y, z);
  if (s != 0) return s;
  if (v[2] != u[2]) return v[2] > u[2] ? -1 : 1;
  if (v[1] != u[1]) return v[1] > u[1] ? 1 : -1;
  return 0;  // the edge projects to a point: the triangle's projection has no area
}

}  // namespace

int crossing_sign(const Triangle& t, double y, double z) {
  if (y < t.lo[1] || y > t.hi[1] || z < t.lo[2] || z > t.hi[2]) return 0;
  const int o = exact::orient2(t.v[0][1], t.v[0][2], t.v[1][1], t.v[1][2], t.v[2][1], t.v[2][2]);
  if (o == 0) return 0;  // the projection has no area: the perturbed line misses it
  for (int k = 0; k < 3; ++k) {
    if (perturbed_orient(t.v[static_cast<std::size_t>(k)],
                         t.v[static_cast<std::size_t>((k + 1) % 3)], y, z) != o)
      return 0;
  }
  return o;
}

// Whether the crossing (of sign o) lies ahead of q along +x: n·(q − a) has the sign opposite to
// n_x, whose sign is o. (orient3 = 0 puts q on the triangle; the callers give such points 0.)
bool crossing_ahead(const Triangle& t, int o, const Vec<3>& q) {
  return exact::orient3(t.v[0], t.v[1], t.v[2], q) == -o;
}

void ray_candidates(const Bvh& bvh, double x0, double ylo, double yhi, double zlo, double zhi,
                    std::vector<std::uint32_t>& out) {
  out.clear();
  const auto meets = [&](const Vec<3>& lo, const Vec<3>& hi) {
    return hi[0] >= x0 && lo[1] <= yhi && hi[1] >= ylo && lo[2] <= zhi && hi[2] >= zlo;
  };
  const auto& tris = bvh.triangles();
  bvh.visit(meets, [&](std::uint32_t k) {
    if (meets(tris[k].lo, tris[k].hi)) out.push_back(k);
  });
}

void winding_numbers(const Bvh& bvh, std::span<const std::uint32_t> candidates, double y, double z,
                     std::span<const double> xs, std::span<std::int32_t> out) {
  const std::size_t count = xs.size();
  // out[k] accumulates the crossings whose first point not behind them is k: w(q_k) is then the
  // sum of out[j] over j > k (a suffix sum).
  std::vector<std::int32_t> diff(count + 1, 0);
  const auto& tris = bvh.triangles();
  for (const std::uint32_t k : candidates) {
    const Triangle& t = tris[k];
    if (t.hi[0] < xs[0]) continue;
    const int o = crossing_sign(t, y, z);
    if (o == 0) continue;
    // The number of points the crossing lies ahead of (a prefix, the points being ordered).
    std::size_t ahead_of = 0;
    while (ahead_of < count && crossing_ahead(t, o, Vec<3>{xs[ahead_of], y, z})) ++ahead_of;
    diff[ahead_of] += o;
  }
  std::int32_t w = 0;
  for (std::size_t k = count; k-- > 0;) {
    w += diff[k + 1];
    out[k] = w;
  }
}

std::int32_t winding_number(const Bvh& bvh, const Vec<3>& q) {
  std::vector<std::uint32_t> candidates;
  ray_candidates(bvh, q[0], q[1], q[1], q[2], q[2], candidates);
  std::int32_t w = 0;
  const double x = q[0];
  winding_numbers(bvh, candidates, q[1], q[2], std::span<const double>(&x, 1),
                  std::span<std::int32_t>(&w, 1));
  return w;
}

}  // namespace cedar::mesh_import
