// src/io/threemf.cpp (issue 13): 3MF meshes through lib3mf — a round trip read back by lib3mf,
// the same bytes for the same mesh, build items with transforms (a mirrored one included),
// components, the unit converted to millimetres, and the bad inputs (not a zip, empty, no model,
// a missing object reference) refused with a message naming the file.

#include <gtest/gtest.h>

#include <string>

#include "cedar/io/mesh_io.hpp"
#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"

namespace cedar::test {
namespace {

const std::string kData = std::string(CEDAR_SOURCE_DIR) + "/tests/data/threemf/";

// lib3mf 1.8 writes coordinates with 6 decimals (docs/decisions.md "Mesh import"): the round trip
// keeps the topology exactly and the coordinates to 1e-6 mm.
TEST(ThreeMf, RoundTripThroughLib3mfKeepsTheMeshAndItsBytes) {
  const Mesh<3> m = icosphere(2, 1.0, {0.5, -0.25, 2.0});
  const std::vector<std::byte> bytes = encode_3mf(m, "ball");
  EXPECT_EQ(bytes, encode_3mf(m, "ball"));  // deterministic (fixed UUIDs)
  const Mesh<3> back = decode_3mf(bytes, "ball.3mf");
  ASSERT_EQ(back.vertices.size(), m.vertices.size());
  ASSERT_EQ(back.simplices.size(), m.simplices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k)
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(back.vertices[k][i], m.vertices[k][i], 1e-6);  // lib3mf writes 6 decimals
  EXPECT_EQ(back.simplices, m.simplices);
}

TEST(ThreeMf, BuildItemsTransformsComponentsAndUnits) {
  // tetra_inch_items.3mf (unit inch): the unit tetrahedron as an item, mirrored in x and moved by
  // 4 as a second item, and as a component moved by 5 in z of an item moved by 3 in y.
  const Mesh<3> m = read_mesh<3>(kData + "tetra_inch_items.3mf");
  ASSERT_EQ(m.vertices.size(), 12u);
  ASSERT_EQ(m.simplices.size(), 12u);
  const double in = 25.4;
  EXPECT_EQ(m.vertices[1][0], 1 * in);
  EXPECT_EQ(m.vertices[5][0], 3 * in);  // mirrored: -1 + 4
  EXPECT_EQ(m.vertices[8][1], 3 * in);
  EXPECT_EQ(m.vertices[8][2], 5 * in);
  EXPECT_EQ(unmatched_edges(m).count, 0);
  // Every item stays outward (the mirrored one's triangles were reversed): three positive volumes.
  EXPECT_NEAR(mesh_volume(m), 3 * in * in * in / 6, 1e-9 * in * in * in);
  // And its CDR is correct, checked exactly.
  const Quant q = Quant::from_delta(8.0, 8);
  const Frame<3> frame = frame_for(m, 4.0, 8.0);
  const Cdr<3> cdr = to_cdr(m, frame, q);
  const oracle::ExactMesh exact(soup(m));
  std::size_t wrong = 0, inside = 0;
  for (std::int64_t z = 0; z < frame.size[2]; ++z)
    for (std::int64_t y = 0; y < frame.size[1]; ++y)
      for (std::int64_t x = 0; x < frame.size[0]; ++x) {
        const std::int32_t u = cdr.value({x, y, z});
        if (u == 0) continue;
        const Vec<3> c = frame.centre_point({x, y, z});
        const auto w = exact.winding_number({oracle::Q(c[0]), oracle::Q(c[1]), oracle::Q(c[2])},
                                            {c[0], c[1], c[2]});
        if (!w || (*w != 0) != (u < 0)) ++wrong;
        inside += u < 0;
      }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(inside, 0u);
}

void expect_error(const std::string& file, const std::string& part) {
  try {
    (void)read_mesh<3>(kData + file);
    FAIL() << file << " was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find(part), std::string::npos) << m;
  }
}

TEST(ThreeMf, BadInputsAreRefusedNamingTheFile) {
  expect_error("missing_object.3mf", "3mf");
  expect_error("no_model.3mf", "3mf");
  const std::vector<std::byte> text = {std::byte{'s'}, std::byte{'o'}, std::byte{'l'}};
  EXPECT_THROW((void)decode_3mf(text, "x.3mf"), Error);
  try {
    (void)decode_3mf(text, "x.3mf");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.3mf: not a 3MF file"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)decode_3mf({}, "empty.3mf"), Error);
}

}  // namespace
}  // namespace cedar::test
