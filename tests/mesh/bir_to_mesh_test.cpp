// SPEC §7, seed Alg 10: BIR → BMR and TIR → BMR. The mesh of a BIR must be closed, manifold,
// oriented outward, free of degenerate simplices and (3-D) of self-intersections, and enclose
// exactly σⁿ·(number of 1-cells) — counted here from the image, an oracle independent of the
// mesh. Pinches (1-cells touching along an edge or at a vertex) are covered exhaustively on small
// blocks, by random dense images and by hand-made cases; the test ball of SPEC §8 has χ = 2, a
// torus χ = 0; the output does not depend on the thread count.

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <set>

#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
Bir<n> empty_bir(const Index<n>& size, double sigma = 1.0, std::int32_t surround = 0) {
  Bir<n> b;
  b.frame = Frame<n>::make(sigma, Vec<n>{}, size);
  b.grid = Grid<n>(size, 1, surround);
  b.surround = surround;
  return b;
}

template <int n>
std::int64_t count_value(const Bir<n>& bir, std::int32_t value) {
  std::int64_t k = 0;
  for_each_cell<n>(bir.frame, 0, [&](const Index<n>& p) { k += bir.grid.get(p) == value; });
  return k;
}

double power(double s, int n) {
  double r = 1;
  for (int i = 0; i < n; ++i) r *= s;
  return r;
}

std::string first_problems(const MeshReport& r) {
  std::string s;
  for (std::size_t i = 0; i < r.problems.size() && i < 4; ++i) s += r.problems[i] + "\n";
  return s;
}

/// 2-D: no two segments at the same pair of positions (unit lattice segments can only overlap
/// that way; touching at a shared position is allowed).
bool segments_distinct(const Mesh<2>& mesh) {
  std::set<std::array<double, 4>> seen;
  for (const auto& s : mesh.simplices) {
    std::array<double, 2> a{mesh.vertices[s[0]][0], mesh.vertices[s[0]][1]};
    std::array<double, 2> b{mesh.vertices[s[1]][0], mesh.vertices[s[1]][1]};
    if (b < a) std::swap(a, b);
    if (!seen.insert({a[0], a[1], b[0], b[1]}).second) return false;
  }
  return true;
}

/// The mesh of a BIR: every check of check_mesh, and the exact volume: σⁿ·#1-cells when the
/// surround is 0; with surround 1 the mesh bounds the 0-cells, oriented into them, so its volume
/// is −σⁿ·#0-cells (and ok() is false only for that sign).
template <int n>
MeshReport expect_good_mesh(const Bir<n>& bir, const Mesh<n>& mesh, bool intersections = true) {
  const MeshReport r = check_mesh<n>(mesh, {.self_intersections = intersections && n == 3});
  const bool inverted = bir.surround == 1;
  const std::int64_t cells = count_value<n>(bir, inverted ? 0 : 1);
  EXPECT_EQ(r.open_faces, 0) << first_problems(r);
  EXPECT_EQ(r.misoriented_faces, 0) << first_problems(r);
  EXPECT_EQ(r.nonmanifold_vertices, 0) << first_problems(r);
  EXPECT_EQ(r.degenerate, 0) << first_problems(r);
  if (n == 3 && intersections) {
    EXPECT_EQ(r.self_intersections, 0) << first_problems(r);
  }
  // Dyadic σ and integer lattice points: every determinant and the sum are exact.
  EXPECT_EQ(r.volume, (inverted ? -1 : 1) * power(bir.frame.sigma, n) * static_cast<double>(cells));
  if (cells > 0 && !inverted) {
    EXPECT_TRUE(r.ok()) << first_problems(r);
  }
  if constexpr (n == 2) {
    EXPECT_TRUE(segments_distinct(mesh));
  }
  // Every vertex is a lattice point of the domain box.
  for (const Vec<n>& v : mesh.vertices) {
    for (int i = 0; i < n; ++i) {
      const double k = (v[i] - bir.frame.origin[i]) / bir.frame.sigma;
      EXPECT_EQ(k, std::floor(k));
      EXPECT_GE(k, 0);
      EXPECT_LE(k, static_cast<double>(bir.frame.size[i]));
    }
  }
  return r;
}

/// 4-D at arbitrary pinches (docs/decisions.md, "Mesh extraction (BIR)"): the rule does not
/// always find a manifold there, but the mesh is still consistently oriented, free of degenerate
/// simplices and of the exact volume; returns whether it is also closed and manifold.
template <int n>
bool expect_oriented_mesh(const Bir<n>& bir, const Mesh<n>& mesh) {
  const MeshReport r = check_mesh<n>(mesh);
  EXPECT_EQ(r.misoriented_faces, 0) << first_problems(r);
  EXPECT_EQ(r.degenerate, 0) << first_problems(r);
  EXPECT_EQ(r.volume, power(bir.frame.sigma, n) * static_cast<double>(count_value<n>(bir, 1)));
  return r.closed() && r.manifold();
}

template <int n>
Bir<n> random_bir(std::mt19937_64& rng, std::int64_t side, double density) {
  Index<n> size;
  for (int i = 0; i < n; ++i) size[i] = side;
  Bir<n> b = empty_bir<n>(size);
  std::uniform_real_distribution<double> u(0, 1);
  for_each_cell<n>(b.frame, 0, [&](const Index<n>& p) {
    if (u(rng) < density) b.grid.set(p, 1);
  });
  return b;
}

// ---- pinches, exhaustively and at random ------------------------------------------------------

// Every configuration of a 2×2 (2-D), 2×2×2 (3-D) block, surround 0: the centre lattice point sees
// every pattern of its 2ⁿ cells (diagonal pairs, the checkerboard, rings of six around a point).
template <int n>
void all_blocks(std::int64_t side) {
  Index<n> size;
  for (int i = 0; i < n; ++i) size[i] = side;
  std::int64_t cells = 1;
  for (int i = 0; i < n; ++i) cells *= side;
  for (std::uint64_t pattern = 1; pattern < (std::uint64_t{1} << cells); ++pattern) {
    SCOPED_TRACE("pattern " + std::to_string(pattern));
    Bir<n> b = empty_bir<n>(size);
    std::int64_t k = 0;
    for_each_cell<n>(b.frame, 0, [&](const Index<n>& p) {
      if ((pattern >> k++) & 1) b.grid.set(p, 1);
    });
    expect_good_mesh<n>(b, to_mesh<n>(b));
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(BirToMesh, EveryBlock2D) {
  all_blocks<2>(2);
  all_blocks<2>(3);  // 3×3: 511 patterns, pinches next to pinches
}
TEST(BirToMesh, EveryBlock3D) {
  all_blocks<3>(2);
}
// 4-D: a sample of the 65535 patterns of a 2×2×2×2 block (all under CEDAR_TEST_FULL).
TEST(BirToMesh, Blocks4D) {
  auto rng = rng_for(70);
  SCOPED_TRACE(seed_note());
  const std::uint64_t count = full_run() ? 65535 : 100;
  std::size_t manifold = 0;
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::uint64_t pattern = full_run() ? k + 1 : 1 + rng() % 65535;
    SCOPED_TRACE("pattern " + std::to_string(pattern));
    Bir<4> b = empty_bir<4>(Index<4>{{2, 2, 2, 2}});
    std::int64_t bit = 0;
    for_each_cell<4>(b.frame, 0, [&](const Index<4>& p) {
      if ((pattern >> bit++) & 1) b.grid.set(p, 1);
    });
    manifold += expect_oriented_mesh<4>(b, to_mesh<4>(b));
    if (::testing::Test::HasFailure()) return;
  }
  // Most patterns give a closed manifold; the others are the known 4-D limitation.
  EXPECT_GT(manifold, count / 2);
}

// Random dense images: pinches along edges and at vertices next to each other, in every
// combination the neighbourhood of a lattice point and of its edges can show.
template <int n>
void random_dense(std::uint64_t salt, std::size_t count, std::int64_t side) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (std::size_t c = 0; c < count; ++c) {
    SCOPED_TRACE("image " + std::to_string(c));
    const double density = 0.3 + 0.4 * static_cast<double>(c % 5) / 4;
    const Bir<n> b = random_bir<n>(rng, side, density);
    expect_good_mesh<n>(b, to_mesh<n>(b), c % 10 == 0);  // the pair test is the slow part
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(BirToMesh, RandomDense2D) {
  random_dense<2>(71, cases(200, 2000), 9);
}
TEST(BirToMesh, RandomDense3D) {
  random_dense<3>(72, cases(150, 1500), 6);
}
TEST(BirToMesh, RandomDense4D) {
  auto rng = rng_for(73);
  SCOPED_TRACE(seed_note());
  for (std::size_t c = 0; c < cases(12, 200); ++c) {
    const Bir<4> b = random_bir<4>(rng, 4, 0.3 + 0.1 * static_cast<double>(c % 5));
    expect_oriented_mesh<4>(b, to_mesh<4>(b));
    if (::testing::Test::HasFailure()) return;
  }
}

// The brief's checkerboard: 2×2×2 cells of alternating value touch along edges and at the
// centre vertex. The 1-cells are kept apart: four closed cubes, each with its own surface.
TEST(BirToMesh, Checkerboard) {
  for (const int parity : {0, 1}) {
    Bir<3> b = empty_bir<3>(Index<3>{{2, 2, 2}});
    for_each_cell<3>(b.frame, 0, [&](const Index<3>& p) {
      if ((p[0] + p[1] + p[2]) % 2 == parity) b.grid.set(p, 1);
    });
    const Mesh<3> mesh = to_mesh<3>(b);
    const MeshReport r = expect_good_mesh<3>(b, mesh);
    EXPECT_EQ(r.euler, 8);  // four spheres
    EXPECT_EQ(r.simplices, 4 * 12);
    EXPECT_EQ(r.vertices, 4 * 8);
  }
}

// Two cubes sharing only an edge, and only a vertex: two spheres (the vertices on the contact
// are duplicated); a face-connected L of three cubes: one sphere.
TEST(BirToMesh, TouchingParts) {
  {
    Bir<3> b = empty_bir<3>(Index<3>{{4, 4, 4}});
    b.grid.set(Index<3>{{1, 1, 1}}, 1);
    b.grid.set(Index<3>{{2, 2, 1}}, 1);
    const MeshReport r = expect_good_mesh<3>(b, to_mesh<3>(b));
    EXPECT_EQ(r.euler, 4);
    EXPECT_EQ(r.vertices, 16);
  }
  {
    Bir<3> b = empty_bir<3>(Index<3>{{4, 4, 4}});
    b.grid.set(Index<3>{{1, 1, 1}}, 1);
    b.grid.set(Index<3>{{2, 2, 2}}, 1);
    const MeshReport r = expect_good_mesh<3>(b, to_mesh<3>(b));
    EXPECT_EQ(r.euler, 4);
    EXPECT_EQ(r.vertices, 16);
  }
  {
    Bir<3> b = empty_bir<3>(Index<3>{{4, 4, 4}});
    b.grid.set(Index<3>{{1, 1, 1}}, 1);
    b.grid.set(Index<3>{{2, 1, 1}}, 1);
    b.grid.set(Index<3>{{2, 2, 1}}, 1);
    const MeshReport r = expect_good_mesh<3>(b, to_mesh<3>(b));
    EXPECT_EQ(r.euler, 2);
  }
}

/// The messages of the test failures f() raises (intercepted: they do not fail this test).
template <class F>
std::string failures_of(F&& f) {
  ::testing::TestPartResultArray results;
  {
    const ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
    f();
  }
  std::string all;
  for (int i = 0; i < results.size(); ++i) all += results.GetTestPartResult(i).message();
  return all;
}

// The checks above bite: a removed triangle, a flipped one, the duplicated vertices merged back
// (plain sharing by position: the pinch becomes non-manifold) and a wrong cell count all fail.
TEST(BirToMesh, ChecksBite) {
  Bir<3> b = empty_bir<3>(Index<3>{{4, 4, 4}});
  b.grid.set(Index<3>{{1, 1, 1}}, 1);
  b.grid.set(Index<3>{{2, 2, 1}}, 1);
  const Mesh<3> good = to_mesh<3>(b);
  Mesh<3> open = good;
  open.simplices.pop_back();
  EXPECT_NE(failures_of([&] { expect_good_mesh<3>(b, open); }).find("r.open_faces"),
            std::string::npos);
  Mesh<3> flipped = good;
  std::swap(flipped.simplices[3][0], flipped.simplices[3][1]);
  EXPECT_NE(failures_of([&] { expect_good_mesh<3>(b, flipped); }).find("r.misoriented_faces"),
            std::string::npos);
  Mesh<3> shared = good;
  std::map<std::array<double, 3>, std::uint32_t> first;
  std::vector<std::uint32_t> to(good.vertices.size());
  for (std::uint32_t v = 0; v < good.vertices.size(); ++v) {
    const Vec<3>& p = good.vertices[v];
    to[v] = first.emplace(std::array<double, 3>{p[0], p[1], p[2]}, v).first->second;
  }
  for (auto& s : shared.simplices)
    for (auto& v : s) v = to[v];
  EXPECT_NE(failures_of([&] { expect_good_mesh<3>(b, shared); }).find("r.nonmanifold_vertices"),
            std::string::npos);
  Bir<3> more = b;
  more.grid.set(Index<3>{{3, 3, 3}}, 1);
  EXPECT_NE(
      failures_of([&] { expect_good_mesh<3>(more, good); }).find("static_cast<double>(cells)"),
      std::string::npos);
}

// 1-cells touching diagonally along the lattice line x = y = 2 in `layers` consecutive layers, and
// face-connected around both ends of that stretch by an L of three cells below and above. Over
// two or more layers the middle lattice points keep the 1-cells apart: a solid torus (χ = 0)
// with a tunnel of zero width. Over one layer, keeping them apart would put the edge on four
// triangles (both ends see the 1-cells face-connected): the rule joins them there, a ball.
Bir<3> pinched_ring(std::int64_t layers) {
  Bir<3> b = empty_bir<3>(Index<3>{{4, 4, layers + 4}});
  for (std::int64_t z = 2; z < 2 + layers; ++z) {
    b.grid.set(Index<3>{{1, 1, z}}, 1);
    b.grid.set(Index<3>{{2, 2, z}}, 1);
  }
  for (const std::int64_t z : {std::int64_t{1}, 2 + layers}) {
    b.grid.set(Index<3>{{1, 1, z}}, 1);
    b.grid.set(Index<3>{{2, 1, z}}, 1);
    b.grid.set(Index<3>{{2, 2, z}}, 1);
  }
  return b;
}

TEST(BirToMesh, PinchedEdgeBetweenConnectedEnds) {
  {
    const Bir<3> b = pinched_ring(1);
    EXPECT_EQ(expect_good_mesh<3>(b, to_mesh<3>(b)).euler, 2);
  }
  for (const std::int64_t layers : {2, 3}) {
    const Bir<3> b = pinched_ring(layers);
    EXPECT_EQ(expect_good_mesh<3>(b, to_mesh<3>(b)).euler, 0);
  }
}

// Cells on the domain border: their faces against the surround close the surface there.
TEST(BirToMesh, DomainBorder) {
  {
    Bir<3> b = empty_bir<3>(Index<3>{{3, 4, 5}});
    for_each_cell<3>(b.frame, 0, [&](const Index<3>& p) { b.grid.set(p, 1); });
    const MeshReport r = expect_good_mesh<3>(b, to_mesh<3>(b));
    EXPECT_EQ(r.euler, 2);
    EXPECT_EQ(r.area, 2.0 * (12 + 15 + 20));
  }
  {
    // Surround 1: the mesh bounds the 0-cells, oriented from the 1-cells out (into the 0-cells):
    // closed and manifold, with the negative volume of the 0-cells.
    Bir<3> b = empty_bir<3>(Index<3>{{5, 5, 5}}, 0.5, 1);
    b.grid.set(Index<3>{{2, 2, 2}}, 0);
    b.grid.set(Index<3>{{2, 3, 2}}, 0);
    b.grid.set(Index<3>{{0, 0, 0}}, 0);  // touches the border: its faces there face the surround
    const Mesh<3> mesh = to_mesh<3>(b);
    const MeshReport r = check_mesh<3>(mesh, {.self_intersections = true});
    EXPECT_TRUE(r.closed() && r.manifold()) << first_problems(r);
    EXPECT_EQ(r.misoriented_faces, 0);
    EXPECT_EQ(r.self_intersections, 0);
    EXPECT_EQ(r.volume, -3 * 0.125);
    EXPECT_EQ(r.euler, 4);
  }
  {
    // All 1-cells, surround 1, and all 0-cells: no boundary, an empty mesh.
    const Bir<3> ones = empty_bir<3>(Index<3>{{9, 9, 9}}, 1.0, 1);
    EXPECT_TRUE(to_mesh<3>(ones).simplices.empty());
    const Bir<3> zeros = empty_bir<3>(Index<3>{{9, 9, 9}});
    EXPECT_TRUE(to_mesh<3>(zeros).simplices.empty());
  }
}

TEST(BirToMesh, RejectsValuesOtherThanZeroAndOne) {
  Bir<2> b = empty_bir<2>(Index<2>{{20, 20}});
  b.grid.set(Index<2>{{13, 4}}, 2);
  EXPECT_THROW((void)to_mesh<2>(b), Error);
  Bir<2> s = empty_bir<2>(Index<2>{{4, 4}});
  s.surround = -1;
  EXPECT_THROW((void)to_mesh<2>(s), Error);
}

// ---- the test ball and random scenes
// -------------------------------------------------------------

Scene<3> ball_scene() {
  return std::get<Scene<3>>(load_scene(std::string(CEDAR_SOURCE_DIR) + "/examples/ball.json"));
}

std::vector<double> ball_sigmas() {
  std::vector<double> s{1, 0.5, 0.25, 0.125, 0.0625};
  if (full_run()) s.push_back(0.03125);
  return s;
}

// SPEC §8's ball at 1/σ ∈ {1, 2, 4, 8, 16} (32 under CEDAR_TEST_FULL): from the BIR (Alg 8) and
// from the TIR (Alg 9, then dilation): a sphere (χ = 2) of the exact volume of its 1-cells.
TEST(BirToMesh, TestBall) {
  const Scene<3> scene = ball_scene();
  for (const double sigma : ball_sigmas()) {
    SCOPED_TRACE("sigma " + std::to_string(sigma));
    const Frame<3> frame = frame_covering<3>(*scene.domain, sigma);
    const Bir<3> bir = to_bir<3>(scene.shape, frame);
    const Mesh<3> mesh = to_mesh<3>(bir);
    // Self-intersections only where the pair test stays cheap.
    const MeshReport r = expect_good_mesh<3>(bir, mesh, sigma >= 0.125);
    EXPECT_EQ(r.euler, 2);

    const Tir<3> tir = to_tir<3>(scene.shape, frame);
    const std::uint64_t seed = 7;
    const Mesh<3> from_tir = to_mesh<3>(tir, {.seed = seed});
    const Bir<3> dilated = to_bir<3>(tir, {.seed = seed});
    const MeshReport t = expect_good_mesh<3>(dilated, from_tir, sigma >= 0.125);
    EXPECT_EQ(t.euler, 2);
    if (sigma >= 0.25) {  // to_mesh(tir) is to_mesh(to_bir(tir)), exactly
      const Mesh<3> again = to_mesh<3>(dilated);
      EXPECT_EQ(from_tir.vertices, again.vertices);
      EXPECT_EQ(from_tir.simplices, again.simplices);
    }
  }
}

// A torus: χ = 0; boxes touching along an edge and at a vertex (aligned with the cells, so the
// BIR has the pinch): two spheres each.
TEST(BirToMesh, KnownTopology) {
  struct Case {
    const char* shape;
    std::int64_t euler;
  };
  const Case cases_[] = {
      {R"({"torus": {"center": [8, 8, 8], "axis": [0.3, 0.2, 1], "major": 5, "minor": 1.5}})", 0},
      {R"({"union": [{"box": {"center": [6, 6, 8], "half": [2, 2, 2]}},
                    {"box": {"center": [10, 10, 8], "half": [2, 2, 2]}}]})",
       4},
      {R"({"union": [{"box": {"center": [6, 6, 6], "half": [2, 2, 2]}},
                    {"box": {"center": [10, 10, 10], "half": [2, 2, 2]}}]})",
       4},
      {R"({"difference": [{"box": {"center": [8, 8, 8], "half": [6, 6, 6]}},
                         {"ball": {"center": [8, 8, 8], "radius": 4}}]})",
       4},  // a hollow box: two spheres
  };
  for (const Case& c : cases_) {
    SCOPED_TRACE(c.shape);
    const std::string text =
        std::string(
            R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]}, "shape": )") +
        c.shape + "}";
    const Scene<3> scene = parse_scene_as<3>(text, "scene");
    for (const double sigma : {0.5, 0.25}) {
      const Bir<3> bir = to_bir<3>(scene.shape, frame_covering<3>(*scene.domain, sigma));
      const MeshReport r = expect_good_mesh<3>(bir, to_mesh<3>(bir), sigma >= 0.5);
      EXPECT_EQ(r.euler, c.euler) << "sigma " << sigma;
    }
  }
}

// ≥ 50 seeded random CSG scenes (thin parts, touching parts, holes): from the BIR and the TIR.
TEST(BirToMesh, RandomScenes) {
  auto rng = rng_for(74);
  SCOPED_TRACE(seed_note());
  const std::size_t count = cases(50, 500);
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<3>(rng);
    SCOPED_TRACE("scene " + std::to_string(s) + ": " + scene.dump());
    const Shape<3> shape = shape_of<3>(scene);
    const Frame<3> frame = frame_for<3>(shape, s % 3 == 0 ? 0.25 : 0.5, 0.5);
    const Bir<3> bir = to_bir<3>(shape, frame);
    const MeshReport r = expect_good_mesh<3>(bir, to_mesh<3>(bir), s % 3 != 0);
    EXPECT_EQ(r.euler % 2, 0);
    const Tir<3> tir = to_tir<3>(shape, frame);
    expect_good_mesh<3>(to_bir<3>(tir, {.seed = s}), to_mesh<3>(tir, {.seed = s}), false);
    if (::testing::Test::HasFailure()) return;
  }
}

// 2-D: the seed's disk and random scenes give closed polygons whose signed area is σ²·#1-cells.
TEST(BirToMesh, Polygons2D) {
  const Scene<2> disk = parse_scene_as<2>(kDiskScene, "disk");
  for (const double sigma : {1.0, 0.5, 0.25, 0.125}) {
    const Bir<2> bir = to_bir<2>(disk.shape, frame_covering<2>(*disk.domain, sigma));
    const MeshReport r = expect_good_mesh<2>(bir, to_mesh<2>(bir));
    EXPECT_EQ(r.euler, 0);
  }
  auto rng = rng_for(75);
  SCOPED_TRACE(seed_note());
  for (std::size_t s = 0; s < cases(50, 500); ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<2>(rng);
    SCOPED_TRACE(scene.dump());
    const Shape<2> shape = shape_of<2>(scene);
    const Frame<2> frame = frame_for<2>(shape, 0.25, 0.5);
    const Bir<2> bir = to_bir<2>(shape, frame);
    expect_good_mesh<2>(bir, to_mesh<2>(bir));
    const Tir<2> tir = to_tir<2>(shape, frame);
    expect_good_mesh<2>(to_bir<2>(tir, {.seed = s}), to_mesh<2>(tir, {.seed = s}));
    if (::testing::Test::HasFailure()) return;
  }
}

// 4-D: a ball gives a closed, oriented 3-manifold (χ = 0) of the exact 4-volume of its cells.
TEST(BirToMesh, Ball4D) {
  const Scene<4> scene = parse_scene_as<4>(
      R"({"dimension": 4, "domain": {"min": [0, 0, 0, 0], "max": [16, 16, 16, 16]},
          "shape": {"ball": {"center": [8, 8, 8, 8], "radius": 5}}})",
      "4-D ball");
  for (const double sigma : {2.0, 1.0}) {
    const Bir<4> bir = to_bir<4>(scene.shape, frame_covering<4>(*scene.domain, sigma));
    const MeshReport r = expect_good_mesh<4>(bir, to_mesh<4>(bir));
    EXPECT_EQ(r.euler, 0);
  }
}

// The same mesh, byte for byte, for 1 and 2 threads (and the default), on an image large enough
// to span several chunks.
TEST(BirToMesh, ThreadCountDoesNotMatter) {
  const Scene<3> scene = ball_scene();
  const Bir<3> bir = to_bir<3>(scene.shape, frame_covering<3>(*scene.domain, 0.125));
  MeshOptions one, two, all;
  one.exec.threads = 1;
  two.exec.threads = 2;
  const Mesh<3> a = to_mesh<3>(bir, one), b = to_mesh<3>(bir, two), c = to_mesh<3>(bir, all);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.simplices.size(), b.simplices.size());
  EXPECT_EQ(0,
            std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vec<3>)));
  EXPECT_EQ(0, std::memcmp(a.simplices.data(), b.simplices.data(),
                           a.simplices.size() * sizeof(Mesh<3>::Simplex)));
  EXPECT_EQ(a.vertices, c.vertices);
  EXPECT_EQ(a.simplices, c.simplices);
  auto rng = rng_for(76);
  const Bir<4> dense = random_bir<4>(rng, 12, 0.5);
  const Mesh<4> d1 = to_mesh<4>(dense, one), d2 = to_mesh<4>(dense, two);
  EXPECT_EQ(d1.vertices, d2.vertices);
  EXPECT_EQ(d1.simplices, d2.simplices);
}

}  // namespace
}  // namespace cedar::test
