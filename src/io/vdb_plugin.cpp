// The OpenVDB plugin libcedar_vdb.so (src/io/vdb_plugin_abi.h): the part of SPEC §9's .vdb
// import / export that touches OpenVDB, behind a C table. src/io/vdb.cpp (in libcedar) does the
// rest: the quantisation, the cedar keys, the checks of the sample ↔ image mapping (volume.cpp),
// the deterministic UUID and the atomic write. Messages are vdb.cpp's, without the file name.
// Checked: OpenVDB 10's headers compile warning-free and run correctly under cedar_fp's
// -frounding-math, so this file keeps the library's flags (the accuracy study's rows,
// experiments/openvdb_ball_plugin.cpp, are built without them).

#include <openvdb/io/File.h>
#include <openvdb/math/Maps.h>
#include <openvdb/openvdb.h>

#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>
#include <string>
#include <vector>

#include "vdb_plugin_abi.h"

extern "C" {
// experiments/openvdb_ball_plugin.cpp
int cedar_vdb_plugin_ball(double radius, const double centre[3], double sigma, double half_width,
                          const char* file, cedar_vdb_ball* out, char* error, size_t error_size);
void cedar_vdb_plugin_ball_free(cedar_vdb_ball* ball);
}

struct cedar_vdb_reader {
  openvdb::FloatGrid::Ptr grid;
  std::string name;  // getName() returns a copy: read_name's pointer points here
  std::vector<std::string> keys, values;  // the cedar_ metadata, prefix removed, sorted by key
};

namespace {

/// The message of a failure (thrown inside this file, caught at the C boundary).
struct Failure {
  std::string what;
};

[[noreturn]] void fail(const std::string& what) {
  throw Failure{what};
}

void initialize() {
  static const bool once = [] {
    openvdb::initialize();
    return true;
  }();
  (void)once;
}

void copy_error(const std::string& what, char* error, std::size_t error_size) {
  if (error_size == 0) return;
  const std::size_t n = std::min(what.size(), error_size - 1);
  std::memcpy(error, what.data(), n);
  error[n] = '\0';
}

/// Runs f, turning a Failure into its message and any other exception into "<context>: OpenVDB:
/// <what>" (vdb.cpp's "cannot read: OpenVDB: …" and "cannot write: OpenVDB: …").
template <class F>
int guarded(const char* context, char* error, std::size_t error_size, F&& f) {
  try {
    f();
    return 0;
  } catch (const Failure& e) {
    copy_error(e.what, error, error_size);
  } catch (const std::exception& e) {
    copy_error(std::string(context) + ": OpenVDB: " + e.what(), error, error_size);
  } catch (...) {
    copy_error(std::string(context) + ": OpenVDB: unknown exception", error, error_size);
  }
  return 1;
}

const char* version() {
  static const std::string v = openvdb::getLibraryAbiVersionString();
  return v.c_str();
}

int write_grid(const cedar_vdb_write_args* a, char* error, std::size_t error_size) {
  return guarded("cannot write", error, error_size, [&] {
    initialize();
    const float delta = a->delta;
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(delta);
    grid->setName("level_set");
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setSaveFloatAsHalf(false);
    openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(a->sigma);
    xf->postTranslate(openvdb::Vec3d(a->origin[0] + 0.5 * a->sigma, a->origin[1] + 0.5 * a->sigma,
                                     a->origin[2] + 0.5 * a->sigma));
    grid->setTransform(xf);
    for (std::size_t k = 0; k < a->key_count; ++k)
      grid->insertMeta(std::string("cedar_") + a->keys[k], openvdb::StringMetadata(a->values[k]));
    // Cell by cell: +m is the background (nothing set), −m inactive −δ, any other u active γ·u.
    // A cedar tile is an OpenVDB leaf (8³ at multiples of 8): a uniform +m tile sets nothing, and
    // a uniform −m tile inside the grid is an inactive −δ tile at the leaf level — what its 512
    // inactive −δ voxels become in prune() below, so the tree is the same.
    auto acc = grid->getAccessor();
    const std::int32_t m = a->m;
    const auto set = [&](const openvdb::Coord& c, std::int32_t u) {
      if (u == m) return;  // the background
      if (u == -m) {
        acc.setValueOff(c, -delta);
      } else {
        acc.setValueOn(c, static_cast<float>(a->gamma * u));
      }
    };
    std::array<std::int32_t, 512> values{};
    std::int64_t t[3];
    for (t[2] = 0; t[2] < a->tiles[2]; ++t[2]) {
      for (t[1] = 0; t[1] < a->tiles[1]; ++t[1]) {
        for (t[0] = 0; t[0] < a->tiles[0]; ++t[0]) {
          bool whole = true;
          for (int i = 0; i < 3; ++i) whole = whole && (t[i] + 1) * 8 <= a->size[i];
          std::int32_t fill = 0;
          const bool uniform = a->tile(a->tile_context, t, values.data(), &fill) != 0;
          if (uniform && fill == m) continue;
          const openvdb::Coord base(static_cast<openvdb::Int32>(t[0] * 8),
                                    static_cast<openvdb::Int32>(t[1] * 8),
                                    static_cast<openvdb::Int32>(t[2] * 8));
          if (uniform && fill == -m && whole) {
            grid->tree().addTile(1, base, -delta, false);
            continue;
          }
          for (int c = 0; c < 512; ++c) {
            const openvdb::Coord p = base.offsetBy(c & 7, (c >> 3) & 7, c >> 6);
            if (p[0] >= a->size[0] || p[1] >= a->size[1] || p[2] >= a->size[2]) continue;
            set(p, uniform ? fill : values[static_cast<std::size_t>(c)]);
          }
        }
      }
    }
    grid->tree().prune();  // uniform inactive −δ leaves become tiles (values unchanged)
    openvdb::io::File file(a->path);
    file.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    file.write(openvdb::GridCPtrVec{grid});
    file.close();
  });
}

/// The class, transform and metadata checks of cedar's import (include/cedar/io/vdb.hpp).
void check_grid(const openvdb::FloatGrid& grid, cedar_vdb_reader& r) {
  if (grid.getGridClass() == openvdb::GRID_FOG_VOLUME ||
      grid.getGridClass() == openvdb::GRID_STAGGERED)
    fail("grid " + grid.getName() + ": class " +
         openvdb::GridBase::gridClassToString(grid.getGridClass()) +
         ", not a level set (signed distances)");
  const openvdb::math::Transform& xf = grid.transform();
  const std::string map = xf.baseMap()->type();
  if (!xf.isLinear() || !xf.hasUniformScale() ||
      (map != openvdb::math::UniformScaleMap::mapType() &&
       map != openvdb::math::UniformScaleTranslateMap::mapType() &&
       map != openvdb::math::ScaleMap::mapType() &&
       map != openvdb::math::ScaleTranslateMap::mapType() &&
       map != openvdb::math::TranslationMap::mapType())) {
    fail("grid " + grid.getName() + ": transform " + map +
         ": cedar needs a uniform scale and a translation (no rotation, no frustum)");
  }
  // Volume keys: the grid's cedar_ string metadata (cedar's own file) or none (foreign).
  std::map<std::string, std::string> keys;
  for (auto it = grid.beginMeta(); it != grid.endMeta(); ++it) {
    if (it->first.rfind("cedar_", 0) != 0) continue;  // other metadata: the writer's business
    if (!it->second || it->second->typeName() != "string") {
      fail("grid " + grid.getName() + ": " + it->first +
           ": cedar metadata must be strings, got a " +
           (it->second ? it->second->typeName() : std::string("null")));
    }
    keys[it->first.substr(6)] = it->second->str();
  }
  for (auto& [key, value] : keys) {
    r.keys.push_back(key);
    r.values.push_back(value);
  }
}

cedar_vdb_reader* read_open(const char* path, const char* grid_name, char* error,
                            std::size_t error_size) {
  auto r = std::make_unique<cedar_vdb_reader>();
  const int rc = guarded("cannot read", error, error_size, [&] {
    initialize();
    const std::string wanted = grid_name;
    openvdb::io::File file(path);
    file.open(false);
    openvdb::GridBase::Ptr chosen;
    std::string names;
    for (auto it = file.beginName(); it != file.endName(); ++it)
      names += (names.empty() ? "" : ", ") + *it;
    if (!wanted.empty()) {
      if (!file.hasGrid(wanted))
        fail("--grid: no grid named '" + wanted + "' (the file has: " + names + ")");
      chosen = file.readGrid(wanted);
      if (!chosen->isType<openvdb::FloatGrid>())
        fail("--grid " + wanted + ": a " + chosen->valueType() + " grid, not a float grid");
    } else {
      const openvdb::GridPtrVecPtr grids = file.getGrids();
      for (const openvdb::GridBase::Ptr& g : *grids) {
        if (g->isType<openvdb::FloatGrid>()) {
          chosen = g;
          break;
        }
      }
      if (!chosen) fail("no float grid (a level set) in the file (grids: " + names + ")");
    }
    file.close();
    r->grid = openvdb::gridPtrCast<openvdb::FloatGrid>(chosen);
    r->name = r->grid->getName();
    check_grid(*r->grid, *r);
  });
  return rc == 0 ? r.release() : nullptr;
}

const char* read_name(const cedar_vdb_reader* r) {
  return r->name.c_str();
}

double read_voxel_size(const cedar_vdb_reader* r) {
  return r->grid->transform().voxelSize()[0];
}

std::size_t read_key_count(const cedar_vdb_reader* r) {
  return r->keys.size();
}

const char* read_key(const cedar_vdb_reader* r, std::size_t i) {
  return r->keys[i].c_str();
}

const char* read_value(const cedar_vdb_reader* r, std::size_t i) {
  return r->values[i].c_str();
}

int read_active_box(const cedar_vdb_reader* r, std::int32_t min[3], std::int32_t max[3]) {
  const openvdb::CoordBBox box = r->grid->evalActiveVoxelBoundingBox();
  if (box.empty()) return 0;
  for (int i = 0; i < 3; ++i) {
    min[i] = box.min()[i];
    max[i] = box.max()[i];
  }
  return 1;
}

int read_dense(const cedar_vdb_reader* r, const std::int32_t lo[3], const std::int64_t size[3],
               unsigned char* out, char* error, std::size_t error_size) {
  return guarded("cannot read", error, error_size, [&] {
    const auto acc = r->grid->getConstAccessor();
    std::size_t k = 0;
    for (std::int64_t z = 0; z < size[2]; ++z)
      for (std::int64_t y = 0; y < size[1]; ++y)
        for (std::int64_t x = 0; x < size[0]; ++x, k += 4) {
          const openvdb::Coord c(lo[0] + static_cast<openvdb::Int32>(x),
                                 lo[1] + static_cast<openvdb::Int32>(y),
                                 lo[2] + static_cast<openvdb::Int32>(z));
          const std::uint32_t bits = std::bit_cast<std::uint32_t>(acc.getValue(c));
          for (int b = 0; b < 4; ++b)
            out[k + static_cast<std::size_t>(b)] =
                static_cast<unsigned char>((bits >> (8 * b)) & 0xFF);
        }
  });
}

void index_to_world(const cedar_vdb_reader* r, const double index[3], double world[3]) {
  const openvdb::Vec3d w =
      r->grid->transform().indexToWorld(openvdb::Vec3d(index[0], index[1], index[2]));
  for (int i = 0; i < 3; ++i) world[i] = w[i];
}

void read_close(cedar_vdb_reader* r) {
  delete r;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const cedar_vdb_plugin_api* cedar_vdb_plugin() {
  static const cedar_vdb_plugin_api api = {CEDAR_VDB_PLUGIN_ABI,
                                           version,
                                           write_grid,
                                           read_open,
                                           read_name,
                                           read_voxel_size,
                                           read_key_count,
                                           read_key,
                                           read_value,
                                           read_active_box,
                                           read_dense,
                                           index_to_world,
                                           read_close,
                                           cedar_vdb_plugin_ball,
                                           cedar_vdb_plugin_ball_free};
  return &api;
}
