#pragma once
// SPEC §8, issue "accuracy study" item 2: the OpenVDB rows — the same ball through OpenVDB's own
// pipeline, openvdb::tools::createLevelSetSphere (narrow band of half-width 2 voxels) and
// openvdb::tools::volumeToMesh, at the same σ, measured by the same metrics. Built only when
// OpenVDB is found (cmake/OpenVDB.cmake); openvdb_available() says whether it was.

#include <cstdint>
#include <string>

#include "accuracy_metrics.hpp"

namespace cedar::experiments {

struct OpenVdbBall {
  Mesh<3> mesh;                    ///< outward triangles (volumeToMesh's quads, split and reversed)
  std::int64_t active_voxels = 0;  ///< the narrow band
  std::int64_t memory_bytes = 0;   ///< Grid::memUsage()
  std::int64_t file_bytes = 0;     ///< the grid written as a .vdb with half floats
  double image_seconds = 0.0;      ///< createLevelSetSphere
  double mesh_seconds = 0.0;       ///< volumeToMesh
};

bool openvdb_available() noexcept;
std::string openvdb_version();

/// OpenVDB samples at the nodes i·σ (cedar: cell centres (i + ½)·σ); the sphere is given in world
/// units, so both sample the same ball, each on its own lattice. Throws cedar::Error when OpenVDB
/// is not available. `scratch` is a directory for the temporary .vdb file.
OpenVdbBall openvdb_ball(const Sphere& sphere, double sigma, double half_width,
                         const std::string& scratch);

}  // namespace cedar::experiments
