// docs/mesh_import.md "Bounding volume hierarchy": the restricted BVH of a window of chunks
// (src/mesh_import/bvh.hpp Bvh(mesh, which, keep); mesh_to_image.cpp window_bvh, used by
// cedar make --stream and cedar-mpi for thickened meshes). Checked against the BVH of the whole
// mesh: it holds exactly the kept triangles in the whole BVH's leaf order, and a box query
// lists the same triangles in the same order — and, end to end, a thickened mesh converted a
// window of chunks at a time gives each window's chunks exactly as the whole conversion does
// (same cells, same chunks stored as one value), the others left at the surround.

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

#include "cedar/interval.hpp"
#include "cedar/mesh_import.hpp"
#include "mesh_import/bvh.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "mesh_import/point_triangle_distance.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using mesh_import::Bvh;
using mesh_import::Triangle;

double plain_gap(const Vec<3>& lo, const Vec<3>& hi, const Vec<3>& tlo, const Vec<3>& thi) {
  double g2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double g = std::max({0.0, tlo[i] - hi[i], lo[i] - thi[i]});
    g2 += g * g;
  }
  return std::sqrt(g2);
}

// The triangles (by their vertices) a query of box [lo, hi] and reach r lists, as
// mesh_to_image.cpp's filter_upward lists them.
std::vector<std::array<Vec<3>, 3>> query(const Bvh& bvh, const Vec<3>& lo, const Vec<3>& hi,
                                         double r) {
  std::vector<std::array<Vec<3>, 3>> out;
  const RoundingScope scope(RoundingScope::Mode::upward);
  const double r2 = upward::mul_up(r, r);
  const auto near = [&](const Vec<3>& tlo, const Vec<3>& thi) {
    return mesh_import::box_gap_squared(lo, hi, tlo, thi) <= r2;
  };
  bvh.visit(near, [&](std::uint32_t k) {
    const Triangle& t = bvh.triangles()[k];
    if (near(t.lo, t.hi)) out.push_back(t.v);
  });
  return out;
}

TEST(Bvh, RestrictedBvhKeepsTheWholeOrderAndAnswersQueriesAlike) {
  auto rng = rng_for(2401);
  SCOPED_TRACE(seed_note());
  std::uniform_real_distribution<double> u(-1.2, 1.2), w(0.05, 0.6), reach(0.0, 0.3);
  for (int trial = 0; trial < 6; ++trial) {
    const Mesh<3> mesh = icosphere(3, 1.0, {0.1, -0.05, 0.02}, 0.1, &rng);
    const Bvh whole(mesh, Bvh::Enclosures::all);
    // A window W and a reach R; the kept triangles lie within R (+ a margin for the query's
    // rounding) of W.
    Vec<3> wlo, whi;
    for (int i = 0; i < 3; ++i) {
      wlo[i] = u(rng);
      whi[i] = wlo[i] + w(rng);
    }
    const double R = reach(rng);
    const auto keep = [&](const Vec<3>& tlo, const Vec<3>& thi) {
      return plain_gap(wlo, whi, tlo, thi) <= R + 1e-9;
    };
    const Bvh part(mesh, Bvh::Enclosures::all, keep);
    // Exactly the kept triangles, in the whole BVH's order.
    std::vector<std::array<Vec<3>, 3>> expect;
    for (const Triangle& t : whole.triangles())
      if (keep(t.lo, t.hi)) expect.push_back(t.v);
    std::vector<std::array<Vec<3>, 3>> got;
    for (const Triangle& t : part.triangles()) got.push_back(t.v);
    ASSERT_TRUE(got == expect) << "trial " << trial << ": " << got.size() << " vs " << expect.size()
                               << " triangles";
    EXPECT_LT(part.triangles().size(), whole.triangles().size()) << "trial " << trial;
    // Queries inside W with a reach up to R list the same triangles in the same order.
    for (int q = 0; q < 40; ++q) {
      Vec<3> lo, hi;
      for (int i = 0; i < 3; ++i) {
        std::uniform_real_distribution<double> in(wlo[i], whi[i]);
        const double a = in(rng), b = in(rng);
        lo[i] = std::min(a, b);
        hi[i] = std::max(a, b);
      }
      const double r = R * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
      EXPECT_TRUE(query(part, lo, hi, r) == query(whole, lo, hi, r))
          << "trial " << trial << ", query " << q;
    }
  }
  // Nothing kept: an empty BVH, every query empty.
  const Mesh<3> mesh = icosphere(1, 1.0, {0, 0, 0});
  const Bvh none(mesh, Bvh::Enclosures::all, [](const Vec<3>&, const Vec<3>&) { return false; });
  EXPECT_TRUE(none.triangles().empty());
  EXPECT_TRUE(query(none, Vec<3>{-2, -2, -2}, Vec<3>{2, 2, 2}, 1.0).empty());
}

// A window (the chunks a filter accepts) of a thickened open cap, for a CDR and a TIR (a BIR takes
// the same candidate lists):
// the window's chunks are the whole image's (cells, and which are stored as one value), the
// others stay at the surround. Windows: the last chunk alone, chunks 1 to 5 (consecutive, across
// rows and layers), and the chunks of each layer along z (the windows of cedar make --stream).
template <class Image, class Make>
void expect_windows_match(const Frame<3>& frame, std::int32_t surround, Make&& make) {
  const Image whole = make(ConvertOptions{});
  const Index<3> per = whole.grid.chunk_counts();
  ASSERT_GE(whole.grid.chunk_count(), 8);
  std::vector<std::function<bool(std::int64_t)>> windows;
  windows.push_back([last = whole.grid.chunk_count() - 1](std::int64_t k) { return k == last; });
  windows.push_back([](std::int64_t k) { return k >= 1 && k < 6; });  // across rows and layers
  for (std::int64_t z = 0; z < per[2]; ++z)
    windows.push_back([z, layer = per[0] * per[1]](std::int64_t k) { return k / layer == z; });
  for (std::size_t wi = 0; wi < windows.size(); ++wi) {
    ConvertOptions o;
    o.chunk_filter = windows[wi];
    const Image part = make(o);
    std::int64_t differ = 0, not_surround = 0, storage = 0;
    for (std::int64_t k = 0; k < whole.grid.chunk_count(); ++k) {
      const Index<3> c{k % per[0], k / per[0] % per[1], k / (per[0] * per[1])};
      const bool mine = windows[wi](k);
      std::int32_t a = 0, b = 0;
      const bool ua = part.grid.chunk_uniform(c, a), ub = whole.grid.chunk_uniform(c, b);
      if (mine && (ua != ub || (ua && a != b))) ++storage;
      for (std::int64_t z = 0; z < 64; ++z)
        for (std::int64_t y = 0; y < 64; ++y)
          for (std::int64_t x = 0; x < 64; ++x) {
            const Index<3> p{c[0] * 64 + x, c[1] * 64 + y, c[2] * 64 + z};
            if (p[0] >= frame.size[0] || p[1] >= frame.size[1] || p[2] >= frame.size[2]) continue;
            if (mine) {
              differ += part.grid.get(p) != whole.grid.get(p);
            } else {
              not_surround += part.grid.get(p) != surround;
            }
          }
    }
    EXPECT_EQ(differ, 0) << "window " << wi;
    EXPECT_EQ(storage, 0) << "window " << wi;
    EXPECT_EQ(not_surround, 0) << "window " << wi;
  }
}

TEST(Bvh, ThickenedWindowsGiveTheWholeImagesChunks) {
  Mesh<3> cap = icosphere(4, 6.0, {7, 7, 7});
  Mesh<3> open = cap;
  open.simplices.clear();
  for (const auto& s : cap.simplices)
    if (cap.vertices[s[0]][2] > 5.0) open.simplices.push_back(s);
  const double sigma = 1.0 / 8;
  const Quant q = Quant::from_delta(2 * sigma, 8);
  const MeshSolid solid{0.5};
  const Frame<3> frame = frame_for(open, sigma, 2 * sigma, solid);
  {
    SCOPED_TRACE("cdr");
    expect_windows_match<Cdr<3>>(
        frame, q.m, [&](const ConvertOptions& o) { return to_cdr(open, frame, q, o, solid); });
  }
  {
    SCOPED_TRACE("tir");
    expect_windows_match<Tir<3>>(
        frame, 1, [&](const ConvertOptions& o) { return to_tir(open, frame, o, solid); });
  }
}

}  // namespace
}  // namespace cedar::test
