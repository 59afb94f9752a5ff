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

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/io/nrrd.hpp"

namespace cedar {

/// OpenVDB's level-set tools (filters, offsets, renormalisation, and Houdini's and Blender's VDB
/// nodes built on them) assume a narrow band of at least 3 voxels: openvdb::tools::checkLevelSet
/// rejects a grid whose background / voxel size is below LEVEL_SET_HALF_WIDTH = 3 (its check 4).
inline constexpr double kVdbHalfWidth = 3.0;

/// The band half-width, in voxels, of the grid write_vdb writes for `cdr`, computed as
/// checkLevelSet computes it: the float32 background (δ) divided by the voxel size σ.
inline double vdb_half_width(const Cdr<3>& cdr) noexcept {
  return static_cast<double>(static_cast<float>(cdr.quant.delta())) / cdr.frame.sigma;
}

/// The δ for a .vdb-friendly CDR of cell size σ: the smallest float32 value f with f / σ ≥ 3 in
/// double, as checkLevelSet divides (3σ itself may not be: float32(0.9) < 0.9, so a CDR with
/// σ = 0.3 and δ = 3σ gives a grid of half-width 2.99999992). A CDR made with this δ certifies
/// every value of its band: the band is not padded. (Inline: usable without OpenVDB.)
inline double vdb_delta(double sigma) noexcept {
  float f = static_cast<float>(kVdbHalfWidth * sigma);
  while (static_cast<double>(f) / sigma < kVdbHalfWidth)
    f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

/// "" when the grid write_vdb writes for `cdr` has a band of at least 3 voxels; otherwise the
/// warning every command that writes `path` (a .vdb) prints: the band it has, why it matters and
/// how to remake the CDR so that it passes — `--delta-cells 3`, or the exact `--delta` where 3σ
/// rounds below 3 voxels in float32. The band is never padded: values cedar did not certify are
/// not invented to widen it.
inline std::string vdb_band_warning(const Cdr<3>& cdr, const std::string& path) {
  const double width = vdb_half_width(cdr);
  if (width >= kVdbHalfWidth) return "";
  const double sigma = cdr.frame.sigma;
  const bool three_cells_enough =
      static_cast<double>(static_cast<float>(kVdbHalfWidth * sigma)) / sigma >= kVdbHalfWidth;
  return path + ": the level set's band is " + detail::format_number(width) + " voxels (delta " +
         detail::format_number(cdr.quant.delta()) + ", sigma " + detail::format_number(sigma) +
         "); OpenVDB's level-set tools (filters, offsets, renormalisation; Houdini's and "
         "Blender's VDB nodes) and openvdb::tools::checkLevelSet need at least 3: remake the CDR "
         "with " +
         (three_cells_enough ? std::string("--delta-cells 3")
                             : "--delta " + detail::format_number(vdb_delta(sigma)) +
                                   " (3 sigma rounds below 3 voxels in float32)") +
         ", or write the .vdb straight from the scene with cedar make, whose default delta for "
         ".vdb is that";
}

/// Writes atomically (temporary file next to `path`, then rename). Throws cedar::Error naming
/// `path` for a CDR whose m exceeds 2²¹ or for any OpenVDB failure.
/// `threads` make the checksum's values (0: all); the bytes do not depend on it.
void write_vdb(const std::string& path, const Cdr<3>& cdr, int threads = 0);

/// Reads a level set grid into a CDR (see above). Every OpenVDB error becomes a cedar::Error
/// "<path>: ...".
Cdr<3> read_vdb(const std::string& path, const VolumeReadOptions& options = {});

}  // namespace cedar
