// SPEC §9 (docs/format.md "Interchange", OpenVDB): every .vdb cedar writes passes OpenVDB's own
// validator, openvdb::tools::checkLevelSet, read back from the file as a user's program would.
// Checks 1–8 (float values, level-set class, uniform voxels, background ≥ 3 voxels, no active
// tiles, finite values, active values within ±background, inactive values ±background) on every
// grid of every 3-D example and test scene at b = 4, 8, 16 with δ = 3σ; check 9 (the Eikonal
// check: |∇φ|² in [0.5, 1.5] at zero crossings) on CDRs of exact shapes with b ≥ 8 only —
// quantised (small b) or weak (CSG bound) distances are not meant to pass it. Each check is shown
// to bite: a 1-voxel band and cedar's default 2σ fail check 4; distances scaled by 2 pass
// checks 1–8 and fail check 9; a lone active value beyond the band fails check 7.

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Diagnostics.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/io/vdb.hpp"
#include "cedar/scene.hpp"
#include "support/temp_dir.hpp"

namespace cedar::test {
namespace {

namespace fs = std::filesystem;

/// Cell size of the test images: the examples' thinnest feature (1.2 mm) spans ~10 cells.
constexpr double kSigma = 0.25;

/// checkLevelSet(grid, checks) on every grid of the file ("" when all pass), each message
/// prefixed by the grid's name; a file without a float grid is a failure too.
std::string check_file(const std::string& path, std::size_t checks) {
  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  const openvdb::GridPtrVecPtr grids = file.getGrids();
  file.close();
  std::string messages;
  for (const openvdb::GridBase::Ptr& g : *grids) {
    const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    if (!grid) {
      messages += g->getName() + ": not a FloatGrid\n";
      continue;
    }
    const std::string m = openvdb::tools::checkLevelSet(*grid, checks);
    if (!m.empty()) messages += grid->getName() + ": " + m;
  }
  if (grids->empty()) messages += "no grid in the file\n";
  return messages;
}

openvdb::FloatGrid::Ptr read_grid(const std::string& path) {
  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("level_set"));
  file.close();
  return grid;
}

void write_grid(const std::string& path, const openvdb::FloatGrid::Ptr& grid) {
  openvdb::io::File file(path);
  file.write(openvdb::GridCPtrVec{grid});
  file.close();
}

struct Scene3 {
  std::string name;
  Scene<3> scene;
};

/// The 3-D scenes of examples/ and tests/data/.
std::vector<Scene3> scenes() {
  std::vector<Scene3> out;
  for (const char* dir : {"examples", "tests/data"}) {
    for (const auto& e : fs::directory_iterator(fs::path(CEDAR_SOURCE_DIR) / dir)) {
      if (e.path().extension() != ".json") continue;
      AnyScene s = load_scene(e.path().string());
      if (auto* three = std::get_if<Scene<3>>(&s))
        out.push_back({e.path().filename().string(), std::move(*three)});
    }
  }
  std::sort(out.begin(), out.end(),
            [](const Scene3& a, const Scene3& b) { return a.name < b.name; });
  return out;
}

/// The shape's box padded as `cedar make` pads a scene without a domain (the examples' own
/// domains are too tight for δ = 3σ at some σ: that is their business, not the writer's).
Frame<3> frame_of(const Scene<3>& scene, double delta) {
  return frame_around<3>(scene.shape, kSigma, delta + 2 * kSigma);
}

/// The .vdb of the scene's CDR (σ = kSigma, δ = delta_cells·σ, b bits), written by cedar.
std::string export_vdb(const TempDir& dir, const std::string& name, const Scene<3>& scene,
                       double delta_cells, int bits) {
  const double delta = delta_cells * kSigma;
  const Cdr<3> cdr = to_cdr<3>(scene.shape, frame_of(scene, delta), Quant::from_delta(delta, bits));
  const std::string path = dir.file(name + "_b" + std::to_string(bits) + ".vdb");
  write_vdb(path, cdr);
  return path;
}

TEST(VdbCheckLevelSet, EveryExampleAtThreeVoxelsPassesChecks1To8) {
  const TempDir dir("cedar_vdb_validator");
  const std::vector<Scene3> all = scenes();
  ASSERT_GE(all.size(), 5u);  // ball, bracket, csg, tolerance, bracket_sealed
  for (const Scene3& s : all) {
    for (const int bits : {4, 8, 16}) {
      SCOPED_TRACE(s.name + ", b = " + std::to_string(bits));
      EXPECT_EQ(check_file(export_vdb(dir, s.name, s.scene, 3, bits), 8), "");
    }
  }
}

TEST(VdbCheckLevelSet, ExactShapesAtEightBitsAndMorePassTheEikonalCheck) {
  const TempDir dir("cedar_vdb_validator");
  std::vector<Scene3> exact;
  for (Scene3& s : scenes())
    if (s.scene.shape.exact() && s.name != "tolerance.json") exact.push_back(std::move(s));
  // Smooth exact primitives besides the examples' ball.
  for (
      const char* text : {
          R"({"dimension": 3, "shape": {"torus": {"center": [0, 0, 0], "axis": [1, 2, 3], "major": 4, "minor": 1.5}}})",
          R"({"dimension": 3, "shape": {"capsule": {"a": [0, 0, 0], "b": [5, 3, 1], "radius": 2}}})",
          R"({"dimension": 3, "shape": {"rounded_box": {"center": [0, 0, 0], "half": [3, 2, 1], "radius": 1}}})",
      }) {
    exact.push_back({text, parse_scene_as<3>(text, "scene")});
  }
  ASSERT_GE(exact.size(), 4u);
  for (const Scene3& s : exact) {
    ASSERT_TRUE(s.scene.shape.exact()) << s.name;
    for (const int bits : {8, 16}) {
      SCOPED_TRACE(s.name + ", b = " + std::to_string(bits));
      EXPECT_EQ(check_file(export_vdb(dir, "exact", s.scene, 3, bits), 9), "");
    }
  }
}

// ---- the validator bites ------------------------------------------------------------------------

const Scene<3>& ball_scene() {
  static const Scene<3> ball = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})", "ball");
  return ball;
}

TEST(VdbCheckLevelSet, AOneVoxelBandFailsCheck4) {
  const TempDir dir("cedar_vdb_validator");
  const std::string thin = export_vdb(dir, "thin", ball_scene(), 1, 8);
  EXPECT_NE(check_file(thin, 8).find("is less than 3 voxel units"), std::string::npos)
      << check_file(thin, 8);
  // cedar's default δ = 2σ, too: why `convert -o x.vdb` warns below 3 voxels.
  const std::string two = export_vdb(dir, "two", ball_scene(), 2, 8);
  EXPECT_EQ(check_file(two, 8),
            "level_set: The background value (0.5) is less than 3 voxel units\n");
  EXPECT_EQ(check_file(export_vdb(dir, "three", ball_scene(), 3, 8), 8), "");
}

// 3σ in double is not always 3 voxels in the grid: the background is float32, and
// float32(0.9) < 0.9. vdb_delta(σ) (the exact --delta the warning suggests then) is.
TEST(VdbCheckLevelSet, VdbDeltaPassesCheck4WhereThreeSigmaDoesNot) {
  const TempDir dir("cedar_vdb_validator");
  const double sigma = 0.3;
  const Frame<3> frame = frame_around<3>(ball_scene().shape, sigma, 1.5);
  for (const double delta : {3 * sigma, vdb_delta(sigma)}) {
    const Cdr<3> cdr = to_cdr<3>(ball_scene().shape, frame, Quant::from_delta(delta, 8));
    const std::string path = dir.file("ball.vdb");
    write_vdb(path, cdr);
    EXPECT_EQ(check_file(path, 8).empty(), vdb_half_width(cdr) >= kVdbHalfWidth) << delta;
    EXPECT_EQ(check_file(path, 8).empty(), delta != 3 * sigma) << check_file(path, 8);
  }
}

TEST(VdbCheckLevelSet, DistancesScaledByTwoFailOnlyTheEikonalCheck) {
  const TempDir dir("cedar_vdb_validator");
  const std::string good = export_vdb(dir, "ball", ball_scene(), 3, 16);
  ASSERT_EQ(check_file(good, 9), "");
  openvdb::FloatGrid::Ptr grid = read_grid(good);
  ASSERT_TRUE(grid);
  for (auto it = grid->beginValueAll(); it; ++it) it.setValue(2 * *it);
  openvdb::tools::changeBackground(grid->tree(), 2 * grid->background());
  write_grid(dir.file("steep.vdb"), grid);
  EXPECT_EQ(check_file(dir.file("steep.vdb"), 8), "");
  EXPECT_NE(check_file(dir.file("steep.vdb"), 9).find("outside the range of NormGrad"),
            std::string::npos)
      << check_file(dir.file("steep.vdb"), 9);
}

TEST(VdbCheckLevelSet, AnActiveValueBeyondTheBandFailsCheck7) {
  const TempDir dir("cedar_vdb_validator");
  openvdb::FloatGrid::Ptr grid = read_grid(export_vdb(dir, "ball", ball_scene(), 3, 8));
  ASSERT_TRUE(grid);
  auto it = grid->beginValueOn();
  ASSERT_TRUE(it);
  it.setValue(2 * grid->background());
  write_grid(dir.file("wide.vdb"), grid);
  EXPECT_NE(check_file(dir.file("wide.vdb"), 8).find("outside the value range"), std::string::npos)
      << check_file(dir.file("wide.vdb"), 8);
}

}  // namespace
}  // namespace cedar::test

namespace cedar::test {
namespace {

// Issue 12's acceptance: `cedar make examples/ball.json --res 8 -o k.vdb` with no option passes
// checkLevelSet, all nine checks (make's default δ for .vdb output is 3σ, vdb_delta), while the
// same through a .cedar made with the study's default δ = 2σ fails check 4 and warns.
TEST(VdbCheckLevelSet, MakeWritesAValidLevelSetWithNoOption) {
  const TempDir dir("vdb_make");
  const std::string ball = std::string(CEDAR_SOURCE_DIR) + "/examples/ball.json";
  const std::string vdb = dir.file("k.vdb"), log = dir.file("log.txt");
  ASSERT_EQ(std::system((std::string(CEDAR_CLI_PATH) + " make " + ball + " --res 8 -o " + vdb +
                         " > " + log + " 2>&1")
                            .c_str()),
            0);
  EXPECT_EQ(check_file(vdb, 9), "");
  const std::string cedar = dir.file("k.cedar"), via = dir.file("via.vdb");
  ASSERT_EQ(std::system((std::string(CEDAR_CLI_PATH) + " make " + ball + " --res 8 -o " + cedar +
                         " > /dev/null && " + CEDAR_CLI_PATH + " convert " + cedar + " -o " + via +
                         " > " + log + " 2>&1")
                            .c_str()),
            0);
  EXPECT_NE(check_file(via, 9).find("less than 3 voxel units"), std::string::npos);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("cedar: warning: " + via + ": the level set's band is 2 voxels"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace cedar::test
