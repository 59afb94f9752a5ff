#pragma once
// SPEC §9: OpenVDB level sets (.vdb) in and out. Built only when OpenVDB is found
// (CEDAR_HAVE_OPENVDB, cmake/OpenVDB.cmake); the library then defines CEDAR_HAVE_OPENVDB=1 for
// its users too. docs/format.md "Interchange" lists what is written.
//
// Export (3D CDR only): one openvdb::FloatGrid named "level_set", class GRID_LEVEL_SET, stored
// as float32 (never half). Voxel size σ; the transform maps voxel index p to o + σ(p + ½), so
// cedar's cell centres land on VDB voxel indices (VDB samples its nodes at i·σ + translation).
// Background +δ. Cells with |u| < m are active voxels of value γ·u (float32); saturated cells are
// inactive: +m cells are the background, −m cells inactive −δ (collapsed into tiles). The cedar
// key/values of nrrd.hpp are string metadata of the grid (cedar_kind, cedar_gamma, ...), so that
// cedar's own .vdb re-imports exactly; that needs |u|·2⁻²⁴ < ¼, so images with m > 2²¹ are
// refused.
//
// Import: the grid named VolumeReadOptions::grid, else the first FloatGrid. cedar's own (cedar_
// metadata present) → the same CDR. A foreign level set (class level set or unknown; fog volumes
// are refused) → a CDR over the active voxels' bounding box grown by one voxel, under the stated
// assumption of nrrd.hpp: values are signed distances in world units, negative inside, within
// the tolerance (default σ/256) plus float32 rounding (½ ulp) of the truth at the voxel's
// position; inactive voxels read ±background, which a level set promises as a lower bound of
// |d|. The transform must be a uniform scale and a translation (no rotation, no frustum).

#include <cstddef>
#include <string>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/io/nrrd.hpp"

namespace cedar {

/// Writes atomically (temporary file next to `path`, then rename). Throws cedar::Error naming
/// `path` for a CDR whose m exceeds 2²¹ or for any OpenVDB failure.
void write_vdb(const std::string& path, const Cdr<3>& cdr);

/// Reads a level set grid into a CDR (see above). Every OpenVDB error becomes a cedar::Error
/// "<path>: ...".
Cdr<3> read_vdb(const std::string& path, const VolumeReadOptions& options = {});

}  // namespace cedar
