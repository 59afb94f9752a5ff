// src/verify/check_mesh_correct.cpp, check_mesh_tight.cpp (issue 13): the independent mesh checks
// find no violation in the CDRs to_cdr makes of closed and thickened meshes, and find the
// corruptions planted in them (a flipped sign, a value raised above what the mesh allows, a +1
// on a tight cell, a −1 that leaves a cell loose), with the tightness verdicts confirmed by the
// exact oracle (tests/oracles/mesh_oracle.hpp) and the same reports for 1 and 2 threads.

#include <gtest/gtest.h>

#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "oracles/mesh_oracle.hpp"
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

using oracle::Q;

// d(c, S) < r, or ≥ r, exactly (r a double, exact as a rational).
bool closer_than(const oracle::ExactMesh& exact, const Frame<3>& f, const Index<3>& p, double r) {
  const oracle::QPoint c = exact_centre(f, p);
  return !exact.distance2_at_least(c, approx(c), Q(r) * Q(r), r);
}

void expect_same_report(const PropertyReport& a, const PropertyReport& b) {
  EXPECT_EQ(a.checked, b.checked);
  EXPECT_EQ(a.violated, b.violated);
  EXPECT_EQ(a.undecided, b.undecided);
  EXPECT_EQ(a.lost_steps, b.lost_steps);
  EXPECT_EQ(a.note, b.note);
  ASSERT_EQ(a.worst.size(), b.worst.size());
  for (std::size_t k = 0; k < a.worst.size(); ++k) {
    EXPECT_EQ(a.worst[k].index, b.worst[k].index);
    EXPECT_EQ(a.worst[k].value, b.worst[k].value);
    EXPECT_EQ(a.worst[k].slack, b.worst[k].slack);
  }
}

// Tightness against a closed mesh, cell by cell against the exact oracle: every cell the check
// calls tight is tight (d < γ(|u| + ½)) and every cell it calls loose is loose, for the cells it
// lists; the counts are bounded by the oracle's. Then two planted errors on cells the oracle
// shows tight with a margin: a +1 (a claim the mesh contradicts: correctness finds exactly it)
// and a −1 (a value one step lower than the mesh allows: tightness finds exactly it, 1 step).
TEST(CheckMeshTight, VerdictsAgreeWithTheExactOracleAndPlantedErrorsAreFound) {
  auto rng = rng_for(1307);
  SCOPED_TRACE(seed_note());
  const Mesh<3> mesh = icosphere(2, 1.0, {0, 0, 0}, 0.15, &rng);
  const Quant q = Quant::from_delta(0.3, 6);
  const Frame<3> frame = frame_for(mesh, 0.1, 0.3);
  Cdr<3> cdr = to_cdr(mesh, frame, q);
  const oracle::ExactMesh exact(soup(mesh));
  const PropertyReport tight = check_tight(cdr, mesh);
  // The oracle's counts over the band cells (|u| < m).
  std::int64_t band = 0, oracle_tight = 0, oracle_loose = 0;
  for (std::int64_t z = 0; z < frame.size[2]; ++z)
    for (std::int64_t y = 0; y < frame.size[1]; ++y)
      for (std::int64_t x = 0; x < frame.size[0]; ++x) {
        const Index<3> p{x, y, z};
        const std::int32_t u = cdr.value(p), a = u < 0 ? -u : u;
        if (a == q.m) continue;
        ++band;
        const double next = q.gamma * (a + 0.5);  // the test's own γ(|u| + ½), to 1 ulp
        if (closer_than(exact, frame, p, next * (1 - 1e-12))) ++oracle_tight;
        if (!closer_than(exact, frame, p, next * (1 + 1e-12))) ++oracle_loose;
      }
  EXPECT_EQ(tight.checked, band);
  EXPECT_LE(tight.lost_steps.count(0) ? tight.lost_steps.at(0) : 0, oracle_tight);
  EXPECT_LE(tight.violated, oracle_loose);
  EXPECT_GT(tight.lost_steps.count(0) ? tight.lost_steps.at(0) : 0, band / 2)
      << "the check decides most cells";
  for (const CellReport& c : tight.worst) {
    const Index<3> p{c.index[0], c.index[1], c.index[2]};
    const std::int32_t a = c.value < 0 ? -c.value : c.value;
    EXPECT_FALSE(closer_than(exact, frame, p, q.gamma * (a + 0.5) * (1 - 1e-12)))
        << "cell (" << p[0] << ", " << p[1] << ", " << p[2] << ") called loose is tight";
  }
  const PropertyReport correct = check_correct(cdr, mesh);
  ASSERT_EQ(correct.violated, 0);
  // Two cells of a line through the ball with 2 ≤ |u| ≤ m − 2, tight with a margin of 0.05 γ
  // and at least 0.05 γ above rad(u).
  std::vector<Index<3>> chosen;
  for (std::int64_t x = 0; x < frame.size[0] && chosen.size() < 2; ++x) {
    const Index<3> p{x, frame.size[1] / 2 + 1, frame.size[2] / 2};
    const std::int32_t u = cdr.value(p), a = u < 0 ? -u : u;
    if (a < 2 || a > q.m - 2) continue;
    if (closer_than(exact, frame, p, q.gamma * (a + 0.45)) &&
        !closer_than(exact, frame, p, q.gamma * (a - 0.45)))
      chosen.push_back(p);
  }
  ASSERT_EQ(chosen.size(), 2u);
  const std::int32_t u0 = cdr.value(chosen[0]), u1 = cdr.value(chosen[1]);
  cdr.grid.set(chosen[0], u0 > 0 ? u0 + 1 : u0 - 1);  // one step more than the mesh allows
  cdr.grid.set(chosen[1], u1 > 0 ? u1 - 1 : u1 + 1);  // one step less
  const PropertyReport bad = check_correct(cdr, mesh);
  EXPECT_EQ(bad.violated, 1);
  ASSERT_EQ(bad.worst.size(), 1u);
  EXPECT_EQ(bad.worst[0].index,
            (std::vector<std::int64_t>{chosen[0][0], chosen[0][1], chosen[0][2]}));
  const PropertyReport loose = check_tight(cdr, mesh);
  EXPECT_EQ(loose.violated, tight.violated + 1);
  const auto steps = [](const PropertyReport& r, std::int64_t k) {
    return r.lost_steps.count(k) ? r.lost_steps.at(k) : 0;
  };
  EXPECT_EQ(steps(loose, 1), steps(tight, 1) + 1);
  bool listed = false;
  for (const CellReport& c : loose.worst)
    listed =
        listed || c.index == std::vector<std::int64_t>{chosen[1][0], chosen[1][1], chosen[1][2]};
  EXPECT_TRUE(listed || loose.worst.size() == PropertyReport::kWorst);
}

// Parallel checks: 1 and 2 threads give the same reports (counts, histogram, worst cells), on an
// image with planted errors so that the worst lists are not empty, closed and thickened.
TEST(CheckMeshCorrect, OneAndTwoThreadsGiveTheSameReports) {
  auto rng = rng_for(1309);
  SCOPED_TRACE(seed_note());
  const Mesh<3> mesh = icosphere(2, 1.0, {0, 0, 0}, 0.2, &rng);
  const Quant q = Quant::from_delta(0.3, 8);
  const Frame<3> frame = frame_for(mesh, 0.1, 0.3);
  Cdr<3> cdr = to_cdr(mesh, frame, q);
  std::uniform_int_distribution<std::int64_t> pick(0, frame.size[0] - 1);
  for (int k = 0; k < 40; ++k) {
    const Index<3> p{pick(rng), pick(rng) % frame.size[1], pick(rng) % frame.size[2]};
    const std::int32_t u = cdr.value(p);
    if (u != q.m && u != -q.m) cdr.grid.set(p, k % 2 ? -u : u / 2);
  }
  const MeshSolid thick{0.2};
  const Frame<3> f2 = frame_for(mesh, 0.1, 0.3, thick);
  const Cdr<3> thickened = to_cdr(mesh, f2, q, {}, thick);
  for (int threads : {2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    CheckOptions one, many;
    one.exec.threads = 1;
    many.exec.threads = threads;
    expect_same_report(check_correct(cdr, mesh, {}, one), check_correct(cdr, mesh, {}, many));
    expect_same_report(check_tight(cdr, mesh, {}, one), check_tight(cdr, mesh, {}, many));
    expect_same_report(check_correct(thickened, mesh, thick, one),
                       check_correct(thickened, mesh, thick, many));
    expect_same_report(check_tight(thickened, mesh, thick, one),
                       check_tight(thickened, mesh, thick, many));
  }
  EXPECT_GT(check_correct(cdr, mesh).violated, 0) << "the planted errors";
}

// Interior over-claims: every interior band cell with −m/2 < u < 0 (depth below γ(m/2 + ½))
// raised to −m claims a depth of γ(m − ½): each one is a violation, whichever bucket its nearest
// triangle lies in (the check once looked for an interior claim's triangles in the centre's own
// buckets only, and passed such a cell when its bucket held none).
TEST(CheckMeshCorrect, EveryInteriorOverClaimIsFound) {
  const Mesh<3> mesh = icosphere(2, 1.0, {0.01, -0.02, 0.03});
  const Quant q = Quant::from_delta(0.3, 8);
  const Frame<3> frame = frame_for(mesh, 0.075, 0.3);
  Cdr<3> cdr = to_cdr(mesh, frame, q);
  std::int64_t planted = 0;
  for (std::int64_t z = 0; z < frame.size[2]; ++z)
    for (std::int64_t y = 0; y < frame.size[1]; ++y)
      for (std::int64_t x = 0; x < frame.size[0]; ++x) {
        const Index<3> p{x, y, z};
        const std::int32_t u = cdr.value(p);
        if (u < 0 && u > -q.m / 2) {
          cdr.grid.set(p, -q.m);
          ++planted;
        }
      }
  ASSERT_GT(planted, 1000);
  EXPECT_EQ(check_correct(cdr, mesh).violated, planted);
}

}  // namespace
}  // namespace cedar::test
