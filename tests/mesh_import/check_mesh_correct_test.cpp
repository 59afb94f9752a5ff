// src/verify/check_mesh_correct.cpp (issue 13): the independent mesh check finds no violation in
// the CDRs to_cdr makes of closed and thickened meshes, and finds the corruptions planted in them
// (a flipped sign, a value raised above what the mesh allows).

#include <gtest/gtest.h>

#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

TEST(CheckMeshCorrect, BuilderOutputPassesAndPlantedErrorsAreFound) {
  auto rng = rng_for(1305);
  SCOPED_TRACE(seed_note());
  const Mesh<3> mesh =
      combine(icosphere(2, 1.0, {0, 0, 0}, 0.2, &rng), reversed(icosphere(1, 0.4, {0.05, 0, 0})));
  const Quant q = Quant::from_delta(0.3, 8);
  const Frame<3> frame = frame_for(mesh, 0.1, 0.3);
  Cdr<3> cdr = to_cdr(mesh, frame, q);
  const PropertyReport ok = check_correct(cdr, mesh);
  EXPECT_EQ(ok.violated, 0);
  EXPECT_LE(ok.undecided * 1000, ok.checked);
  // Plant errors: flip the sign of one band cell, raise another beyond its distance.
  std::int64_t flipped = 0, raised = 0;
  for (std::int64_t x = 0; x < frame.size[0] && (!flipped || !raised); ++x) {
    const Index<3> p{x, frame.size[1] / 2, frame.size[2] / 2};
    const std::int32_t u = cdr.value(p);
    if (u != 0 && u > -q.m && u < q.m && !flipped) {
      cdr.grid.set(p, -u);
      flipped = 1;
    } else if (u > 0 && u < q.m - 20 && flipped && !raised) {
      cdr.grid.set(p, u + 20);
      raised = 1;
    }
  }
  ASSERT_TRUE(flipped && raised);
  const PropertyReport bad = check_correct(cdr, mesh);
  EXPECT_EQ(bad.violated, 2) << "the planted errors";
  // Thickened open surfaces: a cap of the sphere.
  Mesh<3> cap = icosphere(2, 1.0, {0, 0, 0});
  std::vector<Mesh<3>::Simplex> kept;
  for (const auto& s : cap.simplices)
    if (cap.vertices[s[0]][2] > 0.2) kept.push_back(s);
  cap.simplices = kept;
  const MeshSolid solid{0.25};
  const Frame<3> f2 = frame_for(cap, 0.1, 0.3, solid);
  const Cdr<3> thick = to_cdr(cap, f2, q, {}, solid);
  const PropertyReport t = check_correct(thick, cap, solid);
  EXPECT_EQ(t.violated, 0);
  EXPECT_LE(t.undecided * 1000, t.checked);
  // Without the thickening the same image is judged against an open mesh: refused.
  EXPECT_THROW((void)check_correct(thick, cap), Error);
}

}  // namespace
}  // namespace cedar::test
