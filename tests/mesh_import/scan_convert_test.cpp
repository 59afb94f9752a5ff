// docs/mesh_import.md "Scan conversion": to_cdr / to_tir / to_bir of a closed mesh
// (scan_convert.cpp, triangle outward, signs along rows) against the hierarchical path it replaced
// (mesh_import::to_*_hierarchical, mesh_to_image.cpp), cell by cell and byte for byte: seeded
// random closed meshes (the families of mesh_to_image_test.cpp), frames of several chunks along
// every axis (so that winding numbers are carried from chunk to chunk), the bench's icosphere
// and examples/bracket.stl. The exact oracle checks of the new path are in mesh_to_image_test.cpp.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "cedar/io/mesh_io.hpp"
#include "cedar/io/native.hpp"
#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "mesh_import/mesh_to_image.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

// The first cell whose values differ, or "" when the grids agree everywhere.
template <class Image>
std::string first_difference(const Image& a, const Image& b) {
  if (a.frame.size != b.frame.size) return "different sizes";
  const Index<3> n = a.frame.size;
  for (std::int64_t z = 0; z < n[2]; ++z)
    for (std::int64_t y = 0; y < n[1]; ++y)
      for (std::int64_t x = 0; x < n[0]; ++x) {
        const Index<3> p{x, y, z};
        if (a.grid.get(p) != b.grid.get(p))
          return "cell (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                 std::to_string(z) + "): " + std::to_string(a.grid.get(p)) + " vs hierarchical " +
                 std::to_string(b.grid.get(p));
      }
  return "";
}

struct Case {
  Mesh<3> mesh;
  std::string what;
  double sigma, delta;
  int bits, threads;
};

void expect_same(const Case& c) {
  const Quant q = Quant::from_delta(c.delta, c.bits);
  const Frame<3> frame = frame_for(c.mesh, c.sigma, c.delta);
  ConvertOptions options;
  options.exec.threads = c.threads;
  const std::string note = c.what + ", sigma " + std::to_string(c.sigma) + " delta " +
                           std::to_string(c.delta) + " bits " + std::to_string(c.bits) + " frame " +
                           std::to_string(frame.size[0]) + "x" + std::to_string(frame.size[1]) +
                           "x" + std::to_string(frame.size[2]);
  {
    const auto fast = to_cdr_with_stats(c.mesh, frame, q, options);
    const auto slow = mesh_import::to_cdr_hierarchical(c.mesh, frame, q, options);
    EXPECT_EQ(first_difference(fast.image, slow.image), "") << "CDR, " << note;
    EXPECT_EQ(encode_native(fast.image, "m"), encode_native(slow.image, "m")) << "CDR, " << note;
    EXPECT_EQ(fast.stats.unproven_cells, slow.stats.unproven_cells) << "CDR, " << note;
  }
  {
    const auto fast = to_tir_with_stats(c.mesh, frame, options);
    const auto slow = mesh_import::to_tir_hierarchical(c.mesh, frame, options);
    EXPECT_EQ(first_difference(fast.image, slow.image), "") << "TIR, " << note;
    EXPECT_EQ(encode_native(fast.image, "m"), encode_native(slow.image, "m")) << "TIR, " << note;
  }
  {
    const auto fast = to_bir(c.mesh, frame, options);
    const auto slow = mesh_import::to_bir_hierarchical(c.mesh, frame, options).image;
    EXPECT_EQ(first_difference(fast, slow), "") << "BIR, " << note;
    EXPECT_EQ(encode_native(fast, "m"), encode_native(slow, "m")) << "BIR, " << note;
  }
}

TEST(ScanConvert, SameValuesAsTheHierarchicalPathOnRandomClosedMeshes) {
  auto rng = rng_for(1313);
  SCOPED_TRACE(seed_note());
  const std::size_t count = cases(16, 200);
  for (std::size_t k = 0; k < count; ++k) {
    Case c;
    c.mesh = random_closed_mesh(rng, c.what);
    c.what = "mesh " + std::to_string(k) + " (" + c.what + ")";
    // Fine steps too, so that the frames span several chunks (64 cells) along each axis.
    c.sigma = std::array{0.15, 0.05, 0.025, 0.02}[rng() % 4];
    c.delta = c.sigma * static_cast<double>(1 + rng() % 3);
    c.bits = std::array{3, 4, 8}[rng() % 3];
    c.threads = 1 + static_cast<int>(rng() % 2);
    expect_same(c);
    if (testing::Test::HasFailure()) return;
  }
}

TEST(ScanConvert, SameValuesAsTheHierarchicalPathOnTheBenchIcosphereAndTheBracket) {
  Case ball{icosphere(4, 5.0, {8, 8, 8}), "icosphere of 5120 triangles", 1.0 / 16, 2.0 / 16, 8, 2};
  expect_same(ball);
  Case fine{icosphere(2, 5.0, {8, 8, 8}), "icosphere of 320 triangles", 1.0 / 24, 3.0 / 24, 4, 1};
  expect_same(fine);
  Case bracket{read_mesh<3>(std::string(CEDAR_SOURCE_DIR) + "/examples/bracket.stl"),
               "examples/bracket.stl",
               0.5,
               1.0,
               8,
               2};
  expect_same(bracket);
}

/// ConvertOptions scanning only the chunks k with k % 2 == parity (Grid's chunk order).
ConvertOptions chunks_of_parity(std::int64_t parity) {
  ConvertOptions o;
  o.chunk_filter = [parity](std::int64_t c) { return c % 2 == parity; };
  return o;
}

/// Cell by cell, `a` (made of the even chunks) and `b` (the odd ones) against `whole`: cells
/// where the image that made a cell's chunk differs from `whole`, cells of the other image not
/// left at the surround value m, and cells of `whole` not at m.
struct SplitCounts {
  std::int64_t differ = 0, left_at_surround = 0, changed = 0;
};
SplitCounts compare_split(const Cdr<3>& whole, const Cdr<3>& a, const Cdr<3>& b, int m) {
  const Index<3> per = whole.grid.chunk_counts();
  const Index<3> size = whole.frame.size;
  const std::int64_t side = Grid<3>::kChunkSide;
  SplitCounts n;
  for (std::int64_t z = 0; z < size[2]; ++z)
    for (std::int64_t y = 0; y < size[1]; ++y)
      for (std::int64_t x = 0; x < size[0]; ++x) {
        const Index<3> p{x, y, z};
        const std::int64_t c = x / side + per[0] * (y / side + per[1] * (z / side));
        const Cdr<3>& mine = c % 2 == 0 ? a : b;
        const Cdr<3>& other = c % 2 == 0 ? b : a;
        n.differ += mine.grid.get(p) != whole.grid.get(p);
        n.left_at_surround += other.grid.get(p) != m;
        n.changed += whole.grid.get(p) != m;
      }
  return n;
}

// ConvertOptions::chunk_filter: images made with complementary filters combine, chunk by chunk,
// into the unfiltered image (the winding numbers are still carried through the chunks left out).
TEST(ScanConvert, ComplementaryChunkFiltersCombineIntoTheWholeImage) {
  const Mesh<3> mesh = icosphere(3, 5.0, {8, 8, 8});
  const double sigma = 1.0 / 16;
  const Quant q = Quant::from_delta(2 * sigma, 8);
  const Frame<3> frame = frame_for(mesh, sigma, 2 * sigma);
  ASSERT_GE(frame.size[0], 2 * Grid<3>::kChunkSide);
  const Cdr<3> whole = to_cdr(mesh, frame, q);
  const Cdr<3> a = to_cdr(mesh, frame, q, chunks_of_parity(0));
  const Cdr<3> b = to_cdr(mesh, frame, q, chunks_of_parity(1));
  const SplitCounts n = compare_split(whole, a, b, q.m);
  EXPECT_EQ(n.differ, 0);
  EXPECT_EQ(n.left_at_surround, 0) << "chunks left out must stay at the surround value";
}

// ConvertOptions::chunk_filter on the hierarchical path (thickened solids; cedar make --stream):
// images made with complementary filters are, chunk by chunk, the unfiltered image, and the
// chunks a filter leaves out stay at the surround value — for a thickened open cap and for the
// hierarchical path of a closed mesh.
TEST(ScanConvert, HierarchicalChunkFiltersCombineIntoTheWholeImage) {
  Mesh<3> cap = icosphere(2, 5.0, {8, 8, 8});
  Mesh<3> open = cap;
  open.simplices.clear();
  for (const auto& s : cap.simplices)
    if (cap.vertices[s[0]][2] > 7.0) open.simplices.push_back(s);
  const double sigma = 1.0 / 16;
  const Quant q = Quant::from_delta(2 * sigma, 8);
  for (const bool thick : {true, false}) {
    SCOPED_TRACE(thick ? "thickened open cap" : "closed icosphere, hierarchical");
    const Mesh<3>& mesh = thick ? open : cap;
    const MeshSolid solid{thick ? 0.25 : 0.0};
    const Frame<3> frame = frame_for(mesh, sigma, 2 * sigma, solid);
    ASSERT_GE(frame.size[0], 2 * Grid<3>::kChunkSide);
    const auto make = [&](const ConvertOptions& o) {
      return mesh_import::to_cdr_hierarchical(mesh, frame, q, o, solid).image;
    };
    const Cdr<3> whole = make({});
    const Cdr<3> a = make(chunks_of_parity(0)), b = make(chunks_of_parity(1));
    const SplitCounts n = compare_split(whole, a, b, q.m);
    EXPECT_EQ(n.differ, 0);
    EXPECT_EQ(n.left_at_surround, 0) << "chunks left out must stay at the surround value";
    EXPECT_GT(n.changed, 0);
  }
}

}  // namespace
}  // namespace cedar::test
