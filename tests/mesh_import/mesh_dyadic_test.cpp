// Issue 18, item 10 for mesh import: meshes whose faces lie on the grid. Boxes (one, two
// overlapping, and one with a cavity) with faces through cell centres, on cell faces and at
// exactly a quantisation threshold γ(j − ½) from centres (σ = ¼, γ = 1/16: every coordinate a
// multiple of γ/2, so the oracle's rationals are small). Every claim of to_cdr and to_tir is
// checked cell by cell against the exact oracle (tests/oracles/mesh_oracle.hpp, GMP rationals):
// a CDR centre on the mesh must claim nothing, a non-zero claim must hold (sign by the exact
// winding number, d ≥ γ(|u| − ½) exactly), a TIR ±1 cell's closed box must miss the mesh. The
// test counts the centres on the mesh, the centres whose distance lies exactly on a threshold
// and the TIR cells whose closed box touches the mesh without its centre being on it, and fails
// if the generator stops producing any of them.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using oracle::Q;

struct Counts {
  std::size_t checked = 0, on_mesh = 0, on_threshold = 0, touching = 0, violated = 0;
  std::string first;
  void fail(const std::string& what) {
    if (violated++ == 0) first = what;
  }
};

void check_cdr(const Cdr<3>& cdr, const oracle::ExactMesh& exact, Counts& n) {
  const Q gamma(cdr.quant.gamma);
  for_each_cell_and_ring(cdr.frame, [&](const Index<3>& p) {
    const std::int32_t u = cdr.value(p);
    const std::int32_t mag = u < 0 ? -u : u;
    const oracle::QPoint c = exact_centre(cdr.frame, p);
    const oracle::DPoint a = approx(c);
    ++n.checked;
    const std::optional<int> w = exact.winding_number(c, a);
    if (!w) {
      ++n.on_mesh;
      if (u != 0) n.fail(where(p, u) + ": the centre lies on the mesh");
      return;
    }
    // Exactly on a threshold: d = γ(j − ½) for j = |u| (the claim touches the mesh) or
    // j = |u| + 1 (a step more would).
    for (const std::int32_t j : {mag, mag + 1}) {
      if (j < 1 || j > cdr.quant.m) continue;
      const Q r = gamma * (Q(j) - Q(1, 2));
      if (exact.distance2_at_least(c, a, r * r, r.get_d()) &&
          exact.distance2_at_most(c, a, r * r, r.get_d())) {
        ++n.on_threshold;
        break;
      }
    }
    if (u == 0) return;
    if ((*w != 0) != (u < 0))
      return n.fail(where(p, u) + ": wrong sign (winding number " + std::to_string(*w) + ")");
    const Q rad = gamma * (Q(mag) - Q(1, 2));
    if (!exact.distance2_at_least(c, a, rad * rad, rad.get_d()))
      n.fail(where(p, u) + ": the mesh is closer than rad(u)");
  });
}

void check_tir(const Tir<3>& tir, const oracle::ExactMesh& exact, Counts& n) {
  const Frame<3>& f = tir.frame;
  const Q h = Q(f.sigma) * Q(1, 2);
  for_each_cell_and_ring(f, [&](const Index<3>& p) {
    const std::int32_t u = tir.value(p);
    const oracle::QPoint c = exact_centre(f, p);
    const oracle::QPoint lo{c.x - h, c.y - h, c.z - h}, hi{c.x + h, c.y + h, c.z + h};
    ++n.checked;
    const bool meets = exact.box_meets(lo, hi, approx(lo), approx(hi));
    // Touching: the closed box meets the mesh, the open box does not (shrunk by 2⁻¹⁰ σ).
    const Q e = Q(f.sigma) * Q(1, 1024);
    const oracle::QPoint ilo{lo.x + e, lo.y + e, lo.z + e}, ihi{hi.x - e, hi.y - e, hi.z - e};
    if (meets && !exact.box_meets(ilo, ihi, approx(ilo), approx(ihi))) ++n.touching;
    if (u == 0) return;
    if (meets) return n.fail(where(p, u) + ": the mesh meets the closed cell");
    const std::optional<int> w = exact.winding_number(c, approx(c));
    if (!w || (*w != 0) != (u < 0)) n.fail(where(p, u) + ": the cell is on the other side");
  });
}

// A box [lo, hi] whose faces lie on the grid: per face, through cell centres (σ(p + ½)), on cell
// faces (σp) or a threshold γ(j − ½) from the centres (σ(p + ½) ± γ(j − ½)).
Vec<3> grid_coordinates(std::mt19937_64& rng, double sigma, double gamma, int lo, int hi) {
  Vec<3> v;
  for (int i = 0; i < 3; ++i) {
    const double base = sigma * static_cast<double>(lo + static_cast<int>(rng() % (hi - lo + 1)));
    switch (rng() % 3) {
      case 0:
        v[i] = base + sigma / 2;
        break;
      case 1:
        v[i] = base;
        break;
      default:
        v[i] = base + sigma / 2 +
               (rng() % 2 ? 1 : -1) * gamma * (static_cast<double>(1 + rng() % 3) - 0.5);
        break;
    }
  }
  return v;
}

TEST(MeshDyadic, BoundariesOnTheGridAreCorrectCellByCell) {
  auto rng = rng_for(1311);
  SCOPED_TRACE(seed_note());
  const double sigma = 0.25, gamma = 1.0 / 16;
  const Quant q = Quant::make(gamma, 6, 5);
  const std::size_t count = cases(6, 40);
  Counts cdr_counts, tir_counts;
  for (std::size_t k = 0; k < count; ++k) {
    const Vec<3> lo = grid_coordinates(rng, sigma, gamma, -5, -2);
    const Vec<3> hi = grid_coordinates(rng, sigma, gamma, 2, 5);
    std::string what = "box";
    Mesh<3> mesh = box_mesh(lo, hi);
    if (k % 3 == 1) {  // a second box overlapping it, moved by whole and half cells
      Vec<3> lo2 = lo, hi2 = hi;
      for (int i = 0; i < 3; ++i) {
        const double by = sigma / 2 * static_cast<double>(1 + rng() % 4);
        lo2[i] += by;
        hi2[i] += by;
      }
      mesh = combine(mesh, box_mesh(lo2, hi2));
      what = "two overlapping boxes";
    } else if (k % 3 == 2) {  // a cavity, its faces on the grid too
      const Vec<3> clo = grid_coordinates(rng, sigma, gamma, -1, -1);
      const Vec<3> chi = grid_coordinates(rng, sigma, gamma, 1, 1);
      mesh = combine(mesh, reversed(box_mesh(clo, chi)));
      what = "box with a cavity";
    }
    Frame<3> frame = Frame<3>::make(sigma, Vec<3>{-2.5, -2.5, -2.5}, Index<3>{{20, 20, 20}});
    const oracle::ExactMesh exact(soup(mesh));
    ConvertOptions options;
    options.exec.threads = 1 + static_cast<int>(k % 2);
    const Cdr<3> cdr = to_cdr(mesh, frame, q, options);
    check_cdr(cdr, exact, cdr_counts);
    ASSERT_EQ(cdr_counts.violated, 0u) << "mesh " << k << " (" << what << "): " << cdr_counts.first;
    check_tir(to_tir(mesh, frame, options), exact, tir_counts);
    ASSERT_EQ(tir_counts.violated, 0u) << "mesh " << k << " (" << what << "): " << tir_counts.first;
  }
  EXPECT_GT(cdr_counts.on_mesh, 0u) << "no centre on the mesh";
  EXPECT_GT(cdr_counts.on_threshold, 0u) << "no distance on a threshold";
  EXPECT_GT(tir_counts.touching, 0u) << "no closed cell touching the mesh";
  std::printf(
      "[ info ] %zu meshes: CDR %zu cells, %zu centres on the mesh, %zu distances on a "
      "threshold; TIR %zu cells, %zu touching the mesh\n",
      count, cdr_counts.checked, cdr_counts.on_mesh, cdr_counts.on_threshold, tir_counts.checked,
      tir_counts.touching);
}

}  // namespace
}  // namespace cedar::test
