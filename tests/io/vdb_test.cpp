// SPEC §9, §3.1: OpenVDB level sets (include/cedar/io/vdb.hpp). Round trips of 3-D CDRs with
// b ∈ {2, 8, 16} to the same native bytes; the grid as OpenVDB itself reads it (class, voxel
// size, background, cell centres on voxel indices, values γ·u); a sphere made by OpenVDB's own
// createLevelSetSphere imports into a CDR that is valid for the exact ball (and the check bites
// when the sphere is not the ball); malformed and unsuitable files rejected clearly.

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "cedar/io/vdb.hpp"
#include "io/volume_fixtures.hpp"

namespace cedar::test {
namespace {

struct TempDir {
  std::filesystem::path path;
  // One directory per test and process: ctest runs the tests of this file in parallel.
  TempDir()
      : path(std::filesystem::temp_directory_path() /
             ("cedar_vdb_test_" +
              std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
              std::to_string(::getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

std::string io_read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_grid(const std::string& path, openvdb::GridBase::Ptr grid) {
  openvdb::io::File file(path);
  file.write(openvdb::GridPtrVec{grid});
  file.close();
}

TEST(Vdb, RoundTripCdr3D) {
  const TempDir dir;
  for (const AnyImage& image : test_images<3>()) {
    if (image.index() < 8) continue;
    SCOPED_TRACE(describe_with_bits(image));
    const Cdr<3>& cdr = std::get<Cdr<3>>(image);
    write_vdb(dir.file("k.vdb"), cdr);
    const Cdr<3> back = read_vdb(dir.file("k.vdb"));
    EXPECT_TRUE(encode_native<3>(back) == encode_native<3>(cdr)) << "native bytes differ";
    // Same image, same bytes (OpenVDB's random file UUID is replaced by a content hash).
    write_vdb(dir.file("again.vdb"), cdr);
    EXPECT_TRUE(io_read(dir.file("k.vdb")) == io_read(dir.file("again.vdb")));
  }
}

// The .vdb-friendly δ (vdb.hpp): the smallest float32 f with f / σ ≥ 3 in double, for dyadic
// and non-dyadic σ; vdb_half_width is what checkLevelSet computes from the written grid.
TEST(Vdb, DeltaForThreeVoxelsIsTheSmallestFloatThatGivesThem) {
  std::mt19937_64 rng = rng_for(0x7db3);
  std::vector<double> sigmas = {0.125, 0.25, 0.3, 0.1, 1.0 / 3, 0.7, 1e-3, 17.0};
  std::uniform_real_distribution<double> log_sigma(-8, 4);
  for (int i = 0; i < 200; ++i) sigmas.push_back(std::exp2(log_sigma(rng)));
  for (const double sigma : sigmas) {
    SCOPED_TRACE("sigma " + std::to_string(sigma) + ", " + seed_note());
    const double d = vdb_delta(sigma);
    const float f = static_cast<float>(d);
    ASSERT_EQ(static_cast<double>(f), d) << "not a float32 value";
    EXPECT_GE(d / sigma, 3.0);
    EXPECT_LT(static_cast<double>(std::nextafter(f, 0.0f)) / sigma, 3.0) << "not the smallest";
  }
  // 3σ itself is not enough for σ = 0.3: float32(0.9) < 0.9.
  EXPECT_LT(static_cast<double>(static_cast<float>(0.9)) / 0.3, 3.0);
  EXPECT_GT(vdb_delta(0.3), 0.9);
  const Cdr<3> cdr = to_cdr<3>(test_ball<3>(), test_frame<3>(0.5), Quant::from_delta(1.5, 8));
  EXPECT_EQ(vdb_half_width(cdr), 3.0);
}

TEST(Vdb, GridAsOpenVdbReadsIt) {
  const TempDir dir;
  const Cdr<3> cdr = std::get<Cdr<3>>(test_images<3>()[3]);  // b = 8
  write_vdb(dir.file("k.vdb"), cdr);
  openvdb::initialize();
  openvdb::io::File file(dir.file("k.vdb"));
  file.open();
  const openvdb::FloatGrid::Ptr grid =
      openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("level_set"));
  file.close();
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(grid->voxelSize()[0], cdr.frame.sigma);
  EXPECT_EQ(grid->background(), static_cast<float>(cdr.quant.delta()));
  const auto acc = grid->getConstAccessor();
  std::int64_t active = 0;
  for_each_cell<3>(cdr.frame, 0, [&](const Index<3>& p) {
    const openvdb::Coord c(static_cast<int>(p[0]), static_cast<int>(p[1]), static_cast<int>(p[2]));
    const std::int32_t u = cdr.grid.get(p);
    const float expect = static_cast<float>(cdr.quant.gamma * u);
    ASSERT_EQ(acc.getValue(c), expect) << cell_text<3>(p, cdr.frame.centre_point(p), u);
    ASSERT_EQ(acc.isValueOn(c), std::abs(u) < cdr.quant.m);
    active += acc.isValueOn(c) ? 1 : 0;
    // The voxel's world position is the cell centre.
    const openvdb::Vec3d w = grid->indexToWorld(c);
    const Vec<3> centre = cdr.frame.centre_point(p);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(w[i], centre[i]);
  });
  EXPECT_GT(active, 0);
  EXPECT_EQ(static_cast<std::int64_t>(grid->activeVoxelCount()), active);
}

/// Every value of a tree — voxels and tiles of every level — as (level, bounding box, value,
/// active), in the tree's own order: two trees with the same list have the same structure.
std::vector<std::string> tree_items(const openvdb::FloatTree& tree) {
  std::vector<std::string> items;
  for (auto it = tree.cbeginValueAll(); it; ++it) {
    const openvdb::CoordBBox box = it.getBoundingBox();
    char text[160];
    std::snprintf(text, sizeof text, "%u %d %d %d %d %d %d %a %d", it.getLevel(), box.min()[0],
                  box.min()[1], box.min()[2], box.max()[0], box.max()[1], box.max()[2],
                  static_cast<double>(*it), it.isValueOn() ? 1 : 0);
    items.emplace_back(text);
  }
  return items;
}

TEST(Vdb, TreeIsTheOneCellByCellWritingGives) {
  // write_vdb builds the tree tile by tile (uniform +m tiles skipped, uniform −m tiles as one
  // inactive tile). The oracle sets every cell (−m: inactive −δ, else active γ·u unless +m) and
  // prunes: both trees must be the same, on grids whose sizes are not multiples of 8 (partial
  // tiles at the faces) and with uniform ±m tiles and chunks inside.
  const TempDir dir;
  std::mt19937_64 rng = rng_for(19);
  const int trials = static_cast<int>(cases(2, 8));
  for (int trial = 0; trial < trials; ++trial) {
    SCOPED_TRACE(seed_note() + ", trial " + std::to_string(trial));
    std::uniform_int_distribution<std::int64_t> side(40, 110);
    const Index<3> size{side(rng), side(rng), trial == 0 ? 64 : side(rng)};
    const std::int32_t m = 127;
    Cdr<3> cdr;
    cdr.frame = Frame<3>::make(0.25, Vec<3>{-1, 0, 0.5}, size);
    cdr.quant = Quant::make(0.5 / m, m, 8);
    cdr.surround = m;
    cdr.grid = Grid<3>(size, Grid<3>::width_for(m), m);
    // A ball of −m inside, a band of values around its surface, +m outside.
    const double r = 0.35 * static_cast<double>(std::min({size[0], size[1], size[2]})) + 2;
    std::uniform_int_distribution<std::int32_t> noise(-3, 3);
    for_each_cell<3>(cdr.frame, 0, [&](const Index<3>& p) {
      double d2 = 0;
      for (int i = 0; i < 3; ++i) d2 += std::pow(static_cast<double>(p[i]) - 0.5 * size[i], 2);
      const double d = std::sqrt(d2) - r;
      const std::int32_t u = d < -4  ? -m
                             : d > 4 ? m
                                     : static_cast<std::int32_t>(d * 20) + noise(rng);
      cdr.grid.set(p, u);
    });
    // Through NRRD: its import stores each tile of equal values uniform (Grid::set does not).
    cdr = std::get<Cdr<3>>(decode_nrrd(encode_nrrd(AnyImage(cdr)), "t.nrrd"));
    std::int64_t inside_tiles = 0;
    const Index<3> tiles = cdr.grid.tile_counts();
    for (std::int64_t z = 0; z < tiles[2]; ++z)
      for (std::int64_t y = 0; y < tiles[1]; ++y)
        for (std::int64_t x = 0; x < tiles[0]; ++x) {
          const Index<3> t{x, y, z};
          inside_tiles += cdr.grid.tile_uniform(t) && cdr.grid.tile_value(t) == -m ? 1 : 0;
        }
    EXPECT_GT(inside_tiles, 0) << "no uniform -m tile: the test would not test them";
    write_vdb(dir.file("t.vdb"), cdr, trial % 3);
    openvdb::initialize();
    openvdb::io::File file(dir.file("t.vdb"));
    file.open();
    const openvdb::FloatGrid::Ptr got =
        openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("level_set"));
    file.close();
    ASSERT_TRUE(got);
    const float delta = static_cast<float>(cdr.quant.delta());
    openvdb::FloatGrid::Ptr want = openvdb::FloatGrid::create(delta);
    auto acc = want->getAccessor();
    for_each_cell<3>(cdr.frame, 0, [&](const Index<3>& p) {
      const openvdb::Coord c(static_cast<int>(p[0]), static_cast<int>(p[1]),
                             static_cast<int>(p[2]));
      const std::int32_t u = cdr.grid.get(p);
      if (u == -m) acc.setValueOff(c, -delta);
      if (std::abs(u) < m) acc.setValueOn(c, static_cast<float>(cdr.quant.gamma * u));
    });
    want->tree().prune();
    const std::vector<std::string> a = tree_items(got->tree()), b = tree_items(want->tree());
    EXPECT_EQ(a.size(), b.size());
    EXPECT_TRUE(a == b);
    EXPECT_EQ(got->tree().leafCount(), want->tree().leafCount());
  }
}

TEST(Vdb, OpenVdbSphereImportsValid) {
  const TempDir dir;
  openvdb::initialize();
  // OpenVDB's own sphere: radius 5 at (8, 8, 8), voxel 0.25, half width 3 voxels.
  openvdb::FloatGrid::Ptr sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
      5.0f, openvdb::Vec3f(8, 8, 8), 0.25f, 3.0f);
  sphere->setName("sphere");
  write_grid(dir.file("s.vdb"), sphere);
  for (const int bits : {2, 8, 16}) {
    SCOPED_TRACE("b = " + std::to_string(bits));
    VolumeReadOptions r;
    r.bits = bits;
    const Cdr<3> cdr = read_vdb(dir.file("s.vdb"), r);
    EXPECT_EQ(cdr.frame.sigma, 0.25);
    EXPECT_EQ(cdr.quant.delta(), 0.5);
    EXPECT_EQ(cdr.surround, cdr.quant.m);
    const CheckReport report = check_against_ball<3>(cdr);
    EXPECT_GT(report.checked, 0u);
    EXPECT_EQ(report.violated, 0u) << report.first;
    EXPECT_EQ(report.undecided, 0u);
  }
  // The same sphere checked against a ball it is not (radius 5.1): the check bites.
  openvdb::FloatGrid::Ptr bigger = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
      5.1f, openvdb::Vec3f(8, 8, 8), 0.25f, 3.0f);
  write_grid(dir.file("b.vdb"), bigger);
  EXPECT_GT(check_against_ball<3>(read_vdb(dir.file("b.vdb"))).violated, 0u);
  // --grid picks by name; a wrong name lists the grids.
  VolumeReadOptions named;
  named.grid = "sphere";
  EXPECT_NO_THROW((void)read_vdb(dir.file("s.vdb"), named));
  named.grid = "nope";
  try {
    (void)read_vdb(dir.file("s.vdb"), named);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--grid: no grid named 'nope' (the file has: sphere)"),
              std::string::npos)
        << e.what();
  }
}

void expect_error(const std::string& path, const std::string& fragment,
                  const VolumeReadOptions& r = {}) {
  try {
    (void)read_vdb(path, r);
    FAIL() << path << " accepted; expected '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Vdb, MalformedAndUnsuitableFilesAreRejected) {
  const TempDir dir;
  openvdb::initialize();
  expect_error(dir.file("missing.vdb"), "missing.vdb: cannot open");
  expect_error(dir.path.string(), ": cannot read: not a regular file");
  { std::ofstream(dir.file("junk.vdb")) << "this is not a vdb file at all"; }
  expect_error(dir.file("junk.vdb"), "junk.vdb: cannot read: OpenVDB:");
  // Truncated copy of a valid file.
  const Cdr<3> cdr = std::get<Cdr<3>>(test_images<3>()[3]);
  write_vdb(dir.file("k.vdb"), cdr);
  std::filesystem::copy_file(dir.file("k.vdb"), dir.file("t.vdb"));
  std::filesystem::resize_file(dir.file("t.vdb"),
                               std::filesystem::file_size(dir.file("t.vdb")) / 2);
  EXPECT_THROW((void)read_vdb(dir.file("t.vdb")), Error);
  // A fog volume, an empty level set, a rotated transform, no float grid.
  openvdb::FloatGrid::Ptr fog = openvdb::FloatGrid::create(0.0f);
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->tree().setValueOn(openvdb::Coord(1, 2, 3), 1.0f);
  write_grid(dir.file("fog.vdb"), fog);
  expect_error(dir.file("fog.vdb"), "not a level set");
  openvdb::FloatGrid::Ptr empty = openvdb::FloatGrid::create(1.0f);
  write_grid(dir.file("empty.vdb"), empty);
  expect_error(dir.file("empty.vdb"), "no active voxels");
  openvdb::FloatGrid::Ptr rotated = openvdb::FloatGrid::create(1.0f);
  rotated->tree().setValueOn(openvdb::Coord(0, 0, 0), 0.0f);
  openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(0.5);
  xf->postRotate(0.3, openvdb::math::Z_AXIS);
  rotated->setTransform(xf);
  write_grid(dir.file("rot.vdb"), rotated);
  expect_error(dir.file("rot.vdb"), "cedar needs a uniform scale and a translation");
  openvdb::Int32Grid::Ptr ints = openvdb::Int32Grid::create(0);
  write_grid(dir.file("int.vdb"), ints);
  expect_error(dir.file("int.vdb"), "no float grid");
  // Exporting what a .vdb cannot hold exactly.
  Cdr<3> wide = cdr;
  wide.quant = Quant::make(cdr.quant.gamma / 65536, std::int64_t{1} << 22, 24);
  wide.surround = wide.quant.m;
  try {
    write_vdb(dir.file("w.vdb"), wide);
    FAIL() << "m = 2^22 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("w.vdb: m = 4194304"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("w.vdb")));
}

// Issue 11: the cedar keys in the grid's metadata are not taken on trust. cedar's own grid
// carries cedar_checksum; a changed key, an unknown cedar_ key or a non-string cedar_ value is
// refused; metadata of other tools (Houdini, Blender) is ignored.
TEST(Vdb, CedarMetadataIsCheckedOtherMetadataIgnored) {
  const TempDir dir;
  openvdb::initialize();
  const Cdr<3> cdr = std::get<Cdr<3>>(test_images<3>()[3]);
  write_vdb(dir.file("k.vdb"), cdr);
  const auto grid_of = [&] {
    openvdb::io::File file(dir.file("k.vdb"));
    file.open();
    openvdb::GridBase::Ptr g = file.readGrid("level_set");
    file.close();
    return g;
  };
  ASSERT_EQ(grid_of()->metaValue<std::string>("cedar_checksum").size(), 16u);
  const auto with = [&](const std::string& name, auto change) {
    openvdb::GridBase::Ptr g = grid_of();
    change(*g);
    write_grid(dir.file(name), g);
    return dir.file(name);
  };
  const std::string flipped = with("s.vdb", [&](openvdb::GridBase& g) {
    g.removeMeta("cedar_surround");
    g.insertMeta("cedar_surround", openvdb::StringMetadata(std::to_string(-cdr.quant.m)));
  });
  expect_error(flipped, "s.vdb: cedar_checksum: mismatch");
  expect_error(with("u.vdb",
                    [](openvdb::GridBase& g) {
                      g.insertMeta("cedar_colour", openvdb::StringMetadata("red"));
                    }),
               "u.vdb: cedar_colour: unknown cedar key");
  expect_error(
      with("i.vdb",
           [](openvdb::GridBase& g) { g.insertMeta("cedar_layer", openvdb::Int32Metadata(3)); }),
      "i.vdb: grid level_set: cedar_layer: cedar metadata must be strings, got a int32");
  const std::string other = with("o.vdb", [](openvdb::GridBase& g) {
    g.insertMeta("houdini_name", openvdb::StringMetadata("surface"));
    g.insertMeta("blender_layer", openvdb::Int32Metadata(2));
  });
  EXPECT_TRUE(encode_native<3>(read_vdb(other)) == encode_native<3>(cdr));
}

}  // namespace
}  // namespace cedar::test
