// SPEC §8: the OpenVDB rows of the accuracy study, the OpenVDB side (experiments/openvdb_ball.hpp
// has the contract). Compiled into the OpenVDB plugin libcedar_vdb.so (src/io/vdb_plugin_abi.h)
// without cedar's floating-point flags: OpenVDB is measured as its users build it.

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "io/vdb_plugin_abi.h"

namespace {

struct BallStorage {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
};

}  // namespace

extern "C" int cedar_vdb_plugin_ball(double radius, const double centre[3], double sigma,
                                     double half_width, const char* file, cedar_vdb_ball* out,
                                     char* error, size_t error_size) {
  try {
    openvdb::initialize();
    using clock = std::chrono::steady_clock;
    auto storage = std::make_unique<BallStorage>();
    const auto t0 = clock::now();
    const openvdb::FloatGrid::Ptr grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        static_cast<float>(radius),
        openvdb::Vec3f(static_cast<float>(centre[0]), static_cast<float>(centre[1]),
                       static_cast<float>(centre[2])),
        static_cast<float>(sigma), static_cast<float>(half_width));
    const auto t1 = clock::now();
    openvdb::tools::volumeToMesh(*grid, storage->points, storage->triangles, storage->quads, 0.0);
    const auto t2 = clock::now();
    *out = cedar_vdb_ball{};
    out->image_seconds = std::chrono::duration<double>(t1 - t0).count();
    out->mesh_seconds = std::chrono::duration<double>(t2 - t1).count();
    out->active_voxels = static_cast<std::int64_t>(grid->activeVoxelCount());
    out->memory_bytes = static_cast<std::int64_t>(grid->memUsage());
    // The half-float file: what OpenVDB users store (its size is measured by the caller).
    grid->setSaveFloatAsHalf(true);
    grid->setName("ball");
    {
      openvdb::io::File f(file);
      f.write(openvdb::GridPtrVec{grid});
      f.close();
    }
    static_assert(sizeof(openvdb::Vec3s) == 3 * sizeof(float) &&
                  sizeof(openvdb::Vec3I) == 3 * sizeof(std::uint32_t) &&
                  sizeof(openvdb::Vec4I) == 4 * sizeof(std::uint32_t));
    out->points = storage->points.empty() ? nullptr : &storage->points[0][0];
    out->point_count = storage->points.size();
    out->triangles = storage->triangles.empty() ? nullptr : &storage->triangles[0][0];
    out->triangle_count = storage->triangles.size();
    out->quads = storage->quads.empty() ? nullptr : &storage->quads[0][0];
    out->quad_count = storage->quads.size();
    out->owner = storage.release();
    return 0;
  } catch (const std::exception& e) {
    const std::string what = std::string("OpenVDB: ") + e.what();
    if (error_size > 0) {
      const std::size_t n = std::min(what.size(), error_size - 1);
      std::memcpy(error, what.data(), n);
      error[n] = '\0';
    }
    return 1;
  }
}

extern "C" void cedar_vdb_plugin_ball_free(cedar_vdb_ball* ball) {
  delete static_cast<BallStorage*>(ball->owner);
  *ball = cedar_vdb_ball{};
}
