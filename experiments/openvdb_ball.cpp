// SPEC §8: the OpenVDB rows of the accuracy study (see openvdb_ball.hpp). Compiled only with
// OpenVDB, and without cedar's floating-point flags: OpenVDB is measured as its users build it.

#include "openvdb_ball.hpp"

#include <unistd.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <chrono>
#include <filesystem>
#include <vector>

#include "cedar/error.hpp"

namespace cedar::experiments {

bool openvdb_available() noexcept {
  return true;
}

std::string openvdb_version() {
  return openvdb::getLibraryAbiVersionString();
}

OpenVdbBall openvdb_ball(const Sphere& sphere, double sigma, double half_width,
                         const std::string& scratch) {
  openvdb::initialize();
  using clock = std::chrono::steady_clock;
  OpenVdbBall r;
  const auto t0 = clock::now();
  const openvdb::FloatGrid::Ptr grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
      static_cast<float>(sphere.radius),
      openvdb::Vec3f(static_cast<float>(sphere.centre[0]), static_cast<float>(sphere.centre[1]),
                     static_cast<float>(sphere.centre[2])),
      static_cast<float>(sigma), static_cast<float>(half_width));
  const auto t1 = clock::now();
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, 0.0);
  const auto t2 = clock::now();
  r.image_seconds = std::chrono::duration<double>(t1 - t0).count();
  r.mesh_seconds = std::chrono::duration<double>(t2 - t1).count();
  r.active_voxels = static_cast<std::int64_t>(grid->activeVoxelCount());
  r.memory_bytes = static_cast<std::int64_t>(grid->memUsage());

  r.mesh.vertices.reserve(points.size());
  for (const auto& p : points) r.mesh.vertices.push_back(Vec<3>{{p[0], p[1], p[2]}});
  // volumeToMesh winds its polygons inward: reverse each, and split each quad along a diagonal.
  for (const auto& t : triangles) r.mesh.simplices.push_back({t[0], t[2], t[1]});
  for (const auto& q : quads) {
    r.mesh.simplices.push_back({q[0], q[2], q[1]});
    r.mesh.simplices.push_back({q[0], q[3], q[2]});
  }

  // The half-float file size: what OpenVDB users store.
  const std::filesystem::path file =
      std::filesystem::path(scratch) / (".openvdb-ball-" + std::to_string(::getpid()) + ".vdb");
  grid->setSaveFloatAsHalf(true);
  grid->setName("ball");
  {
    openvdb::io::File out(file.string());
    out.write(openvdb::GridPtrVec{grid});
    out.close();
  }
  std::error_code ec;
  r.file_bytes = static_cast<std::int64_t>(std::filesystem::file_size(file, ec));
  std::filesystem::remove(file, ec);
  if (r.file_bytes <= 0) throw Error(file.string() + ": OpenVDB wrote no file");
  return r;
}

}  // namespace cedar::experiments
