// OpenVDB issue #903 in cedar's test suite (issue 13, docs/mesh_import.md): two icospheres 0.1
// apart, voxel size 0.062 — where meshToLevelSet's flood fill from the band's edge flips signs
// between the surfaces. cedar's signs are exact: the test asserts 0 wrong signs for cedar and
// prints OpenVDB's count on the same mesh and voxel size (it asserts nothing about OpenVDB).
// The truth: each icosphere is convex, so a point is inside it iff it lies below every face's
// plane — decided in doubles where the plane test is far from 0, else by the exact oracle.

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>

#include <cstdio>

#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"

namespace cedar::test {
namespace {

// Vertices rounded to floats, so that OpenVDB (which takes float points) sees the same mesh.
Mesh<3> float_icosphere(int levels, double radius, const Vec<3>& centre) {
  Mesh<3> m = icosphere(levels, radius, centre, 0.0, nullptr, 0.0);
  for (auto& v : m.vertices)
    for (int i = 0; i < 3; ++i) v[i] = static_cast<double>(static_cast<float>(v[i]));
  return m;
}

class Truth {
 public:
  Truth(const Mesh<3>& a, const Mesh<3>& b, const Mesh<3>& both)
      : parts_{&a, &b}, exact_(soup(both)) {}
  // Inside the union, exactly.
  bool inside(const Vec<3>& p) const {
    bool any = false;
    for (const Mesh<3>* m : parts_) {
      bool in = true, sure = true;
      for (const auto& s : m->simplices) {
        const Vec<3>& a = m->vertices[s[0]];
        const Vec<3>& b = m->vertices[s[1]];
        const Vec<3>& c = m->vertices[s[2]];
        const double e0[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const double e1[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double n[3] = {e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2],
                             e0[0] * e1[1] - e0[1] * e1[0]};
        const double v = n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1]) + n[2] * (p[2] - a[2]);
        if (v > 1e-9) {
          in = false;
          break;
        }
        if (v > -1e-9) sure = false;
      }
      if (in && !sure) {
        const oracle::QPoint q{oracle::Q(p[0]), oracle::Q(p[1]), oracle::Q(p[2])};
        const auto w = exact_.winding_number(q, {p[0], p[1], p[2]});
        return w && *w != 0;
      }
      any = any || in;
    }
    return any;
  }

 private:
  std::array<const Mesh<3>*, 2> parts_;
  oracle::ExactMesh exact_;
};

TEST(OpenVdb903, TwoIcospheresATenthApartHaveNoWrongSigns) {
  const double voxel = 0.062, gap = 0.1;
  const Mesh<3> a = float_icosphere(3, 1.0, {-1.0 - gap / 2, 0, 0});
  const Mesh<3> b = float_icosphere(3, 1.0, {1.0 + gap / 2, 0, 0});
  const Mesh<3> both = combine(a, b);
  const Truth truth(a, b, both);
  const Quant q = Quant::from_delta(3 * voxel, 8);
  const Frame<3> frame = frame_for(both, voxel, q.delta());
  const Cdr<3> cdr = to_cdr(both, frame, q);
  std::int64_t wrong = 0, signed_cells = 0;
  for (std::int64_t z = 0; z < frame.size[2]; ++z)
    for (std::int64_t y = 0; y < frame.size[1]; ++y)
      for (std::int64_t x = 0; x < frame.size[0]; ++x) {
        const Index<3> p{x, y, z};
        const std::int32_t u = cdr.value(p);
        if (u == 0) continue;
        ++signed_cells;
        if ((u < 0) != truth.inside(frame.centre_point(p))) ++wrong;
      }
  EXPECT_EQ(wrong, 0) << "cedar: wrong signs among " << signed_cells << " signed cells";

  // OpenVDB's meshToLevelSet on the same triangles and voxel size (half width 3, its default).
  openvdb::initialize();
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  for (const auto& v : both.vertices)
    points.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]),
                        static_cast<float>(v[2]));
  // OpenVDB's sign comes from its flood fill, not from the winding: the triangles as they are.
  for (const auto& s : both.simplices) triangles.emplace_back(s[0], s[1], s[2]);
  const auto xform = openvdb::math::Transform::createLinearTransform(voxel);
  const openvdb::FloatGrid::Ptr grid =
      openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, triangles, 3.0f);
  const auto acc = grid->getConstAccessor();
  std::int64_t vdb_wrong = 0, vdb_checked = 0;
  const int lo[3] = {static_cast<int>(std::floor(-2.2 / voxel)),
                     static_cast<int>(std::floor(-1.2 / voxel)),
                     static_cast<int>(std::floor(-1.2 / voxel))};
  const int hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) {
        const float v = acc.getValue(openvdb::Coord(i, j, k));
        if (v == 0.0f) continue;
        ++vdb_checked;
        if ((v < 0.0f) != truth.inside(Vec<3>{i * voxel, j * voxel, k * voxel})) ++vdb_wrong;
      }
  std::printf(
      "[ info ] OpenVDB #903 case (two icospheres of %zu triangles each, %.2f apart, "
      "voxel %.3f): cedar %lld wrong signs of %lld signed cells; OpenVDB meshToLevelSet "
      "%lld wrong signs of %lld voxels\n",
      a.simplices.size(), gap, voxel, static_cast<long long>(wrong),
      static_cast<long long>(signed_cells), static_cast<long long>(vdb_wrong),
      static_cast<long long>(vdb_checked));
}

}  // namespace
}  // namespace cedar::test
