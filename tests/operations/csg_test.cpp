// Issue 15, docs/operations.md "CSG": union = min, intersection = max, complement = −u,
// difference = max(a, −b) on images. Checked against independent oracles: the union (etc.) of two
// CDRs of random scenes is correct for the scene union(A, B) by the brute-force boundary refuter of
// tests/oracles/ (0 violations), on one frame and on different frames (resampled onto their
// lattice hull), where it is compared with to_cdr(union(A, B)) (fraction of equal cells, mean
// loss in γ). On one frame the image rule equals the shape rule quantised (quantisation is
// monotone), byte for byte, for CDRs, TIRs and BIRs. Algebra on the bytes: commutative,
// associative, complement an involution, difference = intersection with the complement.

#include <gtest/gtest.h>

#include <cstring>
#include <iostream>

#include "cedar/error.hpp"
#include "cedar/operations.hpp"
#include "cedar/properties.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

using nlohmann::json;

// Cell sizes: 2-D 0.25, 3-D 0.5 (the random primitives span up to 15 mm; the brute-force refuter
// samples the boundary at half a cell).
template <int n>
constexpr double kSigma = n == 2 ? 0.25 : 0.5;

json scene_of(int n, const json& shape) {
  return json{{"dimension", n}, {"shape", shape}};
}

/// Two random primitives near the domain's centre (so that they often overlap).
json random_operand(int n, std::mt19937_64& rng) {
  const std::vector<std::string> kinds = image_kinds(n);
  const std::string kind =
      kinds[std::uniform_int_distribution<std::size_t>(0, kinds.size() - 1)(rng)];
  return oracle::random_primitive_scene(n, kind, rng, true, false)["shape"];
}

template <int n>
struct Pair {
  json a, b;
  Shape<n> sa, sb;
  Frame<n> frame;  // covering both
  Quant quant;
};

template <int n>
Pair<n> random_pair(std::mt19937_64& rng) {
  const json a = random_operand(n, rng);
  const json b = random_operand(n, rng);
  const Shape<n> sa = shape_of<n>(scene_of(n, a)), sb = shape_of<n>(scene_of(n, b));
  const Quant q = Quant::from_delta(2 * kSigma<n>, 8);
  const Frame<n> f =
      cedar::frame_for<n>(Scene<n>{sa | sb, std::nullopt, {}, {}}, kSigma<n>, q.delta());
  return Pair<n>{a, b, sa, sb, f, q};
}

template <int n>
void check_weak(const Cdr<n>& image, const json& shape, const std::string& what) {
  const oracle::Oracle exact(shape, n);
  const oracle::BoundarySampler sampler = sampler_for<n>(exact, image.frame, 1.0, kSigma<n> / 2);
  const CheckReport r = check_cdr_weak<n>(image.frame, image.quant, values_of<n>(image), sampler);
  EXPECT_EQ(r.violated, 0u) << what << ": " << r.first << " " << seed_note();
  EXPECT_EQ(check_consistent<n>(image).violated, 0) << what;
}

template <int n>
void one_frame_equals_the_shape_rule() {
  std::mt19937_64 rng = rng_for(1500 + n);
  for (std::size_t k = 0; k < cases(6, 40); ++k) {
    const Pair<n> p = random_pair<n>(rng);
    const std::string what = std::to_string(n) + "-D case " + std::to_string(k) + ": " +
                             p.a.dump() + " and " + p.b.dump() + " " + seed_note();
    const Cdr<n> a = to_cdr<n>(p.sa, p.frame, p.quant), b = to_cdr<n>(p.sb, p.frame, p.quant);
    const Cdr<n> u = unite(a, b), i = intersect(a, b), d = subtract(a, b);
    EXPECT_EQ(u, to_cdr<n>(p.sa | p.sb, p.frame, p.quant)) << what;
    EXPECT_EQ(i, to_cdr<n>(p.sa & p.sb, p.frame, p.quant)) << what;
    EXPECT_EQ(d, to_cdr<n>(p.sa - p.sb, p.frame, p.quant)) << what;
    check_weak<n>(u, json{{"union", {p.a, p.b}}}, "union, " + what);
    check_weak<n>(i, json{{"intersection", {p.a, p.b}}}, "intersection, " + what);
    check_weak<n>(d, json{{"difference", {p.a, p.b}}}, "difference, " + what);
    // TIR and BIR: the same rules on their values.
    EXPECT_EQ(unite(to_tir<n>(p.sa, p.frame), to_tir<n>(p.sb, p.frame)),
              to_tir<n>(p.sa | p.sb, p.frame))
        << what;
    EXPECT_EQ(subtract(to_tir<n>(p.sa, p.frame), to_tir<n>(p.sb, p.frame)),
              to_tir<n>(p.sa - p.sb, p.frame))
        << what;
    EXPECT_EQ(unite(to_bir<n>(p.sa, p.frame), to_bir<n>(p.sb, p.frame)),
              to_bir<n>(p.sa | p.sb, p.frame))
        << what;
    EXPECT_EQ(intersect(to_bir<n>(p.sa, p.frame), to_bir<n>(p.sb, p.frame)),
              to_bir<n>(p.sa & p.sb, p.frame))
        << what;
  }
}

TEST(Csg, OnOneFrameTheImageRuleIsTheShapeRule2D) {
  one_frame_equals_the_shape_rule<2>();
}
TEST(Csg, OnOneFrameTheImageRuleIsTheShapeRule3D) {
  one_frame_equals_the_shape_rule<3>();
}

// Each operand rasterised on its own frame (its own bounding box): the union is resampled onto
// the lattice hull of both domains, is correct for union(A, B), and is compared with the direct
// to_cdr(union(A, B)) on the same frame.
template <int n>
void different_frames_are_resampled() {
  std::mt19937_64 rng = rng_for(1510 + n);
  std::int64_t equal = 0, total = 0;
  double lost = 0;
  for (std::size_t k = 0; k < cases(5, 30); ++k) {
    const Pair<n> p = random_pair<n>(rng);
    const std::string what = std::to_string(n) + "-D case " + std::to_string(k) + ": " +
                             p.a.dump() + " and " + p.b.dump() + " " + seed_note();
    const Cdr<n> a = to_cdr<n>(
        p.sa, cedar::frame_for<n>(Scene<n>{p.sa, std::nullopt, {}, {}}, kSigma<n>, p.quant.delta()),
        p.quant);
    const Cdr<n> b = to_cdr<n>(
        p.sb, cedar::frame_for<n>(Scene<n>{p.sb, std::nullopt, {}, {}}, kSigma<n>, p.quant.delta()),
        p.quant);
    const Operated<Cdr<n>> u = csg<Cdr<n>>(CsgOperation::unite, {a, b});
    EXPECT_EQ(u.image.frame, csg_frame<n>({a.frame, b.frame}));
    check_weak<n>(u.image, json{{"union", {p.a, p.b}}}, "union, " + what);
    const Cdr<n> direct = to_cdr<n>(p.sa | p.sb, u.image.frame, p.quant);
    for_each_cell<n>(u.image.frame, 0, [&](const Index<n>& q) {
      const std::int32_t x = u.image.value(q), y = direct.value(q);
      ++total;
      equal += x == y;
      lost += std::abs(y) - std::abs(x);
    });
  }
  std::cout << "[ csg ] " << n << "-D union of CDRs on different frames (one lattice) vs "
            << "to_cdr(union): fraction equal "
            << static_cast<double>(equal) / static_cast<double>(total) << " of " << total
            << " cells, mean loss " << lost / static_cast<double>(total) << " gamma\n";
  EXPECT_GT(equal, 0);
}

TEST(Csg, DifferentFramesAreResampledOntoTheirLatticeHull2D) {
  different_frames_are_resampled<2>();
}
TEST(Csg, DifferentFramesAreResampledOntoTheirLatticeHull3D) {
  different_frames_are_resampled<3>();
}

// Another cell size for the result (--sigma): still correct.
TEST(Csg, AnotherSigmaIsStillCorrect) {
  std::mt19937_64 rng = rng_for(1520);
  const Pair<2> p = random_pair<2>(rng);
  const Cdr<2> a = to_cdr<2>(p.sa, p.frame, p.quant), b = to_cdr<2>(p.sb, p.frame, p.quant);
  CsgOptions o;
  o.sigma = kSigma<2> / 2;
  const Cdr<2> u = csg<Cdr<2>>(CsgOperation::unite, {a, b}, o).image;
  EXPECT_EQ(u.frame.sigma, kSigma<2> / 2);
  check_weak<2>(u, json{{"union", {p.a, p.b}}}, "sigma/2 " + p.a.dump() + p.b.dump());
  // Against the direct conversion on the new frame: resampling loses tightness, never validity.
  const Cdr<2> direct = to_cdr<2>(p.sa | p.sb, u.frame, p.quant);
  std::int64_t equal = 0, total = 0;
  double lost = 0;
  for_each_cell<2>(u.frame, 0, [&](const Index<2>& q) {
    ++total;
    equal += u.value(q) == direct.value(q);
    lost += std::abs(direct.value(q)) - std::abs(u.value(q));
  });
  std::cout << "[ csg ] 2-D union resampled to sigma/2 vs to_cdr(union) there: fraction equal "
            << static_cast<double>(equal) / static_cast<double>(total) << " of " << total
            << " cells, mean loss " << lost / static_cast<double>(total) << " gamma\n";
}

// --sigma off the input's lattice (docs/operations.md "Another cell size"): certified when
// rad(m) > σ√n/2 (the surround's saturated cells lie in their own balls, so the distance to the
// band certifies the new surround), refused with a message otherwise — on or off the lattice,
// for the new surround would have to be saturated although K certifies nothing at the corners
// of its surround cells.
TEST(Csg, OffLatticeSigmaIsCertifiedWhenTheSaturatedCellsLieInTheirBalls) {
  std::mt19937_64 rng = rng_for(1521);
  for (std::size_t k = 0; k < cases(2, 6); ++k) {
    const Pair<2> p = random_pair<2>(rng);  // δ = 2σ: rad(m) ≈ 2σ > σ√2/2
    const Cdr<2> a = to_cdr<2>(p.sa, p.frame, p.quant), b = to_cdr<2>(p.sb, p.frame, p.quant);
    CsgOptions o;
    o.sigma = kSigma<2> * 0.7071067811865476;  // no ratio a/b with b ≤ 64
    const Cdr<2> u = csg<Cdr<2>>(CsgOperation::unite, {a, b}, o).image;
    EXPECT_EQ(u.frame.sigma, o.sigma);
    check_weak<2>(u, json{{"union", {p.a, p.b}}}, "off-lattice " + p.a.dump() + p.b.dump());
    // δ = 0.4σ < σ√2/2: the surround cannot be saturated on another lattice; refused.
    const Quant thin = Quant::from_delta(0.4 * kSigma<2>, 8);
    const Cdr<2> ta = to_cdr<2>(p.sa, p.frame, thin), tb = to_cdr<2>(p.sb, p.frame, thin);
    for (const double sigma : {o.sigma, kSigma<2> / 2}) {
      CsgOptions t;
      t.sigma = sigma;
      try {
        (void)csg<Cdr<2>>(CsgOperation::unite, {ta, tb}, t);
        ADD_FAILURE() << "sigma " << sigma << " with delta 0.4 sigma was not refused";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("cannot certify the value of the cells outside"),
                  std::string::npos)
            << e.what();
      }
    }
  }
}

template <int n>
void algebra_on_the_bytes() {
  std::mt19937_64 rng = rng_for(1530 + n);
  for (std::size_t k = 0; k < cases(4, 20); ++k) {
    const Pair<n> p = random_pair<n>(rng);
    const json c = random_operand(n, rng);
    const Shape<n> sc = shape_of<n>(scene_of(n, c));
    const Frame<n> f = cedar::frame_for<n>(Scene<n>{p.sa | p.sb | sc, std::nullopt, {}, {}},
                                           kSigma<n>, p.quant.delta());
    const Cdr<n> a = to_cdr<n>(p.sa, f, p.quant), b = to_cdr<n>(p.sb, f, p.quant),
                 z = to_cdr<n>(sc, f, p.quant);
    const std::string what = seed_note() + " case " + std::to_string(k);
    EXPECT_EQ(unite(a, b), unite(b, a)) << what;
    EXPECT_EQ(intersect(a, b), intersect(b, a)) << what;
    EXPECT_EQ(unite(unite(a, b), z), unite(a, unite(b, z))) << what;
    EXPECT_EQ(intersect(intersect(a, b), z), intersect(a, intersect(b, z))) << what;
    EXPECT_EQ(csg<Cdr<n>>(CsgOperation::unite, {a, b, z}).image, unite(unite(a, b), z)) << what;
    EXPECT_EQ(complement(complement(a)), a) << what;
    EXPECT_EQ(subtract(a, b), intersect(a, complement(b))) << what;
    EXPECT_EQ(csg<Cdr<n>>(CsgOperation::subtract, {a, b, z}).image, subtract(a, unite(b, z)))
        << what;
    // De Morgan.
    EXPECT_EQ(complement(unite(a, b)), intersect(complement(a), complement(b))) << what;
    const Tir<n> ta = to_tir<n>(p.sa, f);
    EXPECT_EQ(complement(complement(ta)), ta) << what;
    const Bir<n> ba = to_bir<n>(p.sa, f);
    EXPECT_EQ(complement(complement(ba)), ba) << what;
  }
}

TEST(Csg, AlgebraOnTheBytes2D) {
  algebra_on_the_bytes<2>();
}
TEST(Csg, AlgebraOnTheBytes3D) {
  algebra_on_the_bytes<3>();
}

TEST(Csg, StatsCountChangedAndUncertifiedCells) {
  std::mt19937_64 rng = rng_for(1540);
  const Pair<2> p = random_pair<2>(rng);
  const Cdr<2> a = to_cdr<2>(p.sa, p.frame, p.quant), b = to_cdr<2>(p.sb, p.frame, p.quant);
  const Operated<Cdr<2>> u = csg<Cdr<2>>(CsgOperation::unite, {a, b});
  std::int64_t changed = 0, zeros = 0;
  for_each_cell<2>(u.image.frame, 0, [&](const Index<2>& q) {
    changed += u.image.value(q) != a.value(q);
    zeros += u.image.value(q) == 0;
  });
  EXPECT_EQ(u.stats.cells, u.image.frame.cell_count());
  EXPECT_EQ(u.stats.cells_changed, changed);
  EXPECT_EQ(u.stats.cells_uncertified, zeros);
  const Operated<Cdr<2>> c = complement_with_stats<Cdr<2>>(a);
  std::int64_t nonzero = 0;
  for_each_cell<2>(a.frame, 0, [&](const Index<2>& q) { nonzero += a.value(q) != 0; });
  EXPECT_EQ(c.stats.cells_changed, nonzero);
}

TEST(Csg, RefusesWhatItCannotCombine) {
  std::mt19937_64 rng = rng_for(1550);
  const Pair<2> p = random_pair<2>(rng);
  const Cdr<2> a = to_cdr<2>(p.sa, p.frame, p.quant);
  EXPECT_THROW(csg<Cdr<2>>(CsgOperation::unite, {a}), Error);
  const Frame<2> other = grown_frame<2>(p.frame, 1);
  EXPECT_THROW(unite(to_tir<2>(p.sa, p.frame), to_tir<2>(p.sb, other)), Error);
  EXPECT_THROW(unite(to_bir<2>(p.sa, p.frame), to_bir<2>(p.sb, other)), Error);
}

// The one vocabulary: the shape builders' new names are the old ones.
TEST(Csg, ShapeAliases) {
  std::mt19937_64 rng = rng_for(1560);
  const Pair<2> p = random_pair<2>(rng);
  EXPECT_EQ(to_cdr<2>(intersect<2>({p.sa, p.sb}), p.frame, p.quant),
            to_cdr<2>(intersection<2>({p.sa, p.sb}), p.frame, p.quant));
  EXPECT_EQ(to_cdr<2>(subtract<2>(p.sa, {p.sb}), p.frame, p.quant),
            to_cdr<2>(difference<2>(p.sa, {p.sb}), p.frame, p.quant));
}

// ---- the stored-form combination (src/operations/combine.hpp) against the cell-wise rule ----
// Random CDRs built tile by tile (uniform chunks of ±m, uniform tiles, dense tiles of random
// values, of ±m only, or of one value), of every value width, on frames whose edge tiles and
// chunks are partial; b sometimes stored wider than its m needs (the cell-by-cell path). Every
// result is checked cell by cell against the rule applied to the inputs' values, surround
// included, and its tiles against the canonical encoding (set_values) of those values.

/// f(p) for every 0 ≤ p < hi, axis 0 fastest.
template <int n, class F>
void each_index(const Index<n>& hi, F&& f) {
  std::int64_t count = 1;
  for (int i = 0; i < n; ++i) count *= hi[i];
  for (std::int64_t k = 0; k < count; ++k) {
    Index<n> p;
    std::int64_t rest = k;
    for (int i = 0; i < n; ++i) {
      p[i] = rest % hi[i];
      rest /= hi[i];
    }
    f(p);
  }
}

template <int n>
Cdr<n> random_image(std::mt19937_64& rng, const Frame<n>& frame, const Quant& q, int width,
                    std::int32_t surround) {
  using G = Grid<n>;
  Cdr<n> k;
  k.frame = frame;
  k.quant = q;
  k.surround = surround;
  k.grid = G(frame.size, width, surround);
  const auto value = [&] {
    switch (rng() % 4) {
      case 0:
        return -q.m;
      case 1:
        return q.m;
      default:
        return static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(2 * q.m + 1)) - q.m;
    }
  };
  const Index<n> chunks = k.grid.chunk_counts(), tiles = k.grid.tile_counts();
  each_index<n>(chunks, [&](const Index<n>& c) {
    if (rng() % 3 == 0) {
      k.grid.set_chunk(c, k.grid.chunk_builder(rng() % 2 ? q.m : -q.m));
      return;
    }
    auto b = k.grid.chunk_builder(surround);
    std::vector<std::int32_t> v(static_cast<std::size_t>(G::kTileCells));
    std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
    for (int t = 0; t < G::kTilesPerChunk; ++t) {
      bool inside = true;
      for (int i = 0; i < n; ++i) inside = inside && c[i] * 8 + ((t >> (3 * i)) & 7) < tiles[i];
      if (!inside) continue;
      const std::uint64_t kind = rng() % 6;
      if (kind <= 1) {
        b.set_uniform(t, kind == 0 ? (rng() % 2 ? q.m : -q.m) : value());
        continue;
      }
      const std::int32_t one = value();
      for (auto& x : v) x = kind == 2 ? (rng() % 2 ? q.m : -q.m) : kind == 3 ? one : value();
      k.grid.in_grid_mask(c, t, mask);
      b.set_values(t, v, mask);
    }
    k.grid.set_chunk(c, std::move(b));
  });
  return k;
}

template <int n, class Rule>
void expect_cellwise(const Cdr<n>& out, const Cdr<n>& a, const Cdr<n>& b, Rule rule,
                     const std::string& what) {
  using G = Grid<n>;
  ASSERT_TRUE(out.frame == a.frame) << what;
  EXPECT_EQ(out.surround, rule(a.surround, b.surround)) << what;
  std::int64_t wrong = 0;
  for_each_cell<n>(a.frame, 1, [&](const Index<n>& p) {  // the ring of surround cells too
    wrong += out.value(p) != rule(a.value(p), b.value(p));
  });
  EXPECT_EQ(wrong, 0) << what;
  // Canonical tiles: the reference encoding of the rule's values, tile by tile.
  const Index<n> tiles = out.grid.tile_counts();
  std::vector<std::int32_t> x(static_cast<std::size_t>(G::kTileCells)), y(x.size());
  std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
  std::int64_t different = 0;
  each_index<n>(tiles, [&](const Index<n>& t) {
    a.grid.read_tile(t, x);
    b.grid.read_tile(t, y);
    for (std::size_t j = 0; j < x.size(); ++j) x[j] = rule(x[j], y[j]);
    Index<n> c;
    int tile = 0;
    for (int i = n - 1; i >= 0; --i) {
      c[i] = t[i] / 8;
      tile = tile * 8 + static_cast<int>(t[i] % 8);
    }
    out.grid.in_grid_mask(c, tile, mask);
    auto ref = out.grid.chunk_builder(0);
    ref.set_values(tile, x, mask);
    std::int32_t rv = 0, ov = 0;
    const std::byte* rs = ref.stored_tile(tile, rv);
    const std::byte* os = out.grid.stored_tile(t, ov);
    if ((rs == nullptr) != (os == nullptr)) {
      ++different;
    } else if (rs) {
      different += std::memcmp(rs, os,
                               static_cast<std::size_t>(G::kTileCells) *
                                   static_cast<std::size_t>(out.grid.value_bytes())) != 0;
    } else {
      different += rv != ov;
    }
  });
  EXPECT_EQ(different, 0) << what << ": tiles stored otherwise than set_values stores them";
}

template <int n>
void stored_combination_is_the_cellwise_rule(std::int64_t max_side) {
  std::mt19937_64 rng = rng_for(1550 + n);
  for (std::size_t k = 0; k < cases(6, 24); ++k) {
    const std::int32_t ms[] = {127, 1000, 100000};
    const std::int32_t m = ms[k % 3];
    const Quant q = Quant::make(0.01, m, Quant::bits_for(m));
    Index<n> size;
    Vec<n> origin;
    for (int i = 0; i < n; ++i) {
      size[i] = 1 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
      origin[i] = 0.0;
    }
    const Frame<n> frame = Frame<n>::make(0.5, origin, size);
    const int wa = Grid<n>::width_for(m);
    const int wb = k % 4 == 3 && wa < 4 ? 2 * wa : wa;  // b wider than it needs: cell by cell
    const std::int32_t sa = rng() % 2 ? m : -m, sb = rng() % 2 ? m : -m;
    const Cdr<n> a = random_image<n>(rng, frame, q, wa, sa);
    const Cdr<n> b = random_image<n>(rng, frame, q, wb, sb);
    const std::string what = seed_note() + " case " + std::to_string(k) + " m " +
                             std::to_string(m) + " widths " + std::to_string(wa) + "/" +
                             std::to_string(wb);
    CsgOptions o;
    o.exec.threads = 1 + static_cast<int>(k % 2);
    const auto min = [](std::int32_t x, std::int32_t y) { return std::min(x, y); };
    const auto max = [](std::int32_t x, std::int32_t y) { return std::max(x, y); };
    expect_cellwise<n>(unite(a, b, o), a, b, min, what + " union");
    expect_cellwise<n>(intersect(a, b, o), a, b, max, what + " intersection");
    expect_cellwise<n>(
        subtract(a, b, o), a, b, [](std::int32_t x, std::int32_t y) { return std::max(x, -y); },
        what + " difference");
    expect_cellwise<n>(
        complement(a), a, a, [](std::int32_t x, std::int32_t) { return -x; }, what + " complement");
    expect_cellwise<n>(unite(a, a, o), a, a, min, what + " a ∪ a");
  }
}

TEST(Csg, StoredCombinationIsTheCellwiseRule1D) {
  stored_combination_is_the_cellwise_rule<1>(2000);
}
TEST(Csg, StoredCombinationIsTheCellwiseRule2D) {
  stored_combination_is_the_cellwise_rule<2>(300);
}
TEST(Csg, StoredCombinationIsTheCellwiseRule3D) {
  stored_combination_is_the_cellwise_rule<3>(90);
}
TEST(Csg, StoredCombinationIsTheCellwiseRule4D) {
  stored_combination_is_the_cellwise_rule<4>(20);
}

}  // namespace
}  // namespace cedar::test
