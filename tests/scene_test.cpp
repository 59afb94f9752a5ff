// SPEC §2: scene files — every error names the JSON path; the parsed shape is the builders'.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "cedar/error.hpp"
#include "cedar/scene.hpp"

namespace cedar {
namespace {

const std::filesystem::path kExamples = std::filesystem::path(CEDAR_SOURCE_DIR) / "examples";

std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "t.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// One bad scene per error kind (examples/bad/), with the message it must give.
TEST(Scene, EveryBadExampleIsRejectedWithItsPath) {
  const std::map<std::string, std::string> expected = {
      {"bad_dimension.json", "dimension: must be an integer from 1 to 4, got 5"},
      {"difference_of_one.json", "shape.difference: must list the shape and at least one shape"},
      {"dilate_intersection.json", "shape.offset.by: cannot dilate (by > 0)"},
      {"duplicate_key.json", "shape.ball.radius: duplicate key"},
      {"empty_domain.json", "domain.max[1]: must be > domain.min[1] (0), got 0"},
      {"empty_union.json", "shape.union: must list at least one shape"},
      {"malformed_json.json", ":2:1: shape: malformed JSON: syntax error"},
      {"missing_dimension.json", "dimension: missing"},
      {"missing_key.json", "shape.box.half: missing"},
      {"negative_radius.json", "shape.union[2].ball.radius: must be > 0, got -1"},
      {"non_finite.json",
       "shape.ball.radius: malformed JSON: number overflow parsing '1e999' (numbers must be "
       "finite)"},
      {"not_an_object.json", "scene: must be an object, got an array of 2"},
      {"reversed_interval.json",
       "shape.ball.radius: an interval [lo, hi] needs lo <= hi, got [5.1, 4.9]"},
      {"torus_in_2d.json", "shape.torus: torus is defined only in 3 dimensions"},
      {"torus_minor_exceeds_major.json", "shape.torus.minor: must be <= major (2), got 3"},
      {"two_types_in_one_node.json",
       "shape: a shape must be an object with exactly one key, its type; got an object with 2 keys "
       "(ball, box)"},
      {"unknown_key.json", "shape.ball.raduis: unknown key (expected center, radius)"},
      {"unknown_shape.json", "shape: unknown shape type 'sphere'"},
      {"wrong_type.json",
       "shape.ball.radius: must be a number or an interval [lo, hi], got a string"},
      {"wrong_vector_length.json",
       "shape.translate.by: must be an array of 3 scalars (the scene's dimension), got an array of "
       "2"},
      {"zero_axis.json",
       "shape.cylinder.axis: must not be (or, as a tolerance, contain) the zero vector"},
      {"zero_scale.json", "shape.scale.by[1]: must be nonzero, got 0"},
  };
  std::size_t seen = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kExamples / "bad")) {
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    const auto it = expected.find(name);
    ASSERT_NE(it, expected.end()) << "a bad example without an expected message in this test";
    std::string message = "(no error)";
    try {
      load_scene(entry.path().string());
    } catch (const Error& e) {
      message = e.what();
    }
    EXPECT_NE(message.find(entry.path().string()), std::string::npos)
        << "the message must name the file: " << message;
    EXPECT_NE(message.find(it->second), std::string::npos) << message;
    ++seen;
  }
  EXPECT_EQ(seen, expected.size());
}

TEST(Scene, EveryGoodExampleParses) {
  for (const char* name :
       {"ball.json", "disk.json", "csg.json", "bracket.json", "tolerance.json"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(load_scene((kExamples / name).string()));
  }
  const AnyScene ball = load_scene((kExamples / "ball.json").string());
  ASSERT_EQ(dimension(ball), 3);
  const auto& s = std::get<Scene<3>>(ball);
  ASSERT_TRUE(s.domain.has_value());
  EXPECT_EQ(s.domain->hi[2], 16.0);
  EXPECT_TRUE(s.shape.exact());
  EXPECT_LT(s.shape.eval(Vec<3>{{8, 8, 8}}), 0.0);
}

// docs/scene.md "expect": the author's statement of the shape's topology, checked against the
// mesh by tests/examples/examples_topology_test.cpp. Every example states one.
TEST(Scene, ExpectIsParsedAndValidated) {
  const auto bracket = std::get<Scene<3>>(load_scene((kExamples / "bracket.json").string()));
  ASSERT_TRUE(bracket.expect.has_value());
  EXPECT_EQ(*bracket.expect, (SceneExpect{1, 0, 3}));
  const auto disk = std::get<Scene<2>>(load_scene((kExamples / "disk.json").string()));
  ASSERT_TRUE(disk.expect.has_value());
  EXPECT_EQ(*disk.expect, (SceneExpect{1, 0, std::nullopt}));

  const std::string three =
      R"({"dimension": 3, "shape": {"ball": {"center": [0, 0, 0], "radius": 1}}, "expect": )";
  const std::string two =
      R"({"dimension": 2, "shape": {"ball": {"center": [0, 0], "radius": 1}}, "expect": )";
  const auto s = parse_scene_as<3>(three + R"({"components": 2, "genus": 5}})", "t.json");
  EXPECT_EQ(*s.expect, (SceneExpect{2, 0, 5}));  // cavities default to 0, genus as given
  EXPECT_FALSE(
      parse_scene_as<3>(
          R"({"dimension": 3, "shape": {"ball": {"center": [0, 0, 0], "radius": 1}}})", "t")
          .expect.has_value());
  const std::map<std::string, std::string> bad = {
      {three + R"({"genus": 1}})", "t.json: expect.components: missing"},
      {three + R"({"components": -1}})",
       "expect.components: must be an integer 0..1000000, got -1"},
      {three + R"({"components": 1.5}})",
       "expect.components: must be an integer 0..1000000, got 1.5"},
      {three + R"({"components": 1, "cavities": "one"}})",
       "expect.cavities: must be an integer 0..1000000, got a string"},
      {three + R"({"components": 1, "genus": 2000000}})",
       "expect.genus: must be an integer 0..1000000, got 2000000"},
      {three + R"({"components": 1, "holes": 1}})",
       "expect.holes: unknown key (expected components, cavities, genus)"},
      {three + R"([1]})", "expect: must be an object, got an array of 1"},
      {two + R"({"components": 1, "genus": 0}})",
       "expect.genus: only 3-D scenes state a genus, this one has dimension 2"},
  };
  for (const auto& [text, message] : bad) {
    SCOPED_TRACE(text);
    EXPECT_NE(error_of(text).find(message), std::string::npos) << error_of(text);
  }
}

TEST(Scene, MissingFileNamesTheFileAndTheReason) {
  const std::string missing = (kExamples / "no_such_scene.json").string();
  try {
    load_scene(missing);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing + ": cannot open for reading: No such file"),
              std::string::npos)
        << e.what();
  }
}

TEST(Scene, MoreErrorsNameThePath) {
  {
    const std::string two = R"({"dimension": 2, "shape": )";
    EXPECT_NE(error_of(two + R"({"ball": {"center": [1, "x"], "radius": 1}}})")
                  .find("shape.ball.center[1]: must be a number or an interval"),
              std::string::npos);
    EXPECT_NE(error_of(two + R"({"ball": {"center": [1, [2]], "radius": 1}}})")
                  .find("shape.ball.center[1]: must be a number or an interval [lo, hi], got an "
                        "array of 1"),
              std::string::npos);
    EXPECT_NE(error_of(two + R"({"union": [{"ball": {"center": [1, 1], "radius": 1}}, 3]}})")
                  .find("shape.union[1]: a shape must be an object"),
              std::string::npos);
    EXPECT_NE(error_of(two + R"({"union": {"ball": {"center": [1, 1], "radius": 1}}}})")
                  .find("shape.union: must be an array of shapes, got an object"),
              std::string::npos);
    EXPECT_NE(
        error_of(
            two +
            R"({"rotate": {"degrees": 30, "axis": [0, 0, 1], "shape": {"ball": {"center": [1, 1], "radius": 1}}}}})")
            .find("shape.rotate.axis: unknown key (expected degrees, shape)"),
        std::string::npos);
    EXPECT_NE(error_of(two + R"({"complement": {"box": {"center": [1, 1], "half": [1, -1]}}}})")
                  .find("shape.complement.box.half[1]: must be >= 0, got -1"),
              std::string::npos);
    EXPECT_NE(
        error_of(two + R"({"ball": {"center": [1, 1], "radius": 1}}, "colour": "red"})")
            .find("colour: unknown key (expected dimension, shape, domain, description, expect)"),
        std::string::npos);
    EXPECT_NE(error_of(R"({"dimension": 2.5, "shape": {}})")
                  .find("dimension: must be an integer from 1 to 4, got a number"),
              std::string::npos);
    EXPECT_NE(
        error_of(
            R"({"dimension": 4, "shape": {"rotate": {"degrees": 1, "shape": {"ball": {"center": [0,0,0,0], "radius": 1}}}}})")
            .find("shape.rotate: rotate is defined in 2 and 3 dimensions"),
        std::string::npos);
    EXPECT_NE(
        error_of(
            two +
            R"({"offset": {"by": -1, "shape": {"union": [{"ball": {"center": [1, 1], "radius": 1}}, {"ball": {"center": [3, 1], "radius": 1}}]}}}})")
            .find("shape.offset.by: cannot erode (by < 0)"),
        std::string::npos);
    EXPECT_NE(error_of(two + R"({"ball": {"center": [1, 1], "radius": [0, 1]}}})")
                  .find("shape.ball.radius: must be > 0, got [0, 1]"),
              std::string::npos);
    EXPECT_NE(error_of("").find("t.json:1:1: malformed JSON"), std::string::npos) << error_of("");
  }
}

// The parser's shape is the builders' shape: same tape, same values, bit for bit.
TEST(Scene, ParsedShapeEqualsTheBuiltOne) {
  const auto parsed = std::get<Scene<3>>(load_scene((kExamples / "csg.json").string())).shape;
  const Shape<3> built = unite<3>(
      {ball<3>(IBox<3>{{8.0, 8.0, 8.0}}, 5.0),
       translate<3>(rounded_box<3>(IBox<3>{{8.0, 8.0, 8.0}}, IBox<3>{{2.0, 2.0, 2.0}}, 0.5),
                    IBox<3>{{3.0, 0.0, 0.0}})});
  ASSERT_EQ(parsed.tape().size(), built.tape().size());
  for (double x = 0; x <= 16; x += 0.37) {
    const IBox<3> b{{Interval(x, x + 0.5), Interval(8.0, 8.25), Interval(7.0, 9.0)}};
    const Interval p = parsed.eval(b), q = built.eval(b);
    EXPECT_EQ(p.lo, q.lo);
    EXPECT_EQ(p.hi, q.hi);
  }
}

TEST(Scene, IntervalScalarsAreTolerances) {
  const auto s = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [[7.9, 8.1], 8, 8], "radius": [4.9, 5.1]}}})",
      "t");
  const Interval at_centre = s.shape.eval(IBox<3>{{8.0, 8.0, 8.0}});
  EXPECT_LE(at_centre.lo, -5.1);
  EXPECT_GE(at_centre.hi, -4.9);
  // On the nominal surface the tolerance leaves the sign open.
  const Interval on_surface = s.shape.eval(IBox<3>{{13.0, 8.0, 8.0}});
  EXPECT_LT(on_surface.lo, 0.0);
  EXPECT_GT(on_surface.hi, 0.0);
}

TEST(Scene, RotationIsCounterclockwiseAndRightHanded) {
  // A small ball at (4, 0) rotated by 90°: 2-D counterclockwise puts it at (0, 4).
  const auto s2 = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"rotate": {"degrees": 90, "shape": {"ball": {"center": [4, 0], "radius": 1}}}}})",
      "t");
  EXPECT_NEAR(s2.shape.eval(Vec<2>{{0.0, 4.0}}), -1.0, 1e-12);
  EXPECT_NEAR(s2.shape.eval(Vec<2>{{0.0, -4.0}}), 7.0, 1e-12);
  // 3-D about +z by 90° (right-hand rule): (4, 0, 0) → (0, 4, 0).
  const auto s3 = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"rotate": {"axis": [0, 0, 2], "degrees": 90, "shape": {"ball": {"center": [4, 0, 0], "radius": 1}}}}})",
      "t");
  EXPECT_NEAR(s3.shape.eval(Vec<3>{{0.0, 4.0, 0.0}}), -1.0, 1e-12);
  // Multiples of 90° are exact: the interval at the centre is a point.
  const Interval c = s3.shape.eval(IBox<3>{{0.0, 4.0, 0.0}});
  EXPECT_EQ(c.lo, -1.0);
  EXPECT_EQ(c.hi, -1.0);
}

TEST(Scene, UniformScaleIsExactAndPerAxisScaleIsWeak) {
  const auto uniform = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"scale": {"by": 2, "shape": {"ball": {"center": [1, 1], "radius": 1}}}}})",
      "t");
  EXPECT_TRUE(uniform.shape.exact());
  EXPECT_NEAR(uniform.shape.eval(Vec<2>{{2.0, 6.0}}), 2.0, 1e-12);  // ball (2, 2) r 2
  const auto same = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"scale": {"by": [2, 2], "shape": {"ball": {"center": [1, 1], "radius": 1}}}}})",
      "t");
  EXPECT_TRUE(same.shape.exact());
  const auto per_axis = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"scale": {"by": [2, 4], "shape": {"ball": {"center": [1, 1], "radius": 1}}}}})",
      "t");
  EXPECT_FALSE(per_axis.shape.exact());
  // An ellipse with semi-axes 2 and 4 at (2, 4): min|s|·h(S⁻¹p) under-reports, never over.
  const double d = per_axis.shape.eval(Vec<2>{{2.0, 10.0}});  // true distance 2
  EXPECT_GT(d, 0.0);
  EXPECT_LE(d, 2.0);
}

TEST(Scene, CertificationFlagsFollowTheTable) {
  const auto flags = [](const char* shape) {
    const auto s =
        parse_scene_as<2>(std::string(R"({"dimension": 2, "shape": )") + shape + "}", "t");
    return std::pair<bool, bool>(s.shape.root().upper, s.shape.root().lower);
  };
  const std::string b1 = R"({"ball": {"center": [0, 0], "radius": 1}})",
                    b2 = R"({"ball": {"center": [3, 0], "radius": 1}})";
  EXPECT_EQ(flags(b1.c_str()), std::make_pair(true, true));
  EXPECT_EQ(flags(("{\"union\": [" + b1 + "," + b2 + "]}").c_str()), std::make_pair(true, false));
  EXPECT_EQ(flags(("{\"intersection\": [" + b1 + "," + b2 + "]}").c_str()),
            std::make_pair(false, true));
  EXPECT_EQ(flags(("{\"difference\": [" + b1 + "," + b2 + "]}").c_str()),
            std::make_pair(false, true));
  EXPECT_EQ(flags(("{\"complement\": {\"union\": [" + b1 + "," + b2 + "]}}").c_str()),
            std::make_pair(false, true));
  EXPECT_EQ(flags(("{\"offset\": {\"by\": 1, \"shape\": " + b1 + "}}").c_str()),
            std::make_pair(true, true));
  EXPECT_EQ(flags(("{\"offset\": {\"by\": -0.5, \"shape\": " + b1 + "}}").c_str()),
            std::make_pair(false, true));
  EXPECT_EQ(
      flags(("{\"offset\": {\"by\": 1, \"shape\": {\"union\": [" + b1 + "," + b2 + "]}}}").c_str()),
      std::make_pair(true, false));
}

TEST(Scene, BoundsOfHandPickedShapes) {
  const auto s = std::get<Scene<3>>(load_scene((kExamples / "bracket.json").string()));
  const Bounds<3> b = s.shape.bounds();
  ASSERT_EQ(b.kind, Bounds<3>::Kind::bounded);
  EXPECT_EQ(b.box.lo[0], 3.0);
  EXPECT_EQ(b.box.hi[0], 37.0);
  EXPECT_EQ(b.box.lo[2], 0.5);
  EXPECT_EQ(b.box.hi[2], 12.0);
  const auto half = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"half_space": {"normal": [0, 1], "offset": 3}}})", "t");
  EXPECT_EQ(half.shape.bounds().kind, Bounds<2>::Kind::unbounded);
  const auto none = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"intersection": [{"ball": {"center": [0, 0], "radius": 1}}, {"ball": {"center": [5, 0], "radius": 1}}]}})",
      "t");
  EXPECT_EQ(none.shape.bounds().kind, Bounds<2>::Kind::empty);
}

}  // namespace
}  // namespace cedar
