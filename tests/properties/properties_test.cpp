// SPEC §5: the property checks. Each is shown to fail when it must on hand-made images (a
// flipped sign, an inflated value, an interior ball overlapping an exterior ball, an over-claimed
// surround), to pass on the conversions' outputs, and consistency is shown equivalent to
// "correct for the closure of int(K)" (the union of the negative cells' balls) on random images.

#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "cedar/properties.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
Cdr<n> blank(const Index<n>& size, double sigma, const Quant& q, std::int32_t surround) {
  Cdr<n> c;
  c.frame = Frame<n>::make(sigma, Vec<n>{}, size);
  c.quant = q;
  c.surround = surround;
  c.grid = Grid<n>(size, Grid<n>::width_for(q.m), surround);
  return c;
}

// Issue 18, item 1: check_correct and check_tight evaluate the shape on a path of their own
// (src/verify), so they are tested here against the independent oracle (tests/oracles, exact
// distances in MPFR) on one-step mutations of to_cdr's output, for exact primitives. Three images
// are made from each CDR, changing only band cells (0 < |u| < m) whose verdict the oracle gives
// with a margin of γ/4 (the cells inside the margin are left alone, away from rounding):
//   * larger: one step more where the oracle says the larger claim is false — check_correct must
//     report exactly these cells violated — or still holds (not reported);
//   * flipped: every band cell's sign flipped — every one violated (an exact shape bounds the
//     distance from both sides);
//   * smaller: one step less where the oracle says the distance exceeds the original claim by
//     γ/4 — check_tight must report exactly these cells loose, and check_correct none violated.
// The counts must match, and every worst cell a report lists must be one of the changed cells.
// The seed is printed on failure.
template <int n>
void expect_reported(const PropertyReport& r, const std::set<std::vector<std::int64_t>>& changed,
                     std::int64_t expected, const char* what) {
  EXPECT_EQ(r.violated, expected) << what;
  for (const CellReport& c : r.worst)
    EXPECT_TRUE(changed.count(c.index)) << what << ": a cell that was not changed is reported";
}

template <int n>
void one_step_mutations(std::mt19937_64& rng, int scenes, double sigma) {
  const auto kinds = image_kinds(n);
  for (int s = 0; s < scenes; ++s) {
    const nlohmann::json scene = oracle::random_primitive_scene(
        n, kinds[static_cast<std::size_t>(s) % kinds.size()], rng, true, false);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    ASSERT_TRUE(shape.exact());
    const Quant q = Quant::from_delta(2 * sigma, s % 2 ? 6 : 4);
    const Frame<n> frame = frame_for<n>(shape, sigma, 3 * sigma);
    ASSERT_TRUE(check_exact_centres<n>(frame, 0));
    const Cdr<n> good = to_cdr<n>(shape, frame, q);
    ASSERT_TRUE(check_correct<n>(good, shape).ok());
    ASSERT_EQ(check_tight<n>(good, shape).violated, 0);
    const oracle::Oracle exact(scene["shape"], n);
    Cdr<n> larger = good, flipped = good, smaller = good;
    std::set<std::vector<std::int64_t>> grown, turned, shrunk;
    std::int64_t false_claims = 0, true_claims = 0;
    for_each_cell<n>(frame, 0, [&](const Index<n>& p) {
      const std::int32_t u = good.value(p);
      if (u == 0 || u == q.m || u == -q.m) return;
      const oracle::Bracket d = exact.exact_distance(as_vector<n>(frame.centre_point(p)));
      const double far = u > 0 ? d.hi : -d.lo, near = u > 0 ? d.lo : -d.hi;  // |d| bounds
      const std::int32_t a = u > 0 ? u : -u, sign = u > 0 ? 1 : -1;
      const std::vector<std::int64_t> at(p.c.begin(), p.c.end());
      if (far < q.rad(a + 1).lo - q.gamma / 4) {
        larger.grid.set(p, sign * (a + 1));
        grown.insert(at);
        ++false_claims;
      } else if (near >= q.rad(a + 1).hi) {
        larger.grid.set(p, sign * (a + 1));
        ++true_claims;
      }
      flipped.grid.set(p, -u);
      turned.insert(at);
      if (a > 1 && near >= q.rad(a).hi + q.gamma / 4) {
        smaller.grid.set(p, sign * (a - 1));
        shrunk.insert(at);
      }
    });
    // The images changed cells of each kind (a scene whose band gave none would prove nothing).
    ASSERT_GT(false_claims, 0);
    ASSERT_GT(turned.size(), 0u);
    ASSERT_GT(shrunk.size(), 0u);
    expect_reported<n>(check_correct<n>(larger, shape), grown, false_claims, "one step larger");
    expect_reported<n>(check_correct<n>(flipped, shape), turned,
                       static_cast<std::int64_t>(turned.size()), "sign flipped");
    const PropertyReport loose = check_tight<n>(smaller, shape);
    expect_reported<n>(loose, shrunk, static_cast<std::int64_t>(shrunk.size()), "one step smaller");
    EXPECT_EQ(loose.lost_steps.count(1) ? loose.lost_steps.at(1) : 0,
              static_cast<std::int64_t>(shrunk.size()));
    EXPECT_EQ(check_correct<n>(smaller, shape).violated, 0) << "a smaller claim holds";
    (void)true_claims;
  }
}

TEST(Properties, CheckCorrectAndTightAgreeWithTheOracleOnOneStepMutations2D) {
  auto rng = rng_for(181);
  SCOPED_TRACE(seed_note());
  one_step_mutations<2>(rng, static_cast<int>(cases(10, 50)), 0.5);
}

TEST(Properties, CheckCorrectAndTightAgreeWithTheOracleOnOneStepMutations3D) {
  auto rng = rng_for(183);
  SCOPED_TRACE(seed_note());
  one_step_mutations<3>(rng, static_cast<int>(cases(7, 35)), 0.5);
}

// Issue 18, item 5: the reports do not depend on the thread count (1, 2, 3 and 7 threads).
TEST(Properties, ReportsAreTheSameForAnyThreadCount) {
  auto rng = rng_for(185);
  SCOPED_TRACE(seed_note());
  const nlohmann::json scene = rasterizable_csg_scene<3>(rng);
  SCOPED_TRACE(scene.dump());
  const Shape<3> shape = shape_of<3>(scene);
  Cdr<3> cdr = to_cdr<3>(shape, frame_for<3>(shape, 0.25, 1.0), Quant::from_delta(0.5, 8));
  // Some violations too, so that the worst-cell lists are not empty: flip every 97th band cell.
  std::int64_t k = 0;
  for_each_cell<3>(cdr.frame, 0, [&](const Index<3>& p) {
    const std::int32_t u = cdr.value(p);
    if (u != 0 && u != cdr.quant.m && u != -cdr.quant.m && k++ % 97 == 0) cdr.grid.set(p, -u);
  });
  const auto run = [&](int threads) {
    CheckOptions o;
    o.exec.threads = threads;
    return std::vector<PropertyReport>{check_correct<3>(cdr, shape, o),
                                       check_tight<3>(cdr, shape, o), check_consistent<3>(cdr, o),
                                       check_maximal<3>(cdr, o)};
  };
  const std::vector<PropertyReport> one = run(1);
  ASSERT_GT(one[0].violated, 0);
  for (const int threads : {2, 3, 7}) {
    const std::vector<PropertyReport> other = run(threads);
    for (std::size_t i = 0; i < one.size(); ++i) {
      SCOPED_TRACE("report " + std::to_string(i) + ", " + std::to_string(threads) + " threads");
      EXPECT_EQ(one[i].checked, other[i].checked);
      EXPECT_EQ(one[i].violated, other[i].violated);
      EXPECT_EQ(one[i].undecided, other[i].undecided);
      EXPECT_EQ(one[i].improvable, other[i].improvable);
      EXPECT_EQ(one[i].lost_steps, other[i].lost_steps);
      EXPECT_EQ(one[i].mean_slack, other[i].mean_slack);
      ASSERT_EQ(one[i].worst.size(), other[i].worst.size());
      for (std::size_t w = 0; w < one[i].worst.size(); ++w) {
        EXPECT_EQ(one[i].worst[w].index, other[i].worst[w].index);
        EXPECT_EQ(one[i].worst[w].value, other[i].worst[w].value);
      }
    }
  }
}

TEST(Properties, ConversionOutputsAreConsistentCorrectAndTight) {
  auto rng = rng_for(1);
  SCOPED_TRACE(seed_note());
  for (int s = 0; s < 8; ++s) {
    const nlohmann::json scene = oracle::random_primitive_scene(
        3, image_kinds(3)[static_cast<std::size_t>(s) % 6], rng, true, false);
    const Shape<3> shape = shape_of<3>(scene);
    const double sigma = 0.5;
    const Quant q = Quant::from_delta(2 * sigma, s % 2 ? 8 : 4);
    const Cdr<3> cdr = to_cdr<3>(shape, frame_for<3>(shape, sigma, 3 * sigma), q);
    SCOPED_TRACE(scene.dump());
    const PropertyReport consistent = check_consistent<3>(cdr),
                         correct = check_correct<3>(cdr, shape), tight = check_tight<3>(cdr, shape);
    EXPECT_TRUE(consistent.ok()) << consistent.violated << " violated, " << consistent.undecided
                                 << " undecided";
    EXPECT_TRUE(correct.ok()) << correct.violated << " violated, " << correct.undecided
                              << " undecided " << correct.note;
    EXPECT_EQ(tight.violated, 0);
    EXPECT_GT(consistent.checked, 0);
    EXPECT_GT(tight.lost_steps.at(0), 0);
  }
  // CSG scenes: consistent and correct; tightness cannot be decided for a weak shape.
  for (int s = 0; s < 6; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<2>(rng);
    const Shape<2> shape = shape_of<2>(scene);
    const Cdr<2> cdr = to_cdr<2>(shape, frame_for<2>(shape, 0.25, 1.0), Quant::from_delta(0.5, 8));
    SCOPED_TRACE(scene.dump());
    EXPECT_TRUE(check_consistent<2>(cdr).ok());
    EXPECT_EQ(check_correct<2>(cdr, shape).violated, 0);
    if (!shape.exact()) {
      const PropertyReport tight = check_tight<2>(cdr, shape);
      EXPECT_EQ(tight.violated, 0);
      EXPECT_EQ(tight.undecided, tight.checked);
      EXPECT_FALSE(tight.note.empty());
    }
  }
}

// The disk of the seed at σ = 1, δ = 2, m = 127 [Fig 6.4], broken by hand.
class Broken : public ::testing::Test {
 protected:
  Shape<2> disk = parse_scene_as<2>(kDiskScene, "disk").shape;
  Quant q = Quant::from_delta(2.0, 8);
  Cdr<2> good = to_cdr<2>(disk, frame_covering<2>(Box<2>{{{0, 0}}, {{16, 16}}}, 1.0), q);
  Index<2> near_boundary{{3, 8}};  // centre (3.5, 8.5): 0.52 outside the circle... or inside
};

TEST_F(Broken, TheGoodImagePasses) {
  EXPECT_TRUE(check_consistent<2>(good).ok());
  EXPECT_TRUE(check_correct<2>(good, disk).ok());
  EXPECT_EQ(check_tight<2>(good, disk).violated, 0);
  EXPECT_NE(good.value(near_boundary), 0);
}

TEST_F(Broken, AFlippedSignFailsCorrectnessAndConsistency) {
  Cdr<2> bad = good;
  bad.grid.set(near_boundary, -good.value(near_boundary));
  const PropertyReport correct = check_correct<2>(bad, disk);
  EXPECT_EQ(correct.violated, 1);
  ASSERT_FALSE(correct.worst.empty());
  EXPECT_EQ(correct.worst[0].index, (std::vector<std::int64_t>{3, 8}));
  EXPECT_LT(correct.worst[0].slack, 0);
  EXPECT_GT(check_consistent<2>(bad).violated, 0);
}

TEST_F(Broken, AnInflatedValueFailsCorrectnessAndTightnessIsFine) {
  Cdr<2> bad = good;
  const std::int32_t u = good.value(near_boundary);
  bad.grid.set(near_boundary, u > 0 ? std::min(u + 40, q.m) : std::max(u - 40, -q.m));
  const PropertyReport correct = check_correct<2>(bad, disk);
  EXPECT_EQ(correct.violated, 1);
  EXPECT_NE(correct.worst.at(0).what.find("closer to the boundary"), std::string::npos);
  EXPECT_GT(check_consistent<2>(bad).violated, 0);
}

TEST_F(Broken, DeflatedValuesAreLooseButCorrect) {
  Cdr<2> loose = good;
  const std::int32_t u = good.value(near_boundary);
  loose.grid.set(near_boundary, u / 2);
  EXPECT_TRUE(check_correct<2>(loose, disk).ok());
  EXPECT_TRUE(check_consistent<2>(loose).ok());
  const PropertyReport tight = check_tight<2>(loose, disk);
  EXPECT_EQ(tight.violated, 1);
  EXPECT_EQ(tight.worst.at(0).index, (std::vector<std::int64_t>{3, 8}));
  EXPECT_GE(check_maximal<2>(loose).improvable, 1);
}

TEST_F(Broken, OverlappingInteriorAndExteriorBallsAreInconsistent) {
  // Two adjacent cells, 1 apart: −100 and +100 claim balls of radius ≈ 1.57 each.
  Cdr<2> bad = blank<2>(Index<2>{{16, 16}}, 1.0, q, q.m);
  bad.grid.set(Index<2>{{8, 8}}, -100);
  bad.grid.set(Index<2>{{9, 8}}, 100);
  const PropertyReport r = check_consistent<2>(bad);
  EXPECT_GE(r.violated, 1);
  ASSERT_FALSE(r.worst.empty());
  EXPECT_EQ(r.worst[0].value, -100);
  // Just far enough apart: σ = 1 ≥ rad(a) + rad(b) = γ(a + b − 1) with a + b − 1 ≤ 63.5.
  Cdr<2> ok = blank<2>(Index<2>{{16, 16}}, 1.0, q, q.m);
  ok.grid.set(Index<2>{{8, 8}}, -32);
  ok.grid.set(Index<2>{{9, 8}}, 31);  // 32 + 31 − 1 = 62 ≤ 63.5
  // Every other cell is +m (the fill): the −32 cell's ball overlaps those too unless it is small
  // enough: rad(−32) + rad(127) = γ·158 > 1·63.5·… so also surround the pair with zeros.
  for (std::int64_t y = 4; y < 13; ++y)
    for (std::int64_t x = 4; x < 13; ++x)
      if (!(y == 8 && (x == 8 || x == 9))) ok.grid.set(Index<2>{{x, y}}, 0);
  EXPECT_TRUE(check_consistent<2>(ok).ok());
}

TEST_F(Broken, AnOverClaimedSurroundIsCaught) {
  // The surround claims "outside, far" but the disk reaches the border's neighbourhood.
  const auto big = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"ball": {"center": [8, 8], "radius": 7.5}}})", "big");
  Cdr<2> bad = good;  // values of the small disk, surround +m
  const PropertyReport correct = check_correct<2>(bad, big.shape);
  EXPECT_GE(correct.undecided + correct.violated, 1);
  // Intrinsically: a negative cell at the border next to a +m surround cell.
  Cdr<2> edge = blank<2>(Index<2>{{16, 16}}, 1.0, q, q.m);
  for (std::int64_t y = 0; y < 16; ++y)
    for (std::int64_t x = 0; x < 16; ++x) edge.grid.set(Index<2>{{x, y}}, 0);
  edge.grid.set(Index<2>{{0, 5}}, -20);
  const PropertyReport r = check_consistent<2>(edge);
  EXPECT_EQ(r.violated, 1);
  EXPECT_NE(r.worst.at(0).what.find("(-1, 5)"), std::string::npos) << r.worst.at(0).what;
  // And a negative surround against a positive border cell.
  Cdr<2> inside = blank<2>(Index<2>{{16, 16}}, 1.0, q, -q.m);
  for (std::int64_t y = 0; y < 16; ++y)
    for (std::int64_t x = 0; x < 16; ++x) inside.grid.set(Index<2>{{x, y}}, 0);
  inside.grid.set(Index<2>{{15, 7}}, 20);
  EXPECT_EQ(check_consistent<2>(inside).violated, 1);
}

// SPEC §5.1: K is consistent ⇔ K is correct for A = cl(int K), the union of the closed balls of
// its negative cells — checked with check_correct against that union built as a shape.
TEST(Properties, ConsistentIffCorrectForTheClosureOfItsInterior) {
  auto rng = rng_for(2);
  SCOPED_TRACE(seed_note());
  int consistent_seen = 0, inconsistent_seen = 0;
  for (int round = 0; round < 300; ++round) {
    const Quant q = Quant::make(0.25, 6 + static_cast<std::int64_t>(rng() % 6), 5);
    // Random values in a 7 × 6 window, framed by zeros wide enough (w ≥ 2·rad(m)/σ) that no
    // claim reaches the +m surround, whose single claim check_correct decides from the bounds.
    const std::int64_t w = 7;
    Cdr<2> k = blank<2>(Index<2>{{7 + 2 * w, 6 + 2 * w}}, 1.0, q, q.m);
    for (std::int64_t y = 0; y < 6 + 2 * w; ++y)
      for (std::int64_t x = 0; x < 7 + 2 * w; ++x) k.grid.set(Index<2>{{x, y}}, 0);
    std::vector<Shape<2>> balls;
    for (std::int64_t y = w; y < w + 6; ++y) {
      for (std::int64_t x = w; x < w + 7; ++x) {
        // Mostly small values so that both outcomes occur.
        const int r = static_cast<int>(rng() % 10);
        const std::int32_t u = r < 5   ? 0
                               : r < 6 ? -static_cast<std::int32_t>(1 + rng() % 3)
                                       : static_cast<std::int32_t>(1 + rng() % 3);
        k.grid.set(Index<2>{{x, y}}, u);
        if (u < 0) {
          const Vec<2> c = k.frame.centre_point(Index<2>{{x, y}});
          balls.push_back(ball<2>(IBox<2>{{c[0], c[1]}}, q.rad(u)));  // rad(u) is an interval
        }
      }
    }
    if (balls.empty()) continue;
    const PropertyReport consistent = check_consistent<2>(k);
    const PropertyReport correct = check_correct<2>(k, unite<2>(balls));
    ASSERT_EQ(consistent.undecided, 0);
    ASSERT_EQ(correct.undecided, 0) << correct.note;
    const bool is_consistent = consistent.violated == 0;
    const bool is_correct = correct.violated == 0;
    ASSERT_EQ(is_consistent, is_correct)
        << "round " << round << ": consistent " << consistent.violated << " violated; correct "
        << correct.violated << " violated";
    (is_consistent ? consistent_seen : inconsistent_seen)++;
  }
  EXPECT_GT(consistent_seen, 20);
  EXPECT_GT(inconsistent_seen, 20);
}

// Growing every improvable cell until none is left gives a maximal, still consistent image.
TEST(Properties, GreedyGrowthReachesAMaximalConsistentImage) {
  const Shape<2> disk = parse_scene_as<2>(kDiskScene, "disk").shape;
  const Quant q = Quant::from_delta(2.0, 5);
  Cdr<2> k = to_cdr<2>(disk, frame_covering<2>(Box<2>{{{0, 0}}, {{16, 16}}}, 1.0), q);
  PropertyReport r = check_maximal<2>(k);
  EXPECT_GT(r.improvable, 0);
  EXPECT_GT(r.mean_slack, 0.0);
  for (int round = 0; round < 200 && r.improvable > 0; ++round) {
    const CellReport& c = r.worst.front();  // the cell with the most slack
    const Index<2> p{{c.index[0], c.index[1]}};
    const std::int32_t u = k.value(p);
    k.grid.set(p, u > 0 ? u + 1 : u < 0 ? u - 1 : (c.slack > 0 ? 1 : -1));
    ASSERT_TRUE(check_consistent<2>(k).ok())
        << "growing cell (" << p[0] << ", " << p[1] << ") broke consistency";
    r = check_maximal<2>(k);
  }
  EXPECT_EQ(r.improvable, 0);
}

}  // namespace
}  // namespace cedar::test
