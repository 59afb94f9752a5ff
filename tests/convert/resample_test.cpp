// SPEC §6.4, seed §7.4: changing a CDR's parameters. The same parameters give the input back
// bit for bit; requantising on the same frame carries every claim over exactly and never claims
// more; on new frames (finer, coarser, shifted, other δ and b) the result is consistent (the
// library's check_consistent and a brute-force pair scan) and correct for the exact shape (cell
// by cell with the MPFR oracle) or the CSG scene (brute-force refuter) whenever the input was;
// inconsistent inputs and frames that cut into the band are refused; threads and shortcuts do
// not matter.

#include <gtest/gtest.h>

#include <chrono>
#include <optional>

#include "cedar/properties.hpp"
#include "convert/convert_fixtures.hpp"
#include "oracles/ball_union.hpp"

namespace cedar::test {
namespace {

/// SPEC §5.1 consistency by brute force: every negative cell against every positive cell within
/// reach (domain and a ring of surround cells), σ‖p − q‖ ≥ rad(K[p]) + rad(K[q]).
template <int n>
std::size_t brute_inconsistent(const Cdr<n>& k, std::size_t& undecided) {
  const Interval reach = Interval(2.0) * k.quant.rad(k.quant.m);
  const auto radius = static_cast<int>(std::ceil(reach.hi / k.frame.sigma)) + 1;
  std::size_t violated = 0;
  undecided = 0;
  for_each_cell<n>(k.frame, radius, [&](const Index<n>& p) {
    const std::int32_t u = k.value(p);
    if (u >= 0) return;
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = p[i] - radius;
      hi[i] = p[i] + radius + 1;
    }
    Index<n> q = lo;
    while (true) {
      const std::int32_t v = k.value(q);
      if (v > 0) {
        double d2 = 0;
        for (int i = 0; i < n; ++i) d2 += static_cast<double>((q[i] - p[i]) * (q[i] - p[i]));
        const Interval distance = Interval(k.frame.sigma) * sqrt(Interval(d2));
        const Interval need = k.quant.rad(u) + k.quant.rad(v);
        if (distance.hi < need.lo) {
          ++violated;
        } else if (distance.lo < need.hi) {
          ++undecided;
        }
      }
      int i = 0;
      for (; i < n; ++i) {
        if (++q[i] < hi[i]) break;
        q[i] = lo[i];
      }
      if (i == n) break;
    }
  });
  return violated;
}

template <int n>
void expect_consistent(const Cdr<n>& k, const std::string& what, bool brute) {
  const PropertyReport r = check_consistent<n>(k);
  ASSERT_EQ(r.violated, 0u) << what << (r.worst.empty() ? "" : "\n" + r.worst.front().what);
  EXPECT_EQ(r.undecided, 0u) << what;
  if (brute) {
    std::size_t undecided = 0;
    ASSERT_EQ(brute_inconsistent<n>(k, undecided), 0u) << what;
    EXPECT_EQ(undecided, 0u) << what;
  }
}

// SPEC §6.4 / docs/format.md: a resampled CDR's surround is ±m′, or resample refuses with a
// message saying so (issue 11, bug 6). nullopt for that refusal; any other error propagates.
template <int n>
std::optional<Cdr<n>> resample_or_refusal(const Cdr<n>& cdr, const Frame<n>& frame,
                                          const Quant& quant, const ConvertOptions& o = {}) {
  try {
    Cdr<n> out = resample<n>(cdr, frame, quant, o);
    EXPECT_EQ(std::abs(out.surround), quant.m) << "a surround the format refuses";
    return out;
  } catch (const Error& e) {
    const std::string what = e.what();
    // Either reason the surround cannot be certified (the format needs it saturated; its balls
    // do not reach the new outside centres) is the documented refusal (issue 11, bug 6).
    if (what.find("cannot certify the value of the cells outside the new domain: ") ==
        std::string::npos)
      throw;
    return std::nullopt;
  }
}

template <int n>
Frame<n> shifted_frame(const Frame<n>& f, double sigma, double shift, std::int64_t extra) {
  Vec<n> origin;
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    origin[i] = f.origin[i] + shift;
    const double extent = f.sigma * static_cast<double>(f.size[i]);
    size[i] = static_cast<std::int64_t>(std::ceil(extent / sigma)) + extra;
  }
  return Frame<n>::make(sigma, origin, size);
}

// ---- same frame ------------------------------------------------------------------------------

template <int n>
void check_same_frame(std::uint64_t salt, const std::vector<double>& sigmas) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t cells = 0;
  for (const std::string& kind : image_kinds(n)) {
    for (const double sigma : sigmas) {
      const double delta = sigma * static_cast<double>(1 + rng() % 3);
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, 2 * delta + 2 * sigma);
      const Quant q = Quant::from_delta(delta, 8);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
      // The same parameters: the identity.
      ASSERT_TRUE(resample<n>(cdr, frame, q) == cdr) << scene.dump();
      // The same γ and m stored in more bits: every claim carries over unchanged.
      const Cdr<n> wider = resample<n>(cdr, frame, Quant::make(q.gamma, q.m, 9));
      ASSERT_TRUE(wider.grid == cdr.grid) << scene.dump();
      ASSERT_EQ(wider.surround, cdr.surround);
      // Fewer bits (smaller m), with δ the same, halved or doubled: never more than was claimed,
      // and exactly the most that was (the next step would claim more).
      const oracle::Oracle exact(scene["shape"], n);
      for (const double d2 : {delta, delta / 2, delta * 2}) {
        const Quant q2 = Quant::from_delta(d2, 4);
        const std::optional<Cdr<n>> maybe = resample_or_refusal<n>(cdr, frame, q2);
        if (!maybe) {
          ASSERT_GT(d2, delta) << "refused a surround that carries over: " << scene.dump();
          continue;
        }
        const Cdr<n>& small = *maybe;
        ASSERT_EQ(small.frame, frame);
        std::size_t more = 0, sign = 0, loose = 0;
        for_each_cell<n>(frame, 2, [&](const Index<n>& p) {
          const std::int32_t u = cdr.value(p), v = small.value(p);
          ++cells;
          // Outside the domain the surround is certified anew (±m′), not carried over.
          if (!frame.contains(p)) return;
          if (v != 0 && (u == 0 || (u > 0) != (v > 0))) ++sign;
          if (v != 0 && q2.rad(v).lo > q.rad(u).hi) ++more;
          if (u != 0 && std::abs(v) < q2.m && q2.rad(std::abs(v) + 1).hi <= q.rad(u).lo) ++loose;
        });
        ASSERT_EQ(sign, 0u) << scene.dump();
        ASSERT_EQ(more, 0u) << scene.dump();
        ASSERT_EQ(loose, 0u) << scene.dump();
        const CheckReport r = check_cdr_exact<n>(frame, q2, values_of<n>(small), exact);
        ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
        expect_consistent<n>(small, scene.dump(), n == 2);
      }
    }
  }
  EXPECT_GT(cells, 1000u);
}

TEST(Resample, SameFrameIsExactCarryOver2D) {
  check_same_frame<2>(301, {1.0, 0.5});
}
TEST(Resample, SameFrameIsExactCarryOver3D) {
  check_same_frame<3>(302, {1.0});
}

// ---- new frames ------------------------------------------------------------------------------

struct NewFrameTotals {
  std::size_t images = 0, claims = 0, cells = 0, saturated_surround = 0, refused = 0;
};

/// Frames to resample to: finer, coarser, shifted by a quarter cell, padded differently; δ′ and
/// b′ vary. All dyadic, so that the oracle is asked about the exact centres.
template <int n>
std::vector<std::pair<Frame<n>, Quant>> new_frames(const Shape<n>& shape, const Frame<n>& f,
                                                   double delta, std::mt19937_64& rng) {
  const double s = f.sigma;
  std::vector<std::pair<Frame<n>, Quant>> out;
  const auto quant = [&](double d) { return Quant::from_delta(d, rng() % 2 ? 8 : 5); };
  out.emplace_back(shifted_frame<n>(f, s / 2, 0.0, 0), quant(delta));
  if (n <= 2) out.emplace_back(shifted_frame<n>(f, s / 4, 0.0, 0), quant(delta / 2));
  out.emplace_back(shifted_frame<n>(f, s, s / 4, 0), quant(delta));
  out.emplace_back(shifted_frame<n>(f, s / 2, s / 8, 1), quant(delta * 1.5));
  out.emplace_back(shifted_frame<n>(f, 2 * s, -s, 1), quant(2 * delta));
  out.emplace_back(frame_for<n>(shape, s / 2, delta + s), quant(delta));
  return out;
}

template <int n>
void check_new_frames(std::uint64_t salt, const std::vector<double>& sigmas) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  NewFrameTotals t;
  for (const std::string& kind : image_kinds(n)) {
    for (const double sigma : sigmas) {
      const double delta = sigma * static_cast<double>(1 + rng() % 3);
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, 2 * delta + 2 * sigma);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(delta, rng() % 2 ? 8 : 4));
      const oracle::Oracle exact(scene["shape"], n);
      const auto frames = new_frames<n>(shape, frame, delta, rng);
      for (const auto& [f2, q2] : frames) {
        const std::string what = scene.dump() + " -> sigma " + std::to_string(f2.sigma) +
                                 " origin " + std::to_string(f2.origin[0]) + " delta " +
                                 std::to_string(q2.delta()) + " m " + std::to_string(q2.m);
        ASSERT_TRUE(check_exact_centres<n>(f2)) << what;
        const std::optional<Cdr<n>> maybe = resample_or_refusal<n>(cdr, f2, q2);
        // Same extent, δ′ = δ: the outside centres lie beyond γ′m′ of every unsaturated cell.
        if (&f2 == &frames.front().first) {
          ASSERT_TRUE(maybe) << what;
        }
        if (!maybe) {
          ++t.refused;
          continue;
        }
        const Cdr<n>& out = *maybe;
        ASSERT_EQ(out.frame, f2);
        ASSERT_EQ(out.quant, q2);
        ASSERT_GT(out.surround, 0) << what;
        const CheckReport r = check_cdr_exact<n>(f2, q2, values_of<n>(out), exact);
        ASSERT_EQ(r.violated, 0u) << r.first << "\n" << what;
        expect_consistent<n>(out, what, n == 2);
        ++t.images;
        t.claims += r.checked;
        t.cells += static_cast<std::size_t>(f2.cell_count());
        t.saturated_surround += out.surround == q2.m;
      }
    }
  }
  EXPECT_GT(t.claims * 2, t.cells);
  EXPECT_EQ(t.saturated_surround, t.images);
  std::printf(
      "[ info ] n=%d: %zu images, %zu claims on %zu cells, %zu saturated surrounds, %zu "
      "refused (surround not certifiable as +-m')\n",
      n, t.images, t.claims, t.cells, t.saturated_surround, t.refused);
}

TEST(Resample, NewFramesAreCorrectAndConsistent2D) {
  check_new_frames<2>(303, {1.0, 0.5});
}
TEST(Resample, NewFramesAreCorrectAndConsistent3D) {
  check_new_frames<3>(304, {1.0});
}

// Issue 18, item 10: boundaries on the grid. CDRs of dyadic primitives (boundaries through
// centres, distances on the thresholds γ(u − ½); γ = 1/16, σ = ½) resampled to dyadic frames
// whose centres keep those properties: finer by 2 with a quarter-cell shift (every other new
// centre is an old one: exact carry-over), finer by 2 unshifted with γ′ = γ/2 (new centres on the
// old faces), the same σ shifted by half a cell (centres on the old vertices), coarser by 2.
// Every claim against the exact distance; a centre exactly on the boundary must claim nothing;
// both kinds of cells are counted, so a generator that stopped producing them fails.
template <int n>
void check_dyadic(std::uint64_t salt, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  const double sigma = 0.5, gamma = 1.0 / 16;
  const Quant q = Quant::make(gamma, 15, 5);
  std::size_t images = 0, claims = 0, on_boundary = 0, on_threshold = 0, refused = 0;
  for (int round = 0; round < rounds; ++round)
    for (const char* kind : {"ball", "box", "rounded_box", "capsule"}) {
      const nlohmann::json scene = oracle::dyadic_primitive_scene(n, kind, rng, sigma, gamma);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, 2 * q.delta() + 2 * sigma);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
      const oracle::Oracle exact(scene["shape"], n);
      const std::vector<std::pair<Frame<n>, Quant>> targets = {
          {shifted_frame<n>(frame, sigma / 2, sigma / 4, 0), q},
          {shifted_frame<n>(frame, sigma / 2, 0.0, 0), Quant::make(gamma / 2, 30, 6)},
          {shifted_frame<n>(frame, sigma, sigma / 2, 0), q},
          {shifted_frame<n>(frame, 2 * sigma, 0.0, 0), Quant::make(2 * gamma, 8, 5)},
      };
      for (const auto& [f2, q2] : targets) {
        const std::string what = scene.dump() + " -> sigma " + std::to_string(f2.sigma) +
                                 " origin " + std::to_string(f2.origin[0]) + " gamma " +
                                 std::to_string(q2.gamma);
        ASSERT_TRUE(check_exact_centres<n>(f2)) << what;
        const std::optional<Cdr<n>> maybe = resample_or_refusal<n>(cdr, f2, q2);
        if (!maybe) {
          ++refused;
          continue;
        }
        const CheckReport r = check_cdr_exact<n>(f2, q2, values_of<n>(*maybe), exact);
        ASSERT_EQ(r.violated, 0u) << r.first << "\n" << what;
        ++images;
        claims += r.checked;
        for_each_cell<n>(f2, 0, [&](const Index<n>& p) {
          const oracle::Bracket d = exact.exact_distance(as_vector<n>(f2.centre_point(p)));
          if (d.lo != d.hi) return;
          if (d.lo == 0) {
            ++on_boundary;
            EXPECT_EQ(maybe->value(p), 0)
                << cell_text<n>(p, f2.centre_point(p), maybe->value(p)) << "\n"
                << what;
          }
          const double steps = std::fabs(d.lo) / (q2.gamma / 2);  // exact: a power of two
          if (steps == std::floor(steps) && std::fmod(steps, 2.0) == 1.0 && steps < 2 * q2.m)
            ++on_threshold;
        });
        if (::testing::Test::HasFailure()) return;
      }
    }
  EXPECT_GT(images, refused) << "most dyadic resamplings should be certifiable";
  EXPECT_GT(on_boundary, 0u) << "no new centre on the boundary";
  EXPECT_GT(on_threshold, 0u) << "no new centre's distance on a threshold";
  std::printf(
      "[ info ] n=%d dyadic: %zu images (%zu refused), %zu claims, %zu centres on the boundary, "
      "%zu distances on a threshold\n",
      n, images, refused, claims, on_boundary, on_threshold);
}

TEST(Resample, DyadicBoundariesOnTheGrid2D) {
  check_dyadic<2>(311, static_cast<int>(cases(2, 20)));
}
TEST(Resample, DyadicBoundariesOnTheGrid3D) {
  check_dyadic<3>(312, static_cast<int>(cases(1, 6)));
}

// Issue 18, item 5: correct for every shape K represents, not only the one it was made of. The
// smallest is the union of K's open interior balls, the largest the complement of the union of
// its open exterior balls (oracle::BallUnion): a claim u′ ≠ 0 at a new centre c′ holds for every
// such shape iff its open ball B°(c′, γ′(|u′| − ½)) lies in the union of K's open balls of its
// sign. Refuted exactly (integers; every coordinate a multiple of a power of two) at c′ and at
// the farthest lattice point inside the claimed ball along each direction of {−2..2}ⁿ ∖ 0 in
// 2-D, {−1, 0, 1}ⁿ ∖ 0 in 3-D (the lattice 1/256 of the smallest of σ, σ′, γ, γ′); 3-D skips the
// finer target (eight times the claims) to stay within a few seconds. δ = σ/2 is among the inputs:
// then rad(m) ≤ σ√n/2, the corners of saturated cells stick out of the balls and the union of
// saturated cells (ℓ₂) must not be used — the made-from shape, far from those corners, cannot tell.
template <int n>
void check_extremes(std::uint64_t salt, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t images = 0, claims = 0, points = 0, refused = 0;
  std::vector<std::array<std::int64_t, n>> directions;
  const std::int64_t spread = n <= 2 ? 2 : 1;
  {
    std::array<std::int64_t, n> v;
    v.fill(-spread);
    while (true) {
      bool zero = true;
      for (int i = 0; i < n; ++i) zero = zero && v[i] == 0;
      if (!zero) directions.push_back(v);
      int i = 0;
      for (; i < n; ++i) {
        if (++v[i] <= spread) break;
        v[i] = -spread;
      }
      if (i == n) break;
    }
  }
  for (int round = 0; round < rounds; ++round)
    for (const std::string& kind : image_kinds(n)) {
      const double sigma = round % 2 ? 0.5 : 0.25;
      const double gamma = sigma / 8;
      const double delta = std::array{0.5, 1.0, 2.0}[rng() % 3] * sigma;
      const Quant q = Quant::make(gamma, static_cast<std::int64_t>(delta / gamma), 8);
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, 2 * delta + 2 * sigma);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
      std::array<double, n> origin;
      for (int i = 0; i < n; ++i) origin[i] = frame.origin[i];
      std::vector<std::pair<Frame<n>, Quant>> targets = {
          {shifted_frame<n>(frame, sigma, sigma / 2, 0), q},
          {shifted_frame<n>(frame, 2 * sigma, 0.0, 0), Quant::make(gamma, q.m, 8)},
      };
      if (n <= 2) {
        targets.emplace_back(shifted_frame<n>(frame, sigma / 2, sigma / 4, 0),
                             Quant::make(gamma / 2, 2 * q.m, 8));
      }
      for (const auto& [f2, q2] : targets) {
        const std::string what = scene.dump() + " delta " + std::to_string(delta) + " -> sigma " +
                                 std::to_string(f2.sigma) + " origin " +
                                 std::to_string(f2.origin[0]) + " gamma " +
                                 std::to_string(q2.gamma) + " m " + std::to_string(q2.m);
        const std::optional<Cdr<n>> maybe = resample_or_refusal<n>(cdr, f2, q2);
        if (!maybe) {
          ++refused;
          continue;
        }
        const double unit = std::min({sigma, f2.sigma, gamma, q2.gamma}) / 256;
        const oracle::BallUnion<n> balls(
            [&](const std::array<std::int64_t, n>& c) {
              Index<n> p;
              for (int i = 0; i < n; ++i) p[i] = c[i];
              return cdr.value(p);
            },
            origin, sigma, gamma, q.m, unit);
        std::string failure;
        for_each_cell<n>(f2, 1, [&](const Index<n>& p) {
          const std::int32_t u = maybe->value(p);
          if (u == 0 || !failure.empty()) return;
          ++claims;
          const int sign = u < 0 ? -1 : 1;
          const Vec<n> c = f2.centre_point(p);  // exact: dyadic frames
          // The claimed radius in units, R = (γ′/2)(2|u| − 1)/unit.
          const auto radius =
              static_cast<std::int64_t>(q2.gamma / 2 / unit) * (2 * std::abs(u) - 1);
          const auto test = [&](const std::array<double, n>& x) {
            ++points;
            if (balls.covered(x, sign)) return true;
            failure = cell_text<n>(p, c, u) + ": the point (";
            for (int i = 0; i < n; ++i) failure += (i ? ", " : "") + std::to_string(x[i]);
            failure += std::string(") of its ball is in no open ") +
                       (sign < 0 ? "interior" : "exterior") + " ball of the input";
            return false;
          };
          std::array<double, n> x;
          for (int i = 0; i < n; ++i) x[i] = c[i];
          if (!test(x)) return;
          for (const auto& v : directions) {
            std::int64_t v2 = 0;
            for (int i = 0; i < n; ++i) v2 += v[i] * v[i];
            // The largest t with t²·|v|² < R² (integers, exact).
            auto t = static_cast<std::int64_t>(static_cast<double>(radius) /
                                               std::sqrt(static_cast<double>(v2)));
            while (t > 0 && t * t * v2 >= radius * radius) --t;
            while ((t + 1) * (t + 1) * v2 < radius * radius) ++t;
            for (int i = 0; i < n; ++i) x[i] = c[i] + static_cast<double>(t * v[i]) * unit;
            if (!test(x)) return;
          }
        });
        ASSERT_TRUE(failure.empty()) << failure << "\n" << what;
        ++images;
      }
    }
  EXPECT_GT(images, refused);
  std::printf(
      "[ info ] n=%d: %zu resampled CDRs against the extreme shapes of their inputs (%zu "
      "refused), %zu claims, %zu points in the union of the input's balls of their sign\n",
      n, images, refused, claims, points);
}

TEST(Resample, CorrectForTheExtremeShapesTheInputRepresents2D) {
  check_extremes<2>(313, static_cast<int>(cases(2, 20)));
}
TEST(Resample, CorrectForTheExtremeShapesTheInputRepresents3D) {
  check_extremes<3>(314, static_cast<int>(cases(1, 6)));
}

template <int n>
void check_csg(std::uint64_t salt, std::size_t scenes, double spacing) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t checked = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma = s % 2 ? 0.5 : 0.25;
    const double delta = 2 * sigma;
    const Frame<n> frame = frame_for<n>(shape, sigma, 2 * delta + 2 * sigma);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(delta, s % 3 ? 8 : 4));
    const oracle::Oracle weak(scene["shape"], n);
    const auto frames = new_frames<n>(shape, frame, delta, rng);
    const auto& [f2, q2] = frames[s % frames.size()];
    const std::optional<Cdr<n>> maybe = resample_or_refusal<n>(cdr, f2, q2);
    if (!maybe) continue;
    const Cdr<n>& out = *maybe;
    EXPECT_EQ(out.surround > 0, cdr.surround > 0);
    const oracle::BoundarySampler boundary = sampler_for<n>(weak, f2, 2 * q2.delta(), spacing);
    const CheckReport r = check_cdr_weak<n>(f2, q2, values_of<n>(out), boundary);
    ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
    expect_consistent<n>(out, scene.dump(), n == 2);
    checked += r.checked;
  }
  EXPECT_GT(checked, scenes * 10);
}

TEST(Resample, CsgScenesStayCorrect2D) {
  check_csg<2>(305, cases(30, 300), 1.0 / 32);
}
TEST(Resample, CsgScenesStayCorrect3D) {
  check_csg<3>(306, cases(4, 40), 0.125);
}

// The disk of the seed's figures: σ = 1, δ = 2, m = 127, to σ′ = ¼ (δ′ = ½) and to σ′ = 2.
TEST(Resample, SeedDisk) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  const Frame<2> frame = frame_covering<2>(*scene.domain, 1.0);
  const Quant q = Quant::from_delta(2.0, 8);
  const Cdr<2> cdr = to_cdr<2>(scene.shape, frame, q);
  for (const auto& [sigma, delta] :
       {std::pair{0.25, 0.5}, std::pair{0.5, 2.0}, std::pair{2.0, 4.0}}) {
    SCOPED_TRACE(sigma);
    const Frame<2> f2 = frame_covering<2>(*scene.domain, sigma);
    const Quant q2 = Quant::from_delta(delta, 8);
    const std::optional<Cdr<2>> maybe = resample_or_refusal<2>(cdr, f2, q2);
    if (!maybe) {
      // δ′ = 2 or 4 on the same domain: the disk's band (δ = 2 from the circle) is too near the
      // border for ±m′ outside; δ′ = ½ must keep its surround.
      EXPECT_GE(delta, 2.0);
      continue;
    }
    const Cdr<2>& out = *maybe;
    const CheckReport r = check_cdr_exact<2>(f2, q2, values_of<2>(out), exact);
    EXPECT_EQ(r.violated, 0u) << r.first;
    expect_consistent<2>(out, "disk", true);
    std::printf("[ info ] disk sigma %g delta %g: surround %d of m %d, centre %d\n", sigma, delta,
                out.surround, q2.m, out.value(Index<2>{{f2.size[0] / 2, f2.size[1] / 2}}));
    if (sigma < 1.0) {
      // The disk's centre lies 5 from the boundary, beyond δ′: the union of the saturated cells
      // certifies it, although no single ball does.
      EXPECT_EQ(out.value(Index<2>{{f2.size[0] / 2, f2.size[1] / 2}}), -q2.m);
    }
  }
}

TEST(Resample, RefusesInconsistentInput) {
  Cdr<2> k;
  k.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{12, 12}});
  k.quant = Quant::from_delta(2.0, 8);
  k.surround = k.quant.m;
  k.grid = Grid<2>(k.frame.size, 1, k.quant.m);
  k.grid.set(Index<2>{{6, 6}}, -k.quant.m);  // an interior ball overlapping exterior ones
  EXPECT_GT(check_consistent<2>(k).violated, 0u);
  std::size_t undecided;
  EXPECT_GT(brute_inconsistent<2>(k, undecided), 0u);
  try {
    (void)resample<2>(k, Frame<2>::make(0.5, Vec<2>{}, Index<2>{{24, 24}}), k.quant);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("inconsistent"), std::string::npos) << e.what();
  }
}

TEST(Resample, RefusesAFrameThatCutsTheShape) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const Cdr<2> cdr =
      to_cdr<2>(scene.shape, frame_covering<2>(*scene.domain, 1.0), Quant::from_delta(2.0, 8));
  // Half of the domain: the cells just outside its right side lie inside the disk.
  try {
    (void)resample<2>(cdr, Frame<2>::make(0.5, Vec<2>{}, Index<2>{{16, 32}}), cdr.quant);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outside the new domain"), std::string::npos) << e.what();
  }
  // A crop that keeps clear of the band works, with a surround of the right sign.
  const Frame<2> crop = Frame<2>::make(0.5, Vec<2>{{1.0, 1.0}}, Index<2>{{28, 28}});
  // (Or it is refused: the crop brings the band within δ of the new border, so the surround
  // cannot be saturated.)
  const std::optional<Cdr<2>> maybe = resample_or_refusal<2>(cdr, crop, cdr.quant);
  if (!maybe) return;
  const Cdr<2>& out = *maybe;
  EXPECT_GT(out.surround, 0);
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  const CheckReport r = check_cdr_exact<2>(crop, cdr.quant, values_of<2>(out), exact, 3);
  EXPECT_EQ(r.violated, 0u) << r.first;
  expect_consistent<2>(out, "crop", true);
}

// Small δ (rad(m) < σ√n/2): no saturated-cell union; the surround rests on the lattice offsets.
TEST(Resample, SmallDelta) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  const Cdr<2> cdr =
      to_cdr<2>(scene.shape, frame_covering<2>(*scene.domain, 1.0), Quant::from_delta(0.5, 8));
  const Frame<2> f2 = frame_covering<2>(*scene.domain, 0.5);  // centres a quarter cell off
  const std::optional<Cdr<2>> maybe = resample_or_refusal<2>(cdr, f2, Quant::from_delta(0.25, 8));
  if (maybe) {
    const Cdr<2>& out = *maybe;
    EXPECT_GT(out.surround, 0);
    const CheckReport r = check_cdr_exact<2>(f2, out.quant, values_of<2>(out), exact);
    EXPECT_EQ(r.violated, 0u) << r.first;
    expect_consistent<2>(out, "small delta", true);
  }
  // A cell size that is no small fraction of σ: the new outside centres come up to σ√2/2 from
  // the input's centres, beyond the reach of its surround balls.
  const Frame<2> odd = Frame<2>::make(0.49, Vec<2>{}, Index<2>{{34, 34}});
  EXPECT_THROW((void)resample<2>(cdr, odd, Quant::from_delta(0.25, 8)), Error);
}

template <int n>
void check_equivalence(std::uint64_t salt, std::size_t count, double sigma) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene = n == 2 || n == 3
                                     ? rasterizable_csg_scene<n>(rng)
                                     : oracle::random_primitive_scene(n, "ball", rng, false, false);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    const double delta = sigma * static_cast<double>(n == 4 ? 1 : 1 + s % 3);
    const Frame<n> frame = frame_for<n>(shape, sigma, 2 * delta + 2 * sigma);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(delta, s % 2 ? 8 : 3));
    const auto frames = new_frames<n>(shape, frame, delta, rng);
    // (In 1-D and 4-D the first frame, σ/2 on the same extent, keeps the images small.)
    const auto& [f2, q2] = frames[n == 2 || n == 3 ? s % frames.size() : 0];
    ConvertOptions one, two, flat;
    one.exec.threads = 1;
    two.exec.threads = 2;
    flat.prune = false;
    // The same image, or the same refusal, for any thread count and without the shortcuts.
    const std::optional<Cdr<n>> a = resample_or_refusal<n>(cdr, f2, q2, one);
    ASSERT_TRUE(a == resample_or_refusal<n>(cdr, f2, q2, two));
    ASSERT_TRUE(a == resample_or_refusal<n>(cdr, f2, q2, flat));
    const Quant q3 = Quant::from_delta(delta * 1.5, 4);
    ASSERT_TRUE(resample_or_refusal<n>(cdr, frame, q3, one) ==
                resample_or_refusal<n>(cdr, frame, q3, two));
  }
}

TEST(Resample, ThreadsAndShortcutsDoNotMatter1D) {
  check_equivalence<1>(307, 12, 1.0 / 16);
}
TEST(Resample, ThreadsAndShortcutsDoNotMatter2D) {
  check_equivalence<2>(308, cases(16, 160), 0.25);
}
TEST(Resample, ThreadsAndShortcutsDoNotMatter3D) {
  check_equivalence<3>(309, cases(6, 60), 0.5);
}
TEST(Resample, ThreadsAndShortcutsDoNotMatter4D) {
  check_equivalence<4>(310, 1, 2.0);
}

// Cell sizes and origins that are not dyadic: consistent, and correct at the rounded centres.
TEST(Resample, NonDyadicFrames) {
  auto rng = rng_for(311);
  for (int s = 0; s < 8; ++s) {
    const nlohmann::json scene = oracle::random_primitive_scene(2, "box", rng, true, false);
    const Shape<2> shape = shape_of<2>(scene);
    const double sigma = s % 2 ? 0.3 : 0.7;
    const Frame<2> frame = frame_for<2>(shape, sigma, 4 * sigma);
    const Cdr<2> cdr = to_cdr<2>(shape, frame, Quant::from_delta(2 * sigma, 8));
    const oracle::Oracle exact(scene["shape"], 2);
    for (const double factor : {0.5, 1.0 / 3, 0.7, 1.6}) {
      const double sigma2 = sigma * factor;
      const Frame<2> f2 = shifted_frame<2>(frame, sigma2, 0.1 * static_cast<double>(s), 1);
      const Quant q2 = Quant::from_delta(2 * sigma2, s % 3 ? 8 : 6);
      const std::string what = scene.dump() + " sigma " + std::to_string(sigma2);
      const std::optional<Cdr<2>> maybe = resample_or_refusal<2>(cdr, f2, q2);
      ConvertOptions flat;
      flat.prune = false;
      if (!maybe) {
        ASSERT_FALSE(resample_or_refusal<2>(cdr, f2, q2, flat)) << what;
        continue;
      }
      const Cdr<2>& out = *maybe;
      EXPECT_GT(out.surround, 0);
      const CheckReport r = check_cdr_exact<2>(f2, q2, values_of<2>(out), exact);
      ASSERT_EQ(r.violated, 0u) << r.first << "\n" << what;
      expect_consistent<2>(out, what, true);
      ASSERT_TRUE(out == resample<2>(cdr, f2, q2, flat)) << what;
    }
  }
}

// Timed for information only: a 3-D ball of 64³ cells to 128³.
TEST(Resample, LargeBall) {
  const auto s = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 6}}})", "ball");
  const Box<3> domain{{{0, 0, 0}}, {{16, 16, 16}}};
  const Cdr<3> cdr = to_cdr<3>(s.shape, frame_covering<3>(domain, 0.25), Quant::from_delta(0.5, 8));
  const Frame<3> f2 = frame_covering<3>(domain, 0.125);
  const auto start = std::chrono::steady_clock::now();
  const Cdr<3> out = resample<3>(cdr, f2, Quant::from_delta(0.5, 8));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(out.value(Index<3>{{64, 64, 64}}), -127);
  EXPECT_EQ(out.surround, 127);
  std::printf("[ info ] 64^3 -> 128^3 resample: %.3f s, %lld dense tiles of %lld\n", seconds,
              static_cast<long long>(out.grid.dense_tiles()),
              static_cast<long long>(out.grid.tile_count()));
}

}  // namespace
}  // namespace cedar::test
