// SPEC §0: frames — validation, and enclosures of cell boxes and centres checked with MPFR.

#include <gtest/gtest.h>
#include <mpfr.h>

#include <random>

#include "cedar/error.hpp"
#include "cedar/frame.hpp"
#include "support/test_support.hpp"

namespace cedar {
namespace {

// o + σ·t exactly (MPFR, 300 bits) compared with an enclosure.
bool encloses(const Interval& x, double o, double sigma, double t) {
  mpfr_t a, b;
  mpfr_inits2(300, a, b, static_cast<mpfr_ptr>(nullptr));
  mpfr_set_d(a, sigma, MPFR_RNDN);
  mpfr_mul_d(a, a, t, MPFR_RNDN);  // exact at 300 bits
  mpfr_add_d(a, a, o, MPFR_RNDN);  // exact at 300 bits for these magnitudes
  const bool ok = mpfr_cmp_d(a, x.lo) >= 0 && mpfr_cmp_d(a, x.hi) <= 0;
  mpfr_clears(a, b, static_cast<mpfr_ptr>(nullptr));
  return ok;
}

TEST(Frame, EnclosuresContainTheExactCentresAndCorners) {
  auto rng = test::rng_for(1);
  SCOPED_TRACE(test::seed_note());
  std::uniform_real_distribution<double> u(-100.0, 100.0), s(1e-3, 3.0);
  for (int k = 0; k < 20000; ++k) {
    const Frame<3> f =
        Frame<3>::make(s(rng), Vec<3>{{u(rng), u(rng), u(rng)}}, Index<3>{{1000, 1000, 1000}});
    const Index<3> p{
        {static_cast<std::int64_t>(rng() % 1000), static_cast<std::int64_t>(rng() % 1000), 999}};
    const IBox<3> c = f.centre(p), box = f.cell_box(p);
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(encloses(c[i], f.origin[i], f.sigma, static_cast<double>(p[i]) + 0.5));
      // Both exact corners of the cell lie in its box enclosure.
      ASSERT_TRUE(encloses(box[i], f.origin[i], f.sigma, static_cast<double>(p[i])));
      ASSERT_TRUE(encloses(box[i], f.origin[i], f.sigma, static_cast<double>(p[i]) + 1.0));
    }
    const IBox<3> hull = f.centres_hull(Index<3>{{0, 0, 0}}, Index<3>{{p[0] + 1, p[1] + 1, 1000}});
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(contains(hull[i], c[i]));
  }
}

TEST(Frame, DyadicFramesHaveExactCentres) {
  const Frame<2> f = Frame<2>::make(0.25, Vec<2>{{-3.5, 2.0}}, Index<2>{{64, 64}});
  const IBox<2> c = f.centre(Index<2>{{5, 7}});
  EXPECT_TRUE(c[0].is_point());
  EXPECT_EQ(c[0].lo, -3.5 + 0.25 * 5.5);
  EXPECT_EQ(f.centre_point(Index<2>{{5, 7}})[1], 2.0 + 0.25 * 7.5);
}

TEST(Frame, MakeRejectsBadFields) {
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(message([] {
              Frame<2>::make(-1.0, {}, Index<2>{{4, 4}});
            }).rfind("sigma: must be a finite number > 0", 0),
            0u);
  EXPECT_EQ(message([] {
              Frame<2>::make(std::nan(""), {}, Index<2>{{4, 4}});
            }).rfind("sigma:", 0),
            0u);
  EXPECT_EQ(message([] {
              Frame<2>::make(1.0, Vec<2>{{INFINITY, 0}}, Index<2>{{4, 4}});
            }).rfind("origin[0]:", 0),
            0u);
  EXPECT_EQ(message([] { Frame<2>::make(1.0, {}, Index<2>{{0, 4}}); }).rfind("size[0]:", 0), 0u);
  EXPECT_NE(message([] {
              Frame<3>::make(1.0, {}, Index<3>{{1 << 20, 1 << 20, 1 << 20}});
            }).find("cells in all"),
            std::string::npos);
  EXPECT_NE(message([] {
              Frame<2>::make(1.0, {}, Index<2>{{1 << 20, 1 << 20}});
            }).find("chunks of 64^n cells"),
            std::string::npos);
  EXPECT_EQ(Frame<3>::make(1.0, {}, Index<3>{{2, 3, 4}}).cell_count(), 24);
  EXPECT_EQ(Frame<3>::make(1.0, {}, Index<3>{{10240, 10240, 10240}}).cell_count(),
            std::int64_t{10240} * 10240 * 10240);
}

}  // namespace
}  // namespace cedar
