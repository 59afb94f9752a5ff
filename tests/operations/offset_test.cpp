// Issue 15, docs/operations.md "Offset": offset(K, R) is correct for A ⊕ B_R (A ⊖ B_|R|) for
// every A the input is correct for. Oracle: the exact offset shape in closed form (ball of radius
// r + R, capsule of radius r ± R, torus of minor radius r ± R, a box's rounded offset or its
// shrunk box), its exact distance from the MPFR oracle of tests/oracles/, every claim of the
// output checked cell by cell (domain and two rings of surround cells), 2-D and 3-D, for
// R ∈ {±σ/2, ±σ, ±3σ, ±δ/2}. Also: the result is consistent; +R then −R is correct for the
// closing and −R then +R for the opening (for convex shapes the shape itself); the closing of two
// balls closer than 2R fills the gap; thread counts do not change the bytes; bad input is refused.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "cedar/operations.hpp"
#include "cedar/properties.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

using nlohmann::json;

constexpr double kSigma = 0.25;
constexpr double kDelta = 3 * kSigma;

template <int n>
Cdr<n> image_of(const json& shape, double sigma = kSigma, double delta = kDelta) {
  const Shape<n> s = shape_of<n>(json{{"dimension", n}, {"shape", shape}});
  const Quant q = Quant::from_delta(delta, 8);
  return to_cdr<n>(s, cedar::frame_for<n>(Scene<n>{s, std::nullopt, {}, {}}, sigma, delta), q);
}

json point(std::initializer_list<double> v) {
  return json(std::vector<double>(v));
}

/// A test shape and its exact offset by R in closed form.
struct Case {
  std::string name;
  json shape;
  std::function<json(double)> offset;
};

template <int n>
std::vector<Case> cases() {
  const json c = n == 2 ? point({4, 4}) : point({4, 4, 4});
  const json a = n == 2 ? point({2.5, 3}) : point({2.5, 3, 3.5});
  const json b = n == 2 ? point({5.5, 5}) : point({5.5, 5, 4.5});
  const json half = n == 2 ? point({2, 1.5}) : point({2, 1.5, 1.25});
  std::vector<Case> v;
  v.push_back({"ball", {{"ball", {{"center", c}, {"radius", 2.5}}}}, [=](double r) {
                 return json{{"ball", {{"center", c}, {"radius", 2.5 + r}}}};
               }});
  v.push_back({"capsule", {{"capsule", {{"a", a}, {"b", b}, {"radius", 1.25}}}}, [=](double r) {
                 return json{{"capsule", {{"a", a}, {"b", b}, {"radius", 1.25 + r}}}};
               }});
  v.push_back({"box", {{"box", {{"center", c}, {"half", half}}}}, [=](double r) {
                 if (r > 0)
                   return json{{"rounded_box", {{"center", c}, {"half", half}, {"radius", r}}}};
                 json h = half;
                 for (auto& x : h) x = x.get<double>() + r;
                 return json{{"box", {{"center", c}, {"half", h}}}};
               }});
  if constexpr (n == 3) {
    v.push_back(
        {"torus",
         {{"torus", {{"center", c}, {"axis", point({0, 0, 1})}, {"major", 2.5}, {"minor", 1.0}}}},
         [=](double r) {
           return json{
               {"torus",
                {{"center", c}, {"axis", point({0, 0, 1})}, {"major", 2.5}, {"minor", 1.0 + r}}}};
         }});
  }
  return v;
}

std::vector<double> radii(bool full) {
  if (!full) return {0.5 * kSigma, -kSigma, 3 * kSigma, -kDelta / 2};
  return {0.5 * kSigma, -0.5 * kSigma, kSigma,     -kSigma,
          3 * kSigma,   -3 * kSigma,   kDelta / 2, -kDelta / 2};
}

template <int n>
void check_against(const Cdr<n>& out, const json& exact_shape, const std::string& what) {
  const oracle::Oracle exact(exact_shape, n);
  const CheckReport r = check_cdr_exact<n>(out.frame, out.quant, values_of<n>(out), exact, 2);
  EXPECT_EQ(r.violated, 0u) << what << ": " << r.first;
  EXPECT_GT(r.checked, 0u) << what;
  EXPECT_EQ(check_consistent<n>(out).violated, 0) << what;
}

template <int n>
void offsets_are_correct_for_the_exact_offset_shape() {
  for (const Case& c : cases<n>()) {
    const Cdr<n> k = image_of<n>(c.shape);
    ASSERT_TRUE(check_exact_centres<n>(k.frame, 2));
    for (const double r : radii(full_run())) {
      const std::string what =
          std::to_string(n) + "-D " + c.name + " offset by " + std::to_string(r);
      const Operated<Cdr<n>> out = offset_with_stats<n>(k, r);
      ASSERT_TRUE(check_exact_centres<n>(out.image.frame, 2)) << what;
      check_against<n>(out.image, c.offset(r), what);
      EXPECT_EQ(out.stats.cells, out.image.frame.cell_count());
      EXPECT_GT(out.stats.cells_changed, 0) << what;
      std::cout << "[ offset ] " << what << ": " << out.stats.cells << " cells, grown by "
                << (out.image.frame.size[0] - k.frame.size[0]) / 2 << ", changed "
                << out.stats.cells_changed << ", uncertified " << out.stats.cells_uncertified
                << "\n";
    }
  }
}

TEST(Offset, CorrectForTheExactOffsetShape2D) {
  offsets_are_correct_for_the_exact_offset_shape<2>();
}

TEST(Offset, CorrectForTheExactOffsetShape3D) {
  offsets_are_correct_for_the_exact_offset_shape<3>();
}

// A larger δ leaves fewer cells uncertified after the same offset (δ is what the input knows).
TEST(Offset, ALargerDeltaCertifiesMore) {
  const json ball = {{"ball", {{"center", point({4, 4})}, {"radius", 2.5}}}};
  const double r = 3 * kSigma;
  const Operated<Cdr<2>> narrow = offset_with_stats<2>(image_of<2>(ball, kSigma, 2 * kSigma), r);
  const Operated<Cdr<2>> wide = offset_with_stats<2>(image_of<2>(ball, kSigma, 8 * kSigma), r);
  EXPECT_TRUE(offset_needs_larger_delta<2>(image_of<2>(ball, kSigma, 2 * kSigma), r));
  EXPECT_FALSE(offset_needs_larger_delta<2>(image_of<2>(ball, kSigma, 8 * kSigma), r));
  check_against<2>(wide.image, {{"ball", {{"center", point({4, 4})}, {"radius", 2.5 + r}}}},
                   "wide");
  // The offset circle has the same length in both; the narrow one's zero layer is thicker.
  EXPECT_LT(wide.stats.cells_uncertified, narrow.stats.cells_uncertified);
  std::cout << "[ offset ] uncertified cells, disk r 2.5 offset 3 sigma: delta 2 sigma "
            << narrow.stats.cells_uncertified << ", delta 8 sigma " << wide.stats.cells_uncertified
            << "\n";
}

// A part whose band reaches the border of its domain: the frame grows on every side so that the
// surround can be certified, and the cells outside (two rings checked) are correct.
TEST(Offset, TheFrameGrowsWhereThePartNearsTheBorder) {
  const json ball = {{"ball", {{"center", point({4, 4})}, {"radius", 2.5}}}};
  const Shape<2> s = shape_of<2>(json{{"dimension", 2}, {"shape", ball}});
  const Quant q = Quant::from_delta(kDelta, 8);
  // Domain [0.75, 7.25]²: the band's outer edge (r + δ = 3.25) just fits.
  const Frame<2> tight = Frame<2>::make(kSigma, Vec<2>{{0.75, 0.75}}, Index<2>{{26, 26}});
  const Cdr<2> k = to_cdr<2>(s, tight, q);
  for (const double r : {kSigma, 3 * kSigma, 2.0}) {
    const std::int64_t g = offset_growth<2>(k, r);
    EXPECT_GE(g, static_cast<std::int64_t>(std::ceil(r / kSigma))) << r;
    const Cdr<2> out = offset<2>(k, r);
    EXPECT_EQ(out.frame, grown_frame<2>(k.frame, g));
    EXPECT_EQ(out.surround, q.m);
    check_against<2>(out, {{"ball", {{"center", point({4, 4})}, {"radius", 2.5 + r}}}},
                     "tight frame, r " + std::to_string(r));
  }
}

// Closing (+R then −R) and opening (−R then +R) of convex shapes are the shapes themselves; the
// composed images are correct for them.
TEST(Offset, ClosingAndOpeningOfConvexShapesAreTheShapes) {
  for (const Case& c : cases<2>()) {
    if (c.name == "box") continue;  // the opening of a box rounds its corners
    const Cdr<2> k = image_of<2>(c.shape, kSigma, 4 * kSigma);
    const double r = kSigma;
    check_against<2>(offset<2>(offset<2>(k, r), -r), c.shape, c.name + " closing");
    check_against<2>(offset<2>(offset<2>(k, -r), r), c.shape, c.name + " opening");
  }
}

// Two disks 0.5 apart: the closing by R = 0.5 > 0.25 fills the gap between them — the cell at
// the midpoint of the gap is claimed inside — while the union itself leaves it outside.
TEST(Offset, TheClosingOfTwoNearBallsFillsTheGap) {
  const json two = {
      {"union",
       json::array({json{{"ball", {{"center", point({2.375, 4.125})}, {"radius", 1.5}}}},
                    json{{"ball", {{"center", point({5.875, 4.125})}, {"radius", 1.5}}}}})}};
  // The disks end at x = 3.875 and start again at 4.375: a gap of 0.5 centred at 4.125.
  const Cdr<2> k = image_of<2>(two, 0.125, 8 * 0.125);
  const Index<2> mid = {
      {static_cast<std::int64_t>(std::floor((4.125 - k.frame.origin[0]) / 0.125)),
       static_cast<std::int64_t>(std::floor((4.125 - k.frame.origin[1]) / 0.125))}};
  EXPECT_GT(k.value(mid), 0);
  const Cdr<2> grown = offset<2>(k, 0.5);
  const std::int64_t g = (grown.frame.size[0] - k.frame.size[0]) / 2;
  const Cdr<2> closed = offset<2>(grown, -0.5);
  const std::int64_t g2 = g + (closed.frame.size[0] - grown.frame.size[0]) / 2;
  EXPECT_LT(closed.value(Index<2>{{mid[0] + g2, mid[1] + g2}}), 0);
  EXPECT_EQ(check_consistent<2>(closed).violated, 0);
}

TEST(Offset, TheSameBytesForAnyThreadCount) {
  const Cdr<3> k = image_of<3>(cases<3>()[1].shape);
  for (const double r : {kSigma, -kSigma, 3 * kSigma}) {
    OffsetOptions one, two;
    one.exec.threads = 1;
    two.exec.threads = 2;
    EXPECT_EQ(offset<3>(k, r, one), offset<3>(k, r, two)) << r;
  }
}

TEST(Offset, RefusesBadInput) {
  const Cdr<2> k = image_of<2>(cases<2>()[0].shape);
  EXPECT_THROW(offset<2>(k, std::nan("")), Error);
  EXPECT_THROW(offset<2>(k, INFINITY), Error);
  // δ so small that the saturated balls do not hold their cells.
  const Cdr<2> thin = image_of<2>(cases<2>()[0].shape, kSigma, 0.5 * kSigma);
  EXPECT_THROW(offset<2>(thin, kSigma), Error);
  // An inconsistent input: a deep interior cell claiming the exterior.
  Cdr<2> bad = k;
  const Index<2> centre = {
      {static_cast<std::int64_t>(std::floor((4 - k.frame.origin[0]) / kSigma)),
       static_cast<std::int64_t>(std::floor((4 - k.frame.origin[1]) / kSigma))}};
  ASSERT_LT(bad.value(centre), 0);
  bad.grid.set(centre, k.quant.m);
  try {
    offset<2>(bad, 0.5 * kSigma);
    ADD_FAILURE() << "an inconsistent input was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("inconsistent"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cedar::test
